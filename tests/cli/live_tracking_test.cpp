// Closed-loop streaming in simulated time: the tracker's setpoints go to the
// firmware emulator (the firmware's own core with modelled motors, encoders
// and steppers), its TELEMETRY comes back as wheel odometry, and the tracker
// must drive the whole plan on it: every segment, on the path, to its end.

#include "live_tracking.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "rowpilot/link/emulator.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "support/test_data.hpp"

namespace rowpilot::cli {
namespace {

using namespace link::protocol;

// Streams `source` to `fw` at 50 Hz in simulated time, as the streamer would.
LiveTrackingSummary drive(TrackingSource& source, link::FirmwareEmulator& fw, const VehicleProfile& p, double limit_s) {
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
  }
  return source.summary();
}

TEST(LiveTracking, TheTrackerDrivesPlansOnTheFirmwaresOdometry) {
  const VehicleProfile p = test::paper_prototype();
  for (const tracker::Scenario& sc : tracker::default_scenarios(p)) {
    if (sc.name != "headland U-turn" && sc.name != "crab shift" && sc.name != "curved row") continue;
    link::FirmwareEmulator fw(p, {}, 0);
    TrackingSource source(sc.plan, p, tracker::ControllerKind::four_ws);
    const LiveTrackingSummary s = drive(source, fw, p, 3.0 * sc.plan.duration_s() + 10.0);
    EXPECT_TRUE(s.finished) << sc.name;
    EXPECT_EQ(s.segments_done, s.segments_total) << sc.name;
    EXPECT_LT(s.cross_track_rms_m, 0.04) << sc.name;  // 0.005 cm on the curved row, 2.3 U-turn, 2.5 crab shift
    EXPECT_LT(s.end_error_m, 0.05) << sc.name;
    EXPECT_EQ(s.stopped, 0u) << sc.name << ": " << s.last_stop_reason;
    EXPECT_GT(s.telemetry, s.steps / 2) << sc.name;  // the loop was closed on telemetry
    EXPECT_NEAR(s.distance_m, sc.plan.length_m(), 0.05 * sc.plan.length_m()) << sc.name;
  }
}

}  // namespace
}  // namespace rowpilot::cli
