#include "rowpilot/inputs/pose_auth.hpp"

#include <utility>

#include "rowpilot/core/error.hpp"

namespace rowpilot::inputs {

std::string seal_pose_datagram(const InputKey& key, std::uint64_t counter_us, std::string_view payload) {
  return seal_datagram(kPoseTag, key, counter_us, payload);
}

AuthenticatedPoseDecoder::AuthenticatedPoseDecoder(InputKey key, std::unique_ptr<PoseDecoder> inner, AuthOptions options)
    : auth_(kPoseTag, std::move(key), std::move(options)), inner_(std::move(inner)) {
  if (!inner_) throw_bad_input("pose authentication: needs a pose decoder");
}

std::optional<Pose2> AuthenticatedPoseDecoder::feed(std::string_view datagram) {
  const auto payload = auth_.open(datagram);
  if (!payload) return std::nullopt;
  return inner_->feed(*payload);
}

}  // namespace rowpilot::inputs
