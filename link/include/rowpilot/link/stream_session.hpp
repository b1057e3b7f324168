#pragma once
// The streamer's session as a state machine that does no I/O and reads no
// clock: it is told the time, the bytes that arrived and what happened to
// the port, and it says what to send, whether to (re)open or close the port,
// and when to call it again. stream_setpoints (streamer.hpp) drives it on a
// serial port in real time; tests drive it against the firmware emulator in
// simulated time.
//
// The session: wait for the firmware's first HEARTBEAT (boot_timeout_ms),
// send CONFIG when there is one and wait for its ACK (ack_timeout_ms), wait
// for the first TELEMETRY (ack_timeout_ms; a firmware that sends none is not
// waited for) and, while its homing bit is set, for the homing to end
// (homing_timeout_ms); then one SETPOINT per send period, the source sampled
// at each period's nominal time. On the end of the source, a stop request or
// a failed step it sends STOP and keeps reading for linger_s. A port that
// fails is closed and reopened every 100 ms for reconnect_timeout_ms, each
// time through HEARTBEAT, CONFIG and homing again; the stream then resumes
// at the current time.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rowpilot/link/protocol/wire.hpp"
#include "rowpilot/link/streamer.hpp"

namespace rowpilot::link {

// What the driver is to do after a step, in this order: write `bytes`, close
// the port, open it (then report port_opened or port_failed). Then call
// step() again when bytes arrive or by `wake_at_s`, whichever is first.
// Before the first step the driver opens the port and reports it.
struct SessionOutput {
  std::vector<std::uint8_t> bytes;
  bool close_port = false;
  bool open_port = false;
  double wake_at_s = 0.0;
  std::optional<StreamResult> result;  // set once: the session has ended
};

class StreamSession {
 public:
  // `port_name` names the port in messages. Throws rowpilot::Error
  // (bad_input) for invalid options. `source` and `observer` must outlive it.
  StreamSession(std::string port_name, const StreamOptions& options, SetpointSource& source, StreamObserver& observer);

  // Events; every time is in seconds on the driver's clock (the same clock
  // throughout, e.g. since the port was first opened).
  void port_opened(double now_s);
  // Opening, reading or writing failed; `why` names the port and the error.
  void port_failed(double now_s, const std::string& why);
  void bytes_received(const std::uint8_t* data, std::size_t n, double now_s);
  void request_stop() noexcept { stop_requested_ = true; }

  // Advances to now_s and says what to do.
  [[nodiscard]] SessionOutput step(double now_s);

  [[nodiscard]] const StreamStats& stats() const noexcept { return stats_; }
  [[nodiscard]] bool ended() const noexcept { return result_given_; }

 private:
  enum class State {
    opening,          // waiting for the driver to open the port
    booting,          // for the first HEARTBEAT
    configuring,      // for the ACK of CONFIG
    first_telemetry,  // for the first TELEMETRY: is the firmware homing?
    homing,           // for the homing bit to clear
    streaming,
    reconnect_wait,  // the port is closed; the next open is due at retry_at_
    stopping,        // STOP handed to the driver; written unless it fails
    lingering,       // reading after STOP until deadline_
    ended,
  };

  void handle(const protocol::Frame& frame, double now_s);
  void send(const protocol::Frame& frame, double now_s, SessionOutput& out);
  void event(double now_s, const std::string& text);
  // The session's waits before streaming, each either done, still waiting,
  // or failed (the stream cannot start: finished or retried).
  bool advance_setup(double now_s, SessionOutput& out);
  bool advance_booting(double now_s, SessionOutput& out);
  bool advance_configuring(double now_s, SessionOutput& out);
  bool advance_first_telemetry(double now_s, SessionOutput& out);
  bool advance_homing(double now_s, SessionOutput& out);
  void setup_failed(double now_s, StreamEnd end, SessionOutput& out);
  void ready(double now_s);
  void stream(double now_s, SessionOutput& out);
  void finish(double now_s, StreamEnd end, bool send_stop, protocol::StopReason reason, SessionOutput& out);
  void end_now(double now_s, SessionOutput& out);
  double stream_time(double now_s) const noexcept { return stream_start_ ? now_s - *stream_start_ : 0.0; }

  std::string port_;
  StreamOptions o_;
  SetpointSource& source_;
  StreamObserver& observer_;
  State state_ = State::opening;
  bool stop_requested_ = false;
  bool estop_ = false;  // a TELEMETRY said the emergency stop was pressed
  bool opened_once_ = false;
  bool reconnecting_ = false;  // the waits belong to a reconnection
  double deadline_ = 0.0;      // of the current wait
  double reconnect_deadline_ = 0.0;
  double retry_at_ = 0.0;
  std::string lost_why_;
  std::uint32_t heartbeats_before_ = 0, telemetry_before_ = 0;
  std::optional<double> stream_start_;
  std::uint64_t tick_ = 0;  // the next send period's index since the stream began
  double next_tick_ = 0.0, next_progress_ = 0.0;
  protocol::Decoder decoder_;
  std::uint16_t seq_ = 0;
  std::optional<std::uint16_t> last_rx_seq_;
  std::optional<std::pair<std::uint16_t, double>> pending_config_;
  bool config_acked_ = false, config_nacked_ = false;
  std::string message_;
  StreamResult result_;  // being finished
  bool result_given_ = false;
  StreamStats stats_;
};

}  // namespace rowpilot::link
