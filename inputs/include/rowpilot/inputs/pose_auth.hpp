#pragma once
// Authenticated pose datagrams (docs/formats.md, "Authenticated poses"):
//
//     RPA1 <counter> <mac>\n<payload>
//
// where <counter> is the sender's clock in microseconds since the Unix epoch
// (decimal), <mac> the HMAC-SHA256, in 64 hex digits, of
// "RPA1 <counter>\n<payload>" under a shared key, and <payload> a datagram of
// the text or NMEA pose format. A datagram is used only when its MAC is
// right, its counter is newer than the newest one accepted (no replay, no
// reordering back in time) and within a window of the receiver's clock (no
// replay of an old capture after a restart).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/inputs/pose_input.hpp"

namespace rowpilot::inputs {

// The shared key: 32 to 64 bytes.
struct PoseKey {
  std::vector<std::uint8_t> bytes;
};

// Reads a key file: the key as 64 to 128 hex digits (white space around them
// ignored), e.g. from `openssl rand -hex 32`. Throws rowpilot::Error
// (bad_input, naming the file) for a file that cannot be read, holds
// anything else, or that users other than its owner may read or write
// (chmod 600 it).
[[nodiscard]] PoseKey load_pose_key(const std::string& path);

// HMAC-SHA256 of `message` under `key`, as 64 lower-case hex digits.
[[nodiscard]] std::string hmac_sha256_hex(const PoseKey& key, std::string_view message);

// The authenticated datagram carrying `payload` (what a sender does).
[[nodiscard]] std::string seal_pose_datagram(const PoseKey& key, std::uint64_t counter_us, std::string_view payload);

// Microseconds since the Unix epoch on this machine's clock.
[[nodiscard]] std::uint64_t unix_time_us();

struct PoseAuthOptions {
  // How far a datagram's counter may be from the receiver's clock, either way.
  std::uint64_t window_us = 1'000'000;
  // The receiver's clock, microseconds since the Unix epoch.
  std::function<std::uint64_t()> now_us = unix_time_us;
};

// Checks each datagram and hands the payload of the good ones to `inner`.
class AuthenticatedPoseDecoder final : public PoseDecoder {
 public:
  AuthenticatedPoseDecoder(PoseKey key, std::unique_ptr<PoseDecoder> inner, PoseAuthOptions options = {});
  std::optional<Pose2> feed(std::string_view datagram) override;
  // Every datagram not used: malformed, forged, replayed, stale, or
  // authentic but with a payload the pose format rejects.
  [[nodiscard]] std::size_t rejected() const noexcept override { return rejected_ + inner_->rejected(); }

  [[nodiscard]] std::size_t malformed() const noexcept { return malformed_; }  // no "RPA1 <counter> <mac>" line
  [[nodiscard]] std::size_t forged() const noexcept { return forged_; }        // the MAC does not match
  [[nodiscard]] std::size_t replayed() const noexcept { return replayed_; }    // counter not newer than the newest accepted
  [[nodiscard]] std::size_t stale() const noexcept { return stale_; }          // counter outside the window of the clock

 private:
  PoseKey key_;
  std::unique_ptr<PoseDecoder> inner_;
  PoseAuthOptions options_;
  std::optional<std::uint64_t> newest_;
  std::size_t malformed_ = 0, forged_ = 0, replayed_ = 0, stale_ = 0;
};

}  // namespace rowpilot::inputs
