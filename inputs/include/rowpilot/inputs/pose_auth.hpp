#pragma once
// Authenticated pose datagrams (docs/formats.md, "Authenticated inputs"):
// the envelope of auth.hpp with the tag "RPA1" around a datagram of the text
// or NMEA pose format.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "rowpilot/inputs/auth.hpp"
#include "rowpilot/inputs/pose_input.hpp"

namespace rowpilot::inputs {

// The authenticated pose datagram carrying `payload` (what a sender does).
[[nodiscard]] std::string seal_pose_datagram(const InputKey& key, std::uint64_t counter_us, std::string_view payload);

// Checks each datagram and hands the payload of the good ones to `inner`.
class AuthenticatedPoseDecoder final : public PoseDecoder {
 public:
  AuthenticatedPoseDecoder(InputKey key, std::unique_ptr<PoseDecoder> inner, AuthOptions options = {});
  std::optional<Pose2> feed(std::string_view datagram) override;
  // Every datagram not used: malformed, forged, replayed, stale, or
  // authentic but with a payload the pose format rejects.
  [[nodiscard]] std::size_t rejected() const noexcept override { return auth_.rejected() + inner_->rejected(); }

  [[nodiscard]] const DatagramAuthenticator& authenticator() const noexcept { return auth_; }
  [[nodiscard]] std::size_t malformed() const noexcept { return auth_.malformed(); }
  [[nodiscard]] std::size_t forged() const noexcept { return auth_.forged(); }
  [[nodiscard]] std::size_t replayed() const noexcept { return auth_.replayed(); }
  [[nodiscard]] std::size_t stale() const noexcept { return auth_.stale(); }

 private:
  DatagramAuthenticator auth_;
  std::unique_ptr<PoseDecoder> inner_;
};

}  // namespace rowpilot::inputs
