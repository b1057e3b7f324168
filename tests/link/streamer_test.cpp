// The streamer against the firmware emulator over real pseudo-terminals:
// nothing lost, telemetry logged, STOP at the end, the watchdog and the
// setpoint validity stopping the motors when the host goes quiet, the boot
// handshake, CONFIG refusal, and a port that vanishes and comes back.

#include "rowpilot/link/streamer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <optional>
#include <sstream>
#include <thread>

#include "rowpilot/core/error.hpp"
#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/link/stream_log.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "support/test_data.hpp"

namespace rowpilot::link {
namespace {

using firmware::EmulatorOptions;
using firmware::FirmwareEmulator;
using firmware::serve;

using namespace protocol;
using testing::HasSubstr;

Setpoint cruise(std::int16_t speed) {
  Setpoint s;
  s.mode = WireMode::counter_phase;
  for (auto& v : s.speed_counts_x16) v = speed;
  return s;
}

std::vector<TimedSetpoint> constant_schedule(double duration_s, double rate_hz, std::int16_t speed) {
  std::vector<TimedSetpoint> out;
  for (int k = 0; k <= static_cast<int>(duration_s * rate_hz); ++k) out.push_back({k / rate_hz, cruise(speed)});
  return out;
}

// The firmware, emulated on its own thread on a fresh pty.
class EmulatedFirmware {
 public:
  explicit EmulatedFirmware(std::uint16_t watchdog_ms = 200, std::optional<std::array<std::int32_t, 4>> home_switch_steps = std::nullopt)
      : pty_(PseudoTerminal::open()),
        emulator_(test::paper_prototype(), options(watchdog_ms, home_switch_steps), 0),
        thread_([this] { serve(emulator_, pty_, std::chrono::steady_clock::now(), stop_); }) {}
  ~EmulatedFirmware() { halt(); }
  void halt() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // The USB cable is pulled: the host's port reports the device gone.
  void unplug() {
    halt();
    pty_.close_master();
  }
  const std::string& port() const { return pty_.slave_path(); }
  const FirmwareEmulator& emulator() const { return emulator_; }  // after halt()

 private:
  static EmulatorOptions options(std::uint16_t watchdog_ms, std::optional<std::array<std::int32_t, 4>> home) {
    EmulatorOptions o;
    o.watchdog_ms = watchdog_ms;
    o.home_switch_steps = home;
    o.heartbeat_period_ms = 200;  // a short boot wait in tests
    return o;
  }
  PseudoTerminal pty_;
  FirmwareEmulator emulator_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Records what the streamer saw.
struct Recorder final : StreamObserver {
  std::vector<Telemetry> telemetry;
  std::vector<double> telemetry_stream_time;
  std::vector<std::string> events;
  std::uint32_t sent = 0;
  void on_frame(double, Direction d, const Frame& f, double t) override {
    if (d == Direction::host_to_firmware) ++sent;
    if (Telemetry m; d == Direction::firmware_to_host && parse(f, m)) {
      telemetry.push_back(m);
      telemetry_stream_time.push_back(t);
    }
  }
  void on_event(double, std::string_view text) override { events.emplace_back(text); }
};

StreamOptions fast_options() {
  StreamOptions o;
  o.boot_timeout_ms = 2000;
  o.reconnect_timeout_ms = 300;
  o.linger_s = 0.3;
  o.config = to_wire_config(test::paper_prototype(), 200);
  return o;
}

TEST(ReplaySource, HoldsEachSetpointUntilTheNextAndThenFinishes) {
  ReplaySource r({{0.0, cruise(1)}, {0.5, cruise(2)}, {1.0, cruise(3)}});
  EXPECT_EQ(r.next(0.0).setpoint.speed_counts_x16[0], 1);
  EXPECT_EQ(r.next(0.49).setpoint.speed_counts_x16[0], 1);
  EXPECT_EQ(r.next(0.5).setpoint.speed_counts_x16[0], 2);
  EXPECT_EQ(r.next(1.0).setpoint.speed_counts_x16[0], 3);
  EXPECT_EQ(r.next(1.0001).kind, SourceStep::Kind::finished);
  EXPECT_DOUBLE_EQ(r.duration_s(), 1.0);
}

TEST(TimeLimitedSource, FinishesAtItsLimitOrPassesEverythingThrough) {
  ReplaySource r({{0.0, cruise(1)}, {2.0, cruise(2)}, {4.0, cruise(3)}});
  TimeLimitedSource cut(r, 2.5);
  EXPECT_DOUBLE_EQ(cut.duration_s(), 2.5);
  EXPECT_EQ(cut.next(2.0).setpoint.speed_counts_x16[0], 2);
  EXPECT_EQ(cut.next(2.5).kind, SourceStep::Kind::setpoint);
  EXPECT_EQ(cut.next(2.51).kind, SourceStep::Kind::finished);
  ReplaySource again({{0.0, cruise(1)}, {4.0, cruise(3)}});
  TimeLimitedSource whole(again, 0.0);
  EXPECT_DOUBLE_EQ(whole.duration_s(), 4.0);
  EXPECT_EQ(whole.next(4.0).setpoint.speed_counts_x16[0], 3);
  EXPECT_EQ(whole.next(4.01).kind, SourceStep::Kind::finished);
}

TEST(DescribeFaults, NamesEveryBitInOrder) {
  EXPECT_EQ(describe_faults(0), "none");
  EXPECT_EQ(describe_faults(protocol::kFaultWatchdog | protocol::kFaultHoming), "watchdog, homing");
  const std::string all = describe_faults(0xFFFF);
  for (const char* name : {"watchdog", "not homed", "stall", "encoder", "no config", "expired", "stopped", "homing"}) {
    EXPECT_NE(all.find(name), std::string::npos) << name;
  }
}

TEST(ReplaySource, RejectsSchedulesOutOfOrderEmptyOrNotFinite) {
  EXPECT_THROW(ReplaySource(std::vector<TimedSetpoint>{}), Error);
  EXPECT_THROW(ReplaySource(std::vector<TimedSetpoint>{{0.5, {}}, {0.2, {}}}), Error);
  EXPECT_THROW(ReplaySource(std::vector<TimedSetpoint>{{std::nan(""), {}}}), Error);
}

TEST(Streamer, EndToEndOverAPtyLosesNothingLogsTelemetryAndStops) {
  EmulatedFirmware fw;
  ReplaySource source(constant_schedule(1.0, 50.0, 4000));
  std::ostringstream csv;
  CsvStreamLog log(csv, FirmwareUnits(test::paper_prototype()));
  Recorder rec;
  TeeObserver both(log, rec);
  std::atomic<bool> stop{false};
  const StreamResult r = stream_setpoints(fw.port(), source, fast_options(), both, stop);
  fw.halt();

  EXPECT_EQ(r.end, StreamEnd::end_of_plan) << r.message;
  EXPECT_TRUE(r.stop_sent);
  EXPECT_EQ(r.stats.setpoints_sent, 51u);
  EXPECT_EQ(r.stats.frames_sent, 51u + 2u);  // CONFIG, the setpoints, STOP
  // Nothing lost either way: the firmware decoded every frame sent, the host every frame received.
  EXPECT_EQ(fw.emulator().frames_received(), r.stats.frames_sent);
  EXPECT_EQ(fw.emulator().decode_errors(), 0u);
  EXPECT_EQ(r.stats.decode_errors, 0u);
  EXPECT_EQ(r.stats.received_seq_gaps, 0u);
  ASSERT_TRUE(r.stats.firmware_last_seq.has_value());
  EXPECT_EQ(*r.stats.firmware_last_seq, r.stats.last_seq_sent);
  EXPECT_EQ(r.stats.firmware_errors, 0u);
  ASSERT_TRUE(r.stats.config_round_trip_ms.has_value());
  EXPECT_GE(*r.stats.config_round_trip_ms, 0.0);
  // 50 Hz telemetry over 1 s of streaming and the linger.
  EXPECT_GE(r.stats.telemetry_received, 50u);
  // The wheels followed the setpoint, then STOP stopped them.
  ASSERT_FALSE(rec.telemetry.empty());
  bool reached = false;
  for (const Telemetry& t : rec.telemetry) reached = reached || t.speed_counts_x16[0] > 3800;
  EXPECT_TRUE(reached);
  EXPECT_NE(rec.telemetry.back().faults & kFaultStopped, 0);
  EXPECT_LT(rec.telemetry.back().speed_counts_x16[0], 4000);
  // Every frame is a row of the log, telemetry included.
  const std::string text = csv.str();
  const auto rows = [&](const std::string& needle) {
    std::size_t n = 0;
    for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(rows(",tx,"), r.stats.frames_sent);
  EXPECT_EQ(rows(",rx,TELEMETRY,"), r.stats.telemetry_received);
  EXPECT_EQ(rows(",tx,STOP,"), 1u);
  // TELEMETRY rows carry the status bits and the stale count, where the header says.
  const auto cells = [](const std::string& line) {
    std::vector<std::string> out(1);
    for (char c : line) {
      if (c == ',') {
        out.emplace_back();
      } else {
        out.back().push_back(c);
      }
    }
    return out;
  };
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);
  const std::vector<std::string> header = cells(line);
  ASSERT_EQ(header.size(), 29u);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  std::size_t telemetry_rows = 0;
  bool received = false;  // TELEMETRY flows from power-up: "received" is set from CONFIG on, and stays
  while (std::getline(lines, line)) {
    const std::vector<std::string> row = cells(line);
    if (row.size() < 3 || row[2] != "TELEMETRY") continue;
    ASSERT_EQ(row.size(), header.size()) << line;
    const bool now = (std::stoi(row[column("status")]) & kStatusReceived) != 0;
    EXPECT_TRUE(now || !received) << line;
    received = now;
    EXPECT_EQ(row[column("stale_setpoints")], "0") << line;
    ++telemetry_rows;
  }
  EXPECT_TRUE(received);
  EXPECT_EQ(telemetry_rows, r.stats.telemetry_received);
}

// A live source that produces for a while, then hangs, then ends.
class StallingSource final : public SetpointSource {
 public:
  SourceStep next(double t) override {
    if (t < 0.4) return {SourceStep::Kind::setpoint, cruise(4000)};
    if (t < 1.0) return {SourceStep::Kind::pending, {}};
    return {SourceStep::Kind::finished, {}};
  }
};

// Telemetry received while the source hung, after the given delay into the hang.
std::vector<Telemetry> during_stall(const Recorder& rec, double after_s) {
  std::vector<Telemetry> out;
  for (std::size_t i = 0; i < rec.telemetry.size(); ++i) {
    if (rec.telemetry_stream_time[i] > 0.4 + after_s && rec.telemetry_stream_time[i] < 1.0) out.push_back(rec.telemetry[i]);
  }
  return out;
}

TEST(Streamer, TheWatchdogStopsTheMotorsWhenTheStreamStops) {
  EmulatedFirmware fw(200);
  StallingSource source;
  StreamOptions o = fast_options();
  o.valid_ms = 0;  // validity off: only the watchdog guards the hang
  Recorder rec;
  std::atomic<bool> stop{false};
  const StreamResult r = stream_setpoints(fw.port(), source, o, rec, stop);
  EXPECT_EQ(r.end, StreamEnd::end_of_plan);
  const auto early = during_stall(rec, 0.0);
  ASSERT_FALSE(early.empty());
  EXPECT_EQ(early.front().faults & kFaultWatchdog, 0);  // not yet: 200 ms have not passed
  const auto late = during_stall(rec, 0.3);             // 300 ms into the hang
  ASSERT_FALSE(late.empty());
  for (const Telemetry& t : late) EXPECT_NE(t.faults & kFaultWatchdog, 0);
  EXPECT_EQ(late.back().faults & kFaultExpired, 0);
  // The wheels brake along the ramp from about 4000 (250 counts per tick, at
  // 2.4 per tick): slowing all along, not yet at rest 0.3 s later.
  EXPECT_LT(late.back().speed_counts_x16[0], late.front().speed_counts_x16[0]);
  EXPECT_LT(late.back().speed_counts_x16[0], 3700);
  EXPECT_GT(late.back().speed_counts_x16[0], 0);
}

TEST(Streamer, ASetpointsValidityRunsOutBeforeTheWatchdog) {
  EmulatedFirmware fw(200);
  StallingSource source;
  StreamOptions o = fast_options();
  o.valid_ms = 60;
  Recorder rec;
  std::atomic<bool> stop{false};
  const StreamResult r = stream_setpoints(fw.port(), source, o, rec, stop);
  EXPECT_EQ(r.end, StreamEnd::end_of_plan);
  const auto mid = during_stall(rec, 0.1);
  ASSERT_FALSE(mid.empty());
  EXPECT_NE(mid.front().faults & kFaultExpired, 0);
  EXPECT_EQ(mid.front().faults & kFaultWatchdog, 0);
}

TEST(Streamer, WaitsForTheFirmwaresHeartbeatAndNamesThePortWhenNoneComes) {
  PseudoTerminal silent = PseudoTerminal::open();  // a port with nothing behind it
  ReplaySource source(constant_schedule(0.1, 50.0, 0));
  StreamOptions o = fast_options();
  o.boot_timeout_ms = 300;
  StreamObserver none;
  std::atomic<bool> stop{false};
  const StreamResult r = stream_setpoints(silent.slave_path(), source, o, none, stop);
  EXPECT_EQ(r.end, StreamEnd::no_heartbeat);
  EXPECT_THAT(r.message, HasSubstr(silent.slave_path()));
  EXPECT_THAT(r.message, HasSubstr("HEARTBEAT"));
}

TEST(Streamer, ARefusedConfigEndsTheStreamBeforeAnySetpoint) {
  EmulatedFirmware fw;
  ReplaySource source(constant_schedule(0.2, 50.0, 100));
  StreamOptions o = fast_options();
  o.config.output_limit_pct = 150;  // out of range: NACK
  Recorder rec;
  std::atomic<bool> stop{false};
  const StreamResult r = stream_setpoints(fw.port(), source, o, rec, stop);
  EXPECT_EQ(r.end, StreamEnd::config_refused);
  EXPECT_EQ(r.stats.setpoints_sent, 0u);
  EXPECT_TRUE(r.stop_sent);
  EXPECT_THAT(r.message, HasSubstr("NACK"));
}

// A firmware that homes its steering at power-up refuses SETPOINTs until it
// is done: the streamer waits for TELEMETRY's homing bit to clear, then
// streams without a single NACK.
TEST(Streamer, WaitsWhileTheFirmwareHomesItsSteeringThenStreams) {
  EmulatedFirmware fw(200, std::array<std::int32_t, 4>{300, 150, 500, 0});
  ReplaySource source(constant_schedule(0.5, 50.0, 4000));
  Recorder rec;
  std::atomic<bool> stop{false};
  const StreamResult r = stream_setpoints(fw.port(), source, fast_options(), rec, stop);
  fw.halt();
  EXPECT_EQ(r.end, StreamEnd::end_of_plan) << r.message;
  EXPECT_EQ(r.stats.nacks_received, 0u);
  EXPECT_EQ(r.stats.setpoints_sent, 26u);
  EXPECT_THAT(rec.events, testing::Contains(HasSubstr("homing its steering")));
  EXPECT_THAT(rec.events, testing::Contains(std::string("steering homed")));
  ASSERT_FALSE(rec.telemetry.empty());
  // Homing begins with the CONFIG: the TELEMETRY after it says so.
  EXPECT_TRUE(std::any_of(rec.telemetry.begin(), rec.telemetry.end(), [](const Telemetry& t) { return (t.faults & kFaultHoming) != 0; }));
  EXPECT_EQ(rec.telemetry.back().faults & (kFaultHoming | kFaultNotHomed), 0);
  EXPECT_EQ(fw.emulator().faults() & kFaultNotHomed, 0);
}

TEST(Streamer, GivesUpOnHomingThatDoesNotFinishAndSendsStop) {
  EmulatedFirmware fw(200, std::array<std::int32_t, 4>{0, 0, 20000, 0});
  ReplaySource source(constant_schedule(0.5, 50.0, 4000));
  Recorder rec;
  std::atomic<bool> stop{false};
  StreamOptions o = fast_options();
  o.homing_timeout_ms = 300;
  const StreamResult r = stream_setpoints(fw.port(), source, o, rec, stop);
  fw.halt();
  EXPECT_EQ(r.end, StreamEnd::homing_timeout);
  EXPECT_TRUE(r.stop_sent);
  EXPECT_EQ(r.stats.setpoints_sent, 0u);
  EXPECT_THAT(r.message, HasSubstr("still homing"));
  EXPECT_THAT(r.message, HasSubstr(fw.port()));
}

TEST(Streamer, AStopRequestSendsStop) {
  EmulatedFirmware fw;
  ReplaySource source(constant_schedule(5.0, 50.0, 1000));
  Recorder rec;
  std::atomic<bool> stop{false};
  std::thread ctrl_c([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    stop = true;
  });
  const StreamResult r = stream_setpoints(fw.port(), source, fast_options(), rec, stop);
  ctrl_c.join();
  fw.halt();
  EXPECT_EQ(r.end, StreamEnd::user_stop);
  EXPECT_TRUE(r.stop_sent);
  EXPECT_LT(r.stats.setpoints_sent, 200u);
  EXPECT_EQ(fw.emulator().faults() & kFaultStopped, kFaultStopped);
}

TEST(Streamer, APortThatVanishesIsLinkLostAfterRetrying) {
  auto fw = std::make_unique<EmulatedFirmware>();
  ReplaySource source(constant_schedule(3.0, 50.0, 1000));
  Recorder rec;
  std::atomic<bool> stop{false};
  std::thread pull([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(700));
    fw->unplug();
  });
  const StreamResult r = stream_setpoints(fw->port(), source, fast_options(), rec, stop);
  pull.join();
  EXPECT_EQ(r.end, StreamEnd::link_lost);
  EXPECT_FALSE(r.stop_sent);  // attempted: the device was gone
  EXPECT_THAT(r.message, HasSubstr(fw->port()));
  EXPECT_GT(r.stats.setpoints_sent, 5u);
  EXPECT_THAT(rec.events, testing::Contains(HasSubstr("link lost")));
}

TEST(Streamer, ReconnectsWhenThePortComesBackAndFinishes) {
  // The host opens a stable name (as /dev/serial/by-id/... is); the device behind it changes.
  const std::string name = (std::filesystem::temp_directory_path() / ("rowpilot-test-" + std::to_string(::getpid()))).string();
  auto first = std::make_unique<EmulatedFirmware>();
  std::filesystem::remove(name);
  std::filesystem::create_symlink(first->port(), name);
  std::unique_ptr<EmulatedFirmware> second;
  ReplaySource source(constant_schedule(2.0, 50.0, 1000));
  StreamOptions o = fast_options();
  o.reconnect_timeout_ms = 3000;
  Recorder rec;
  std::atomic<bool> stop{false};
  std::thread replug([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    first->unplug();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    second = std::make_unique<EmulatedFirmware>();
    std::filesystem::remove(name);
    std::filesystem::create_symlink(second->port(), name);
  });
  const StreamResult r = stream_setpoints(name, source, o, rec, stop);
  replug.join();
  std::filesystem::remove(name);
  EXPECT_EQ(r.end, StreamEnd::end_of_plan) << r.message;
  EXPECT_EQ(r.stats.reconnects, 1u);
  EXPECT_TRUE(r.stop_sent);
  EXPECT_THAT(rec.events, testing::Contains(HasSubstr("reconnected")));
  second->halt();
  // The new firmware took the CONFIG again and every frame after the reconnection.
  EXPECT_EQ(second->emulator().faults() & kFaultConfig, 0);
  EXPECT_EQ(second->emulator().decode_errors(), 0u);
}

TEST(Streamer, RefusesARateOutOfRange) {
  ReplaySource source(constant_schedule(0.1, 50.0, 0));
  StreamOptions o;
  o.rate_hz = 0.0;
  StreamObserver none;
  std::atomic<bool> stop{false};
  EXPECT_THROW((void)stream_setpoints("/dev/null", source, o, none, stop), Error);
}

TEST(Streamer, APortThatDoesNotExistIsALinkError) {
  ReplaySource source(constant_schedule(0.1, 50.0, 0));
  StreamObserver none;
  std::atomic<bool> stop{false};
  try {
    (void)stream_setpoints("/dev/rowpilot-no-such-port", source, StreamOptions{}, none, stop);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::link);
    EXPECT_THAT(e.what(), HasSubstr("/dev/rowpilot-no-such-port"));
  }
}

}  // namespace
}  // namespace rowpilot::link
