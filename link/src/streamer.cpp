#include "rowpilot/link/streamer.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include "rowpilot/core/error.hpp"
#include "rowpilot/link/serial_port.hpp"

namespace rowpilot::link {

using namespace protocol;
using Clock = std::chrono::steady_clock;

std::string_view to_string(StreamEnd end) noexcept {
  switch (end) {
    case StreamEnd::end_of_plan: return "end of plan";
    case StreamEnd::user_stop: return "stopped by the user";
    case StreamEnd::link_lost: return "link lost";
    case StreamEnd::no_heartbeat: return "no heartbeat from the firmware";
    case StreamEnd::config_refused: return "configuration refused";
    case StreamEnd::homing_timeout: return "steering homing did not finish";
  }
  return "?";
}

ReplaySource::ReplaySource(std::vector<TimedSetpoint> schedule) : schedule_(std::move(schedule)) {
  if (schedule_.empty()) throw_bad_input("the setpoint schedule is empty");
  for (std::size_t i = 0; i < schedule_.size(); ++i) {
    const double t = schedule_[i].t_s;
    if (!std::isfinite(t) || t < 0.0 || (i > 0 && t < schedule_[i - 1].t_s)) {
      throw_bad_input("setpoint " + std::to_string(i) + ": time " + std::to_string(t) +
                      " s is not finite, negative or earlier than the one before");
    }
  }
}

SourceStep ReplaySource::next(double t_s) {
  if (t_s > schedule_.back().t_s) return {SourceStep::Kind::finished, {}};
  while (at_ + 1 < schedule_.size() && schedule_[at_ + 1].t_s <= t_s) ++at_;
  return {SourceStep::Kind::setpoint, schedule_[at_].setpoint};
}

namespace {

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

class Session {
 public:
  Session(std::string path, const StreamOptions& o, StreamObserver& obs, const std::atomic<bool>& stop)
      : path_(std::move(path)), o_(o), obs_(obs), stop_(stop), opened_(Clock::now()) {}

  StreamResult run(SetpointSource& source) {
    port_.emplace(SerialPort::open(path_, o_.baud));  // a port that is not there at all is an Error
    event("opened " + path_ + " at " + std::to_string(o_.baud) + " baud");
    try {
      if (!boot()) return finish(StreamEnd::no_heartbeat, false);
      const bool configured = !o_.config || configure();
      // A stop request cuts the waits short: it is not the firmware's failure.
      if (stop_.load()) return finish(StreamEnd::user_stop, true, StopReason::user);
      if (!configured) return finish(StreamEnd::config_refused, true);
      if (!homed()) return finish(stop_.load() ? StreamEnd::user_stop : StreamEnd::homing_timeout, true,
                                  stop_.load() ? StopReason::user : StopReason::error);
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::link) throw;
      if (!reconnect(e.what())) return lost(e.what());
    }
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o_.rate_hz));
    stream_start_ = Clock::now();
    Clock::time_point next_tick = *stream_start_;
    Clock::time_point next_progress = *stream_start_;
    for (;;) {
      try {
        if (stop_.load()) return finish(StreamEnd::user_stop, true, StopReason::user);
        const Clock::time_point now = Clock::now();
        stats_.stream_time_s = seconds(now - *stream_start_);
        if (now >= next_progress) {
          obs_.on_progress(stats_, source.duration_s());
          next_progress += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o_.progress_period_s));
        }
        if (now >= next_tick) {
          // The source is sampled at the tick's nominal time, not at the
          // moment the loop got there: the schedule is replayed exactly.
          const SourceStep step = source.next(seconds(next_tick - *stream_start_));
          if (step.kind == SourceStep::Kind::finished) return finish(StreamEnd::end_of_plan, true, StopReason::end_of_plan);
          if (step.kind == SourceStep::Kind::setpoint) {
            Setpoint s = step.setpoint;
            s.valid_ms = o_.valid_ms;
            send(to_frame(s, next_seq()));
            ++stats_.setpoints_sent;
          }
          next_tick += period;
          // A host that falls behind catches up (the schedule is sampled at
          // nominal times, so every setpoint is still sent); one that is more
          // than ten periods behind skips ahead rather than burst.
          if (now - next_tick > 10 * period) {
            stats_.late_ticks += static_cast<std::uint32_t>((now - next_tick) / period);
            next_tick = now + period;
          }
        }
        receive_until(next_tick);
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::link) throw;
        if (!reconnect(e.what())) return lost(e.what());
      }
    }
  }

 private:
  std::uint16_t next_seq() { return seq_++; }

  double host_time() const { return seconds(Clock::now() - opened_); }
  double stream_time() const { return stream_start_ ? seconds(Clock::now() - *stream_start_) : 0.0; }
  void event(const std::string& text) { obs_.on_event(host_time(), text); }

  void send(const Frame& f) {
    std::uint8_t wire[kMaxEncoded];
    const std::size_t n = encode(f, wire, sizeof wire);
    obs_.on_frame(host_time(), Direction::host_to_firmware, f, stream_time());
    port_->write(wire, n, 500);
    ++stats_.frames_sent;
    stats_.last_seq_sent = f.seq;
  }

  // Reads and handles what arrives until `deadline`, or until `done` holds
  // (checked after each read), or, when interruptible, a stop is requested.
  // Returns done().
  template <typename Done>
  bool receive_until(Clock::time_point deadline, Done done, bool interruptible = true) {
    std::uint8_t buffer[256];
    for (;;) {
      if (done()) return true;
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0 || (interruptible && stop_.load())) return false;
      const std::size_t n = port_->read(buffer, sizeof buffer, static_cast<int>(std::min<long long>(left, 50)));
      for (std::size_t i = 0; i < n; ++i) {
        const DecodeStatus s = decoder_.feed(buffer[i]);
        if (s == DecodeStatus::frame) {
          handle(decoder_.frame());
        } else if (s != DecodeStatus::incomplete && s != DecodeStatus::empty) {
          ++stats_.decode_errors;
        }
      }
    }
  }
  bool receive_until(Clock::time_point deadline) {
    return receive_until(deadline, [] { return false; });
  }

  void handle(const Frame& f) {
    obs_.on_frame(host_time(), Direction::firmware_to_host, f, stream_time());
    ++stats_.frames_received;
    if (last_rx_seq_ && f.seq != static_cast<std::uint16_t>(*last_rx_seq_ + 1)) {
      stats_.received_seq_gaps += static_cast<std::uint16_t>(f.seq - *last_rx_seq_ - 1);
    }
    last_rx_seq_ = f.seq;
    switch (f.type) {
      case FrameType::telemetry: {
        Telemetry t;
        if (parse(f, t)) {
          ++stats_.telemetry_received;
          stats_.firmware_last_seq = t.last_seq;
          stats_.firmware_faults = t.faults;
        }
        return;
      }
      case FrameType::heartbeat: ++stats_.heartbeats_received; return;
      case FrameType::ack: {
        Ack a;
        if (parse(f, a) && pending_config_ && a.seq == pending_config_->first) {
          stats_.config_round_trip_ms = 1e3 * seconds(Clock::now() - pending_config_->second);
          config_acked_ = true;
        }
        return;
      }
      case FrameType::nack: {
        ++stats_.nacks_received;
        Nack n;
        if (parse(f, n) && pending_config_ && n.seq == pending_config_->first) config_nacked_ = true;
        return;
      }
      case FrameType::error: {
        ++stats_.firmware_errors;
        ErrorReport r;
        if (parse(f, r)) event("firmware reports error code " + std::to_string(static_cast<int>(r.code)) + " (" +
                               std::to_string(r.count) + " so far)");
        return;
      }
      case FrameType::setpoint:
      case FrameType::stop:
      case FrameType::config: return;  // host frames: a loopback or a confused peer; logged, ignored
    }
  }

  // Waits for the firmware's first HEARTBEAT: it is up and past its bootloader.
  bool boot() {
    const std::uint32_t before = stats_.heartbeats_received;
    const auto deadline = Clock::now() + std::chrono::milliseconds(o_.boot_timeout_ms);
    if (receive_until(deadline, [&] { return stats_.heartbeats_received != before; })) {
      event("firmware is up");
      return true;
    }
    if (stop_.load()) return true;  // the caller sees the request and stops
    message_ = path_ + ": no HEARTBEAT from the firmware within " + std::to_string(o_.boot_timeout_ms) +
               " ms (is the rowpilot firmware running, at " + std::to_string(o_.baud) + " baud?)";
    return false;
  }

  bool configure() {
    const std::uint16_t seq = next_seq();
    pending_config_.emplace(seq, Clock::now());
    config_acked_ = config_nacked_ = false;
    send(to_frame(*o_.config, seq));
    const auto deadline = Clock::now() + std::chrono::milliseconds(o_.ack_timeout_ms);
    receive_until(deadline, [&] { return config_acked_ || config_nacked_; });
    pending_config_.reset();
    if (config_acked_) {
      event("CONFIG acknowledged");
      return true;
    }
    message_ = path_ + (config_nacked_ ? ": the firmware refused CONFIG (NACK): a value is out of its range"
                                       : ": no ACK for CONFIG within " + std::to_string(o_.ack_timeout_ms) + " ms");
    return false;
  }

  // Waits while the firmware homes its steering (TELEMETRY's homing bit): it
  // refuses SETPOINTs meanwhile. A firmware that sends no TELEMETRY within
  // the ACK timeout is not waited for.
  bool homed() {
    const std::uint32_t before = stats_.telemetry_received;
    const auto first = Clock::now() + std::chrono::milliseconds(o_.ack_timeout_ms);
    if (!receive_until(first, [&] { return stats_.telemetry_received != before; })) return !stop_.load();
    if ((stats_.firmware_faults & kFaultHoming) == 0) return true;
    event("the firmware is homing its steering; waiting up to " + std::to_string(o_.homing_timeout_ms) + " ms");
    const auto deadline = Clock::now() + std::chrono::milliseconds(o_.homing_timeout_ms);
    if (receive_until(deadline, [&] { return (stats_.firmware_faults & kFaultHoming) == 0; })) {
      event((stats_.firmware_faults & kFaultNotHomed) != 0
                ? "homing ended without every switch: the steering counts from where it stopped (fault 'not homed')"
                : "steering homed");
      return true;
    }
    if (!stop_.load()) {
      message_ = path_ + ": the firmware was still homing its steering after " + std::to_string(o_.homing_timeout_ms) +
                 " ms (a home switch that does not switch?)";
    }
    return false;
  }

  bool reconnect(const std::string& why) {
    event(std::string("link lost: ") + why);
    try_stop(StopReason::link_lost);
    port_.reset();
    decoder_ = Decoder{};
    last_rx_seq_.reset();
    const auto deadline = Clock::now() + std::chrono::milliseconds(o_.reconnect_timeout_ms);
    while (Clock::now() < deadline && !stop_.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      try {
        port_.emplace(SerialPort::open(path_, o_.baud));
        if (!boot()) {
          port_.reset();
          continue;
        }
        if ((o_.config && !configure()) || !homed()) {
          port_.reset();
          continue;
        }
        ++stats_.reconnects;
        event("reconnected");
        return true;
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::link) throw;
        port_.reset();
      }
    }
    message_ = why;
    return false;
  }

  // STOP, if the port takes it. Returns whether it was written.
  bool try_stop(StopReason reason) {
    if (!port_) return false;
    try {
      send(to_frame(Stop{reason}, next_seq()));
      return true;
    } catch (const Error&) {
      return false;
    }
  }

  StreamResult lost(const std::string& why) {
    StreamResult r;
    r.end = StreamEnd::link_lost;
    r.stop_sent = try_stop(StopReason::link_lost);
    r.message = why + (r.stop_sent ? "" : "; STOP could not be sent");
    r.stats = stats_;
    return r;
  }

  StreamResult finish(StreamEnd end, bool send_stop, StopReason reason = StopReason::error) {
    StreamResult r;
    r.end = end;
    r.message = message_;
    if (send_stop) r.stop_sent = try_stop(reason);
    if (r.stop_sent) {
      try {
        const auto linger = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o_.linger_s));
        receive_until(Clock::now() + linger, [] { return false; }, false);
      } catch (const Error& e) {
        event(std::string("after STOP: ") + e.what());
      }
    }
    stats_.stream_time_s = stream_time();
    r.stats = stats_;
    return r;
  }

  std::string path_;
  const StreamOptions& o_;
  StreamObserver& obs_;
  const std::atomic<bool>& stop_;
  Clock::time_point opened_;
  std::optional<Clock::time_point> stream_start_;
  std::optional<SerialPort> port_;
  Decoder decoder_;
  std::uint16_t seq_ = 0;
  std::optional<std::uint16_t> last_rx_seq_;
  std::optional<std::pair<std::uint16_t, Clock::time_point>> pending_config_;
  bool config_acked_ = false;
  bool config_nacked_ = false;
  std::string message_;
  StreamStats stats_;
};

}  // namespace

StreamResult stream_setpoints(const std::string& port_path, SetpointSource& source, const StreamOptions& options,
                              StreamObserver& observer, const std::atomic<bool>& stop_requested) {
  if (!(options.rate_hz > 0.0 && options.rate_hz <= 1000.0)) throw_bad_input("stream rate must be in (0, 1000] Hz");
  if (options.boot_timeout_ms < 0 || options.reconnect_timeout_ms < 0 || options.ack_timeout_ms < 0 ||
      options.homing_timeout_ms < 0 ||
      !(options.linger_s >= 0.0) || !(options.progress_period_s > 0.0)) {
    throw_bad_input("stream timeouts must not be negative");
  }
  Session session(port_path, options, observer, stop_requested);
  return session.run(source);
}

}  // namespace rowpilot::link
