// The streamer's session in simulated time, against the firmware emulator
// byte for byte and without a port or a sleep: every setpoint delivered, the
// boot, CONFIG and homing waits and their timeouts, a port that vanishes and
// comes back or stays gone, and a stop request.

#include "rowpilot/link/stream_session.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "rowpilot/core/error.hpp"
#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "support/test_data.hpp"

namespace rowpilot::link {
namespace {

using firmware::EmulatorOptions;
using firmware::FirmwareEmulator;
using testing::HasSubstr;

std::uint32_t to_ms(double t_s) { return static_cast<std::uint32_t>(t_s * 1e3 + 0.5); }

// `seconds` of setpoints at 50 Hz: a slow straight drive.
std::vector<TimedSetpoint> schedule(double seconds) {
  std::vector<TimedSetpoint> s;
  for (int k = 0; k * 0.02 < seconds - 1e-9; ++k) {
    TimedSetpoint t;
    t.t_s = k * 0.02;
    for (auto& v : t.setpoint.speed_counts_x16) v = 40;
    s.push_back(t);
  }
  return s;
}

struct Events final : StreamObserver {
  void on_event(double t_s, std::string_view text) override { lines.push_back(std::to_string(t_s) + " " + std::string(text)); }
  [[nodiscard]] bool saw(const std::string& what) const {
    for (const std::string& l : lines) {
      if (l.find(what) != std::string::npos) return true;
    }
    return false;
  }
  std::vector<std::string> lines;
};

// The session and the emulated Mega, wired together in 1 ms steps. The port
// "is there" while `present` holds: writes to it and opens of it fail
// otherwise, and reopening it reboots the firmware (as a Mega's DTR does).
struct SimulatedLink {
  VehicleProfile profile = test::paper_prototype();
  EmulatorOptions firmware_options;
  FirmwareEmulator firmware{profile, {}, 0};
  ReplaySource source;
  Events events;
  StreamOptions options;
  bool present = true;
  bool firmware_mute = false;  // its output never arrives
  double t_s = 0.0;

  explicit SimulatedLink(double seconds) : source(schedule(seconds)) { options.config = to_wire_config(profile, 200); }

  // Runs until the session ends (or `limit_s`); `each_ms` may change the world first.
  StreamResult run(double limit_s, const std::function<void(SimulatedLink&, StreamSession&)>& each_ms = {}) {
    firmware = FirmwareEmulator(profile, firmware_options, 0);
    StreamSession session("sim", options, source, events);
    session.port_opened(0.0);
    for (int step = 0; t_s <= limit_s; ++step) {
      t_s = 1e-3 * step;
      if (each_ms) each_ms(*this, session);
      SessionOutput out = session.step(t_s);
      if (!out.bytes.empty()) {
        if (!present) {
          session.port_failed(t_s, "sim: the port is gone");
          continue;
        }
        firmware.receive(out.bytes.data(), out.bytes.size(), to_ms(t_s));
      }
      if (out.result) return *out.result;
      if (out.open_port) {
        if (present) {
          firmware = FirmwareEmulator(profile, firmware_options, to_ms(t_s));
          session.port_opened(t_s);
        } else {
          session.port_failed(t_s, "sim: no such port");
        }
        continue;
      }
      firmware.advance(to_ms(t_s));
      const std::vector<std::uint8_t> back = firmware.take_output();
      if (present && !firmware_mute) session.bytes_received(back.data(), back.size(), t_s);
    }
    ADD_FAILURE() << "the session did not end within " << limit_s << " s";
    return {};
  }
};

TEST(StreamSession, StreamsEverySetpointAndStopsAtTheEnd) {
  SimulatedLink link(2.0);
  const StreamResult r = link.run(30.0);
  EXPECT_EQ(r.end, StreamEnd::end_of_plan);
  EXPECT_TRUE(r.stop_sent);
  EXPECT_EQ(r.stats.setpoints_sent, 100u);                          // 2 s at 50 Hz
  EXPECT_EQ(r.stats.frames_sent, 102u);                             // CONFIG, the setpoints, STOP
  EXPECT_EQ(link.firmware.frames_received(), r.stats.frames_sent);  // nothing lost
  EXPECT_EQ(link.firmware.decode_errors(), 0u);
  ASSERT_TRUE(r.stats.firmware_last_seq.has_value());
  ASSERT_TRUE(r.stats.config_round_trip_ms.has_value());
  EXPECT_GE(*r.stats.config_round_trip_ms, 0.0);
  EXPECT_NEAR(r.stats.stream_time_s, 2.0 + link.options.linger_s, 0.05);
  EXPECT_GT(r.stats.telemetry_received, 100u);
  EXPECT_TRUE(link.events.saw("firmware is up"));
  EXPECT_TRUE(link.events.saw("CONFIG acknowledged"));
}

TEST(StreamSession, AFirmwareThatNeverSpeaksEndsAfterTheBootTimeout) {
  SimulatedLink link(2.0);
  link.firmware_mute = true;
  const StreamResult r = link.run(30.0);
  EXPECT_EQ(r.end, StreamEnd::no_heartbeat);
  EXPECT_FALSE(r.stop_sent);
  EXPECT_THAT(r.message, HasSubstr("no HEARTBEAT from the firmware within 5000 ms"));
  EXPECT_NEAR(link.t_s, 5.0, 0.002);
}

TEST(StreamSession, ConfigWithoutAnAckIsRefusedAfterItsTimeout) {
  SimulatedLink link(2.0);
  double up_at = -1.0;
  const StreamResult r = link.run(30.0, [&](SimulatedLink& l, StreamSession& s) {
    if (up_at < 0.0 && s.stats().heartbeats_received > 0) up_at = l.t_s;
    l.firmware_mute = up_at >= 0.0;  // silent once it has said hello
  });
  EXPECT_EQ(r.end, StreamEnd::config_refused);
  EXPECT_TRUE(r.stop_sent);
  EXPECT_THAT(r.message, HasSubstr("no ACK for CONFIG within 500 ms"));
  EXPECT_EQ(r.stats.setpoints_sent, 0u);
}

TEST(StreamSession, AVanishedPortIsReopenedAndTheStreamGoesOn) {
  SimulatedLink link(3.0);
  double gone_at = -1.0;
  const StreamResult r = link.run(60.0, [&](SimulatedLink& l, StreamSession& s) {
    if (gone_at < 0.0 && s.stats().setpoints_sent == 50) gone_at = l.t_s;
    l.present = gone_at < 0.0 || l.t_s > gone_at + 0.3;  // unplugged for 0.3 s
  });
  EXPECT_EQ(r.end, StreamEnd::end_of_plan);
  EXPECT_EQ(r.stats.reconnects, 1u);
  EXPECT_TRUE(link.events.saw("link lost: sim: the port is gone"));
  EXPECT_TRUE(link.events.saw("reconnected"));
  // The rebooted firmware got CONFIG again before any further setpoint.
  EXPECT_GT(r.stats.heartbeats_received, 1u);
}

TEST(StreamSession, APortThatStaysGoneEndsLinkLostAfterTheReconnectTimeout) {
  SimulatedLink link(3.0);
  double gone_at = -1.0;
  const StreamResult r = link.run(60.0, [&](SimulatedLink& l, StreamSession& s) {
    if (gone_at < 0.0 && s.stats().setpoints_sent == 20) gone_at = l.t_s;
    l.present = gone_at < 0.0;
  });
  EXPECT_EQ(r.end, StreamEnd::link_lost);
  EXPECT_FALSE(r.stop_sent);
  EXPECT_THAT(r.message, HasSubstr("sim: the port is gone; STOP could not be sent"));
  // The next send (within a period) finds the port gone; 5 s of retries follow.
  EXPECT_NEAR(link.t_s - gone_at, 5.0, 0.03);
}

TEST(StreamSession, HomingIsWaitedForBeforeTheFirstSetpoint) {
  SimulatedLink link(1.0);
  link.firmware_options.home_switch_steps = std::array<std::int32_t, 4>{-200, -200, -200, -200};
  const StreamResult r = link.run(60.0);
  EXPECT_EQ(r.end, StreamEnd::end_of_plan);
  EXPECT_TRUE(link.events.saw("the firmware is homing its steering"));
  EXPECT_TRUE(link.events.saw("steering homed"));
  EXPECT_EQ(r.stats.nacks_received, 0u);  // no setpoint was sent while it homed
  EXPECT_EQ(r.stats.setpoints_sent, 50u);
}

// The firmware's E-stop mid-stream: the session sends STOP and ends with the
// E-stop, naming it; the firmware refused what came after the press.
TEST(StreamSession, AnEStopOnTheBoardEndsTheStream) {
  SimulatedLink link(5.0);
  link.firmware_options.estop_at_ms = 1500;
  const StreamResult r = link.run(30.0);
  EXPECT_EQ(r.end, StreamEnd::estop);
  EXPECT_TRUE(r.stop_sent);
  EXPECT_THAT(r.message, HasSubstr("emergency stop was pressed"));
  EXPECT_NE(r.stats.firmware_faults & protocol::kFaultEStop, 0);
  EXPECT_LT(r.stats.setpoints_sent, 100u) << "streamed on for long after the press";
  EXPECT_GT(r.stats.setpoints_sent, 20u);
  EXPECT_TRUE(link.events.saw("emergency stop pressed"));
  EXPECT_EQ(r.stats.firmware_stale_setpoints, 0u);
}

TEST(StreamSession, AStopRequestSendsStopAndEnds) {
  SimulatedLink link(10.0);
  const StreamResult r = link.run(60.0, [](SimulatedLink&, StreamSession& s) {
    if (s.stats().setpoints_sent == 25) s.request_stop();
  });
  EXPECT_EQ(r.end, StreamEnd::user_stop);
  EXPECT_TRUE(r.stop_sent);
  EXPECT_EQ(r.stats.setpoints_sent, 25u);
}

TEST(StreamSession, InvalidOptionsAreRefused) {
  ReplaySource source(schedule(1.0));
  StreamObserver observer;
  StreamOptions o;
  o.rate_hz = 0.0;
  EXPECT_THROW(StreamSession("sim", o, source, observer), Error);
  o = {};
  o.ack_timeout_ms = -1;
  EXPECT_THROW(StreamSession("sim", o, source, observer), Error);
}

}  // namespace
}  // namespace rowpilot::link
