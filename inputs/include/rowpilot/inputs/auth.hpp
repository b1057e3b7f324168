#pragma once
// Authenticated datagrams (docs/formats.md, "Authenticated inputs"), the one
// envelope of every input channel (poses, "RPA1"; obstacles, "RPO1"):
//
//     <tag> <counter> <mac>\n<payload>
//
// where <counter> is the sender's clock in microseconds since the Unix epoch
// (decimal), <mac> the HMAC-SHA256, in 64 hex digits, of
// "<tag> <counter>\n<payload>" under a shared key. A datagram is opened only
// when its tag is the channel's, its MAC is right, its counter is newer than
// the newest one the channel accepted (no replay, no reordering back in
// time) and within a window of the receiver's clock (no replay of an old
// capture after a restart). Each channel keeps its own counter.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rowpilot::inputs {

inline constexpr std::string_view kPoseTag = "RPA1";
inline constexpr std::string_view kObstacleTag = "RPO1";

// The shared key: 32 to 64 bytes. One key file serves every channel.
struct InputKey {
  std::vector<std::uint8_t> bytes;
};

// Reads a key file: the key as 64 to 128 hex digits (white space around them
// ignored), e.g. from `openssl rand -hex 32`. Throws rowpilot::Error
// (bad_input, naming the file) for a file that cannot be read, holds
// anything else, or that users other than its owner may read or write
// (chmod 600 it).
[[nodiscard]] InputKey load_input_key(const std::string& path);

// HMAC-SHA256 of `message` under `key`, as 64 lower-case hex digits.
[[nodiscard]] std::string hmac_sha256_hex(const InputKey& key, std::string_view message);

// The authenticated datagram of channel `tag` carrying `payload` (what a sender does).
[[nodiscard]] std::string seal_datagram(std::string_view tag, const InputKey& key, std::uint64_t counter_us, std::string_view payload);

// Microseconds since the Unix epoch on this machine's clock.
[[nodiscard]] std::uint64_t unix_time_us();

struct AuthOptions {
  // How far a datagram's counter may be from the receiver's clock, either way.
  std::uint64_t window_us = 1'000'000;
  // The receiver's clock, microseconds since the Unix epoch.
  std::function<std::uint64_t()> now_us = unix_time_us;
};

// One channel's checks, counting every datagram it does not open.
class DatagramAuthenticator {
 public:
  // Throws rowpilot::Error (bad_input) for a tag that is not 4 characters,
  // a key outside 32 to 64 bytes, or no clock.
  DatagramAuthenticator(std::string_view tag, InputKey key, AuthOptions options = {});
  // The payload of an authentic, fresh datagram (a view into `datagram`), or nullopt.
  [[nodiscard]] std::optional<std::string_view> open(std::string_view datagram);

  [[nodiscard]] std::size_t rejected() const noexcept { return malformed_ + forged_ + replayed_ + stale_; }
  [[nodiscard]] std::size_t malformed() const noexcept { return malformed_; }  // no "<tag> <counter> <mac>" line
  [[nodiscard]] std::size_t forged() const noexcept { return forged_; }        // the MAC does not match
  [[nodiscard]] std::size_t replayed() const noexcept { return replayed_; }    // counter not newer than the newest accepted
  [[nodiscard]] std::size_t stale() const noexcept { return stale_; }          // counter outside the window of the clock

 private:
  std::string tag_;  // with its space
  InputKey key_;
  AuthOptions options_;
  std::optional<std::uint64_t> newest_;
  std::size_t malformed_ = 0, forged_ = 0, replayed_ = 0, stale_ = 0;
};

}  // namespace rowpilot::inputs
