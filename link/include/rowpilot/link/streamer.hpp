#pragma once
// The setpoint streamer: opens the firmware's serial port, waits for the
// firmware's first HEARTBEAT (opening a Mega's port resets it through DTR),
// sends CONFIG and waits for its ACK, waits while the firmware homes its
// steering (TELEMETRY's homing bit), then sends a source's SETPOINTs at a
// fixed rate while it reads TELEMETRY, HEARTBEAT, ACK/NACK and ERROR frames
// between sends. On the end of the source, a stop request (Ctrl-C) or any
// error it sends STOP. A port that vanishes is reopened for a while (the
// firmware reboots on reopen: the streamer waits for its HEARTBEAT again and
// resumes at the current time); if it does not come back the result says
// link_lost (STOP could not be sent).
//
// Every decision is link::StreamSession's (stream_session.hpp), which does
// no I/O; stream_setpoints is its driver. One thread does everything: poll()
// on the port with the time to the session's next wake-up as timeout, so
// telemetry is read while the stream waits, and a reconnection never races
// a reader thread for the descriptor.

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/link/protocol/messages.hpp"

namespace rowpilot::link {

struct SourceStep {
  enum class Kind {
    setpoint,  // send this setpoint now
    pending,   // nothing new (a live source that is late): send nothing; the firmware's watchdog guards this
    finished,  // the end: send STOP (end of plan)
  };
  Kind kind = Kind::finished;
  protocol::Setpoint setpoint{};
};

class SetpointSource {
 public:
  virtual ~SetpointSource() = default;
  // Called once per send period with the time since streaming began.
  virtual SourceStep next(double t_s) = 0;
  // The length of the stream when it is known (a replay), for progress; 0 otherwise.
  [[nodiscard]] virtual double duration_s() const noexcept { return 0.0; }
};

struct TimedSetpoint {
  double t_s = 0.0;
  protocol::Setpoint setpoint{};
};

// Open-loop replay of a schedule, as on the paper's bench: at time t the
// latest setpoint with t_s <= t (zero-order hold), finished once t passes the
// last setpoint's time. Throws rowpilot::Error (bad_input) for an empty
// schedule or times that are not finite and non-decreasing.
class ReplaySource final : public SetpointSource {
 public:
  explicit ReplaySource(std::vector<TimedSetpoint> schedule);
  SourceStep next(double t_s) override;
  [[nodiscard]] double duration_s() const noexcept override { return schedule_.back().t_s; }

 private:
  std::vector<TimedSetpoint> schedule_;
  std::size_t at_ = 0;
};

// Another source cut at limit_s (0: not cut): finished once t passes the
// limit, and the limit is its duration. `inner` must outlive it.
class TimeLimitedSource final : public SetpointSource {
 public:
  TimeLimitedSource(SetpointSource& inner, double limit_s) : inner_(inner), limit_s_(limit_s) {}
  SourceStep next(double t_s) override;
  [[nodiscard]] double duration_s() const noexcept override { return limit_s_ > 0.0 ? limit_s_ : inner_.duration_s(); }

 private:
  SetpointSource& inner_;
  double limit_s_;
};

struct StreamOptions {
  int baud = 115200;
  double rate_hz = 50.0;            // SETPOINTs per second
  std::uint16_t valid_ms = 100;     // each SETPOINT's validity (0: until the next one)
  int boot_timeout_ms = 5000;       // for the first HEARTBEAT after (re)opening the port
  int reconnect_timeout_ms = 5000;  // how long a vanished port is retried
  int ack_timeout_ms = 500;         // for the ACK of CONFIG
  int homing_timeout_ms = 30000;    // for the firmware's steering homing (a whole turn takes 8 s)
  // Sent after each boot, before anything else (to_wire_config of the
  // profile): the firmware moves nothing until it has accepted one.
  protocol::Config config;
  double linger_s = 0.5;  // telemetry still logged after STOP
  double progress_period_s = 0.5;
};

enum class StreamEnd {
  end_of_plan,     // the source finished; STOP sent
  user_stop,       // stop requested; STOP sent
  link_lost,       // the port vanished and did not come back; STOP attempted
  no_heartbeat,    // the firmware never announced itself after opening
  config_refused,  // the firmware answered CONFIG with NACK, or not at all
  homing_timeout,  // the firmware was still homing its steering at the homing timeout; STOP sent
  estop,           // the firmware reported its emergency stop pressed; STOP sent
};
[[nodiscard]] std::string_view to_string(StreamEnd end) noexcept;

// TELEMETRY's fault bits by name ("watchdog, not homed"), "none" without one.
[[nodiscard]] std::string describe_faults(std::uint16_t faults);

struct StreamStats {
  std::uint32_t frames_sent = 0;
  std::uint32_t setpoints_sent = 0;
  std::uint32_t frames_received = 0;
  std::uint32_t telemetry_received = 0;
  std::uint32_t heartbeats_received = 0;
  std::uint32_t nacks_received = 0;
  std::uint32_t firmware_errors = 0;    // ERROR frames: the firmware rejected bytes we sent
  std::uint32_t decode_errors = 0;      // bytes from the firmware that failed CRC or framing
  std::uint32_t received_seq_gaps = 0;  // firmware frames missing from its sequence
  std::uint32_t late_ticks = 0;         // send periods the host missed entirely
  std::uint32_t reconnects = 0;
  std::uint16_t last_seq_sent = 0;
  std::optional<std::uint16_t> firmware_last_seq;  // what the latest TELEMETRY says it last received
  std::uint16_t firmware_faults = 0;               // latest TELEMETRY
  std::uint16_t firmware_stale_setpoints = 0;      // SETPOINTs it dropped as replays or duplicates (latest TELEMETRY)
  std::optional<double> config_round_trip_ms;      // CONFIG sent to ACK received, when it was
  double stream_time_s = 0.0;                      // time since streaming began
};

struct StreamResult {
  StreamEnd end = StreamEnd::end_of_plan;
  bool stop_sent = false;  // false only when the port was gone when STOP was attempted
  std::string message;     // what went wrong, naming the port, for the ends that are errors
  StreamStats stats;
};

enum class Direction { host_to_firmware, firmware_to_host };

// Callbacks on the streaming thread. host_time_s counts from the first open.
class StreamObserver {
 public:
  virtual ~StreamObserver() = default;
  virtual void on_frame(double host_time_s, Direction direction, const protocol::Frame& frame, double stream_time_s) {
    (void)host_time_s, (void)direction, (void)frame, (void)stream_time_s;
  }
  virtual void on_event(double host_time_s, std::string_view text) { (void)host_time_s, (void)text; }
  virtual void on_progress(const StreamStats& stats, double duration_s) { (void)stats, (void)duration_s; }
};

// Throws rowpilot::Error: bad_input for invalid options, link when the port
// cannot be opened at all. Every later failure is a StreamResult.
[[nodiscard]] StreamResult stream_setpoints(const std::string& port_path, SetpointSource& source, const StreamOptions& options,
                                            StreamObserver& observer, const std::atomic<bool>& stop_requested);

}  // namespace rowpilot::link
