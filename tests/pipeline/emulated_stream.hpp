#pragma once
// A closed-loop stream in simulated time, as the streamer runs one: CONFIG,
// then a SETPOINT from the source every 20 ms to the firmware emulator,
// whose TELEMETRY goes back to the source; and the robot's true pose from
// the emulated wheels.

#include <cstdint>
#include <functional>
#include <optional>

#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/inputs/pose_input.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/pipeline/live_tracking.hpp"
#include "rowpilot/tracker/odometry.hpp"

namespace rowpilot::pipeline::test_stream {

// Streams `source` to `fw` at 50 Hz until the source finishes or `limit_s`
// (a stop of any kind); `after` runs after each period with the time.
inline LiveTrackingSummary drive(TrackingSource& source, firmware::FirmwareEmulator& fw, const VehicleProfile& p, double limit_s,
                                 const std::function<void(std::uint32_t)>& after = {}) {
  using namespace link::protocol;
  Decoder decoder;
  std::uint16_t seq = 0;
  const auto send = [&](const Frame& f, std::uint32_t t_ms) {
    std::uint8_t w[kMaxEncoded];
    fw.receive(w, encode(f, w, sizeof w), t_ms);
  };
  const auto deliver = [&] {
    for (std::uint8_t b : fw.take_output()) {
      if (decoder.feed(b) == DecodeStatus::frame) source.on_frame(0.0, link::Direction::firmware_to_host, decoder.frame(), 0.0);
    }
  };
  send(to_frame(link::to_wire_config(p, 200), seq++), 0);
  deliver();
  for (std::uint32_t t_ms = 20; t_ms < limit_s * 1000.0; t_ms += 20) {
    const link::SourceStep step = source.next(t_ms / 1000.0);
    if (step.kind == link::SourceStep::Kind::finished) break;
    Setpoint sp = step.setpoint;
    sp.valid_ms = 100;
    send(to_frame(sp, seq++), t_ms);
    fw.advance(t_ms + 20);
    deliver();
    if (after) after(t_ms + 20);
  }
  return source.summary();
}

// Where the emulated wheels really took the robot (their true speeds and
// angles, integrated from the true start), served as a 10 Hz pose input.
struct TruthPoses final : inputs::PoseInput {
  TruthPoses(const VehicleProfile& p, const Pose2& start) : units(p), truth(p.geometry, start) {}
  void update(const firmware::FirmwareEmulator& fw, std::uint32_t t_ms) {
    WheelStates w{};
    for (std::size_t i = 0; i < 4; ++i) {
      w[i].speed_mps = units.counts_per_tick_to_speed_mps(fw.wheel_speed_counts_x16()[i] / 16.0);
      w[i].angle_rad = units.steps_to_angle_rad(static_cast<std::int32_t>(fw.steering_steps()[i]));
    }
    truth.update(w, t_ms / 1000.0);
    due = t_ms % 100 == 0 && (silent_from_ms == 0 || t_ms < silent_from_ms);
  }
  std::optional<Pose2> poll() override {
    if (!due) return std::nullopt;
    due = false;
    Pose2 p = truth.pose();
    if (jump_every > 0 && ++served % jump_every == 0) p.x_m += 1.0;  // a float fix or a spoofed datagram
    return p;
  }
  FirmwareUnits units;
  tracker::WheelOdometry truth;
  bool due = false;
  int jump_every = 0;
  int served = 0;
  std::uint32_t silent_from_ms = 0;  // no pose from then on (0: never silent)
};

}  // namespace rowpilot::pipeline::test_stream
