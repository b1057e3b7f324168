#include "rowpilot/link/stream_session.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/error.hpp"

namespace rowpilot::link {

using namespace protocol;

namespace {

constexpr double kRetryPeriodS = 0.1;  // between attempts to reopen a failed port

double ms(int value) { return 1e-3 * value; }

}  // namespace

StreamSession::StreamSession(std::string port_name, const StreamOptions& options, SetpointSource& source, StreamObserver& observer)
    : port_(std::move(port_name)), o_(options), source_(source), observer_(observer) {
  if (!(o_.rate_hz > 0.0 && o_.rate_hz <= 1000.0)) throw_bad_input("stream rate must be in (0, 1000] Hz");
  if (o_.boot_timeout_ms < 0 || o_.reconnect_timeout_ms < 0 || o_.ack_timeout_ms < 0 || o_.homing_timeout_ms < 0 || !(o_.linger_s >= 0.0) ||
      !(o_.progress_period_s > 0.0)) {
    throw_bad_input("stream timeouts must not be negative");
  }
}

void StreamSession::event(double now_s, const std::string& text) { observer_.on_event(now_s, text); }

void StreamSession::send(const Frame& f, double now_s, SessionOutput& out) {
  std::uint8_t wire[kMaxEncoded];
  const std::size_t n = encode(f, wire, sizeof wire);
  observer_.on_frame(now_s, Direction::host_to_firmware, f, stream_time(now_s));
  out.bytes.insert(out.bytes.end(), wire, wire + n);
  ++stats_.frames_sent;
  stats_.last_seq_sent = f.seq;
}

void StreamSession::port_opened(double now_s) {
  if (state_ != State::opening) return;
  if (!opened_once_) event(now_s, "opened " + port_ + " at " + std::to_string(o_.baud) + " baud");
  opened_once_ = true;
  decoder_ = Decoder{};
  last_rx_seq_.reset();
  state_ = State::booting;
  heartbeats_before_ = stats_.heartbeats_received;
  deadline_ = now_s + ms(o_.boot_timeout_ms);
}

void StreamSession::port_failed(double now_s, const std::string& why) {
  switch (state_) {
    case State::opening:
      if (!reconnecting_) {
        // The first open: the port is not there at all.
        message_ = why;
        result_.end = StreamEnd::link_lost;
        state_ = State::ended;
        return;
      }
      state_ = State::reconnect_wait;
      retry_at_ = now_s + kRetryPeriodS;
      return;
    case State::stopping:
      // STOP did not get out.
      result_.stop_sent = false;
      state_ = State::ended;
      return;
    case State::lingering:
      event(now_s, "after STOP: " + why);
      state_ = State::ended;
      return;
    case State::reconnect_wait:
    case State::ended:
      return;
    case State::booting:
    case State::configuring:
    case State::first_telemetry:
    case State::homing:
      if (reconnecting_) {
        // This attempt failed; the next one after a pause.
        state_ = State::reconnect_wait;
        retry_at_ = now_s + kRetryPeriodS;
        return;
      }
      [[fallthrough]];
    case State::streaming:
      event(now_s, "link lost: " + why);
      lost_why_ = why;
      reconnecting_ = true;
      reconnect_deadline_ = now_s + ms(o_.reconnect_timeout_ms);
      state_ = State::reconnect_wait;
      retry_at_ = now_s + kRetryPeriodS;
      return;
  }
}

void StreamSession::bytes_received(const std::uint8_t* data, std::size_t n, double now_s) {
  if (state_ == State::opening || state_ == State::reconnect_wait || state_ == State::ended) return;
  for (std::size_t i = 0; i < n; ++i) {
    const DecodeStatus s = decoder_.feed(data[i]);
    if (s == DecodeStatus::frame) {
      handle(decoder_.frame(), now_s);
    } else if (s != DecodeStatus::incomplete && s != DecodeStatus::empty) {
      ++stats_.decode_errors;
    }
  }
}

void StreamSession::handle(const Frame& f, double now_s) {
  observer_.on_frame(now_s, Direction::firmware_to_host, f, stream_time(now_s));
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
        if ((t.status & kStatusReceived) != 0) stats_.firmware_last_seq = t.last_seq;
        stats_.firmware_faults = t.faults;
        stats_.firmware_stale_setpoints = t.stale_setpoints;
        if ((t.faults & kFaultEStop) != 0 && !estop_) {
          estop_ = true;
          message_ = port_ +
                     ": the firmware's emergency stop was pressed: the drive is cut and the steering held; release it, "
                     "and a STOP (the next stream sends one) clears the fault";
        }
      }
      return;
    }
    case FrameType::heartbeat:
      ++stats_.heartbeats_received;
      return;
    case FrameType::ack: {
      Ack a;
      if (parse(f, a) && pending_config_ && a.seq == pending_config_->first) {
        stats_.config_round_trip_ms = 1e3 * (now_s - pending_config_->second);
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
      if (parse(f, r)) {
        event(now_s,
              "firmware reports error code " + std::to_string(static_cast<int>(r.code)) + " (" + std::to_string(r.count) + " so far)");
      }
      return;
    }
    case FrameType::setpoint:
    case FrameType::stop:
    case FrameType::config:
      return;  // host frames: a loopback or a confused peer; logged, ignored
  }
}

// A wait before streaming that cannot be met: the stream ends, or, during
// a reconnection, this attempt does (a stop request ends the reconnection).
void StreamSession::setup_failed(double now_s, StreamEnd end, SessionOutput& out) {
  if (reconnecting_ && end != StreamEnd::estop) {
    out.close_port = true;
    state_ = State::reconnect_wait;
    retry_at_ = now_s + kRetryPeriodS;
    return;
  }
  if (stop_requested_) {
    message_.clear();
    finish(now_s, StreamEnd::user_stop, true, StopReason::user, out);
    return;
  }
  finish(now_s, end, end != StreamEnd::no_heartbeat, StopReason::error, out);
}

bool StreamSession::advance_setup(double now_s, SessionOutput& out) {
  switch (state_) {
    case State::booting:
      return advance_booting(now_s, out);
    case State::configuring:
      return advance_configuring(now_s, out);
    case State::first_telemetry:
      return advance_first_telemetry(now_s, out);
    case State::homing:
      return advance_homing(now_s, out);
    default:
      return false;
  }
}

// Waiting for the first HEARTBEAT after (re)opening the port.
bool StreamSession::advance_booting(double now_s, SessionOutput& out) {
  const bool stop = stop_requested_;
  if (stats_.heartbeats_received != heartbeats_before_) {
    event(now_s, "firmware is up");
    const std::uint16_t seq = seq_++;
    pending_config_.emplace(seq, now_s);
    config_acked_ = config_nacked_ = false;
    send(to_frame(o_.config, seq), now_s, out);
    state_ = State::configuring;
    deadline_ = now_s + ms(o_.ack_timeout_ms);
    return true;
  }
  if (stop || now_s >= deadline_) {
    if (!stop) {
      message_ = port_ + ": no HEARTBEAT from the firmware within " + std::to_string(o_.boot_timeout_ms) +
                 " ms (is the rowpilot firmware running, at " + std::to_string(o_.baud) + " baud?)";
    }
    setup_failed(now_s, StreamEnd::no_heartbeat, out);
    return true;
  }
  return false;
}

// CONFIG sent, waiting for its ACK.
bool StreamSession::advance_configuring(double now_s, SessionOutput& out) {
  const bool stop = stop_requested_;
  if (config_acked_) {
    pending_config_.reset();
    event(now_s, "CONFIG acknowledged");
    state_ = State::first_telemetry;
    telemetry_before_ = stats_.telemetry_received;
    deadline_ = now_s + ms(o_.ack_timeout_ms);
    return true;
  }
  if (config_nacked_ || stop || now_s >= deadline_) {
    pending_config_.reset();
    if (!stop) {
      message_ = port_ + (config_nacked_ ? ": the firmware refused CONFIG (NACK): a value is out of its range"
                                         : ": no ACK for CONFIG within " + std::to_string(o_.ack_timeout_ms) + " ms");
    }
    setup_failed(now_s, StreamEnd::config_refused, out);
    return true;
  }
  return false;
}

// Waiting for the first TELEMETRY, which says whether the steering is homing.
bool StreamSession::advance_first_telemetry(double now_s, SessionOutput& out) {
  if (estop_) {
    setup_failed(now_s, StreamEnd::estop, out);
    return true;
  }
  if (stats_.telemetry_received != telemetry_before_) {
    if ((stats_.firmware_faults & kFaultHoming) == 0) {
      // A board without home switches (or one that homed before): it says which.
      if ((stats_.firmware_faults & kFaultNotHomed) != 0) {
        event(now_s, "the steering is not homed: it counts from its power-up angle (fault 'not homed'; no home switches)");
      }
      ready(now_s);
    } else {
      event(now_s, "the firmware is homing its steering; waiting up to " + std::to_string(o_.homing_timeout_ms) + " ms");
      state_ = State::homing;
      deadline_ = now_s + ms(o_.homing_timeout_ms);
    }
    return true;
  }
  if (stop_requested_) {
    setup_failed(now_s, StreamEnd::user_stop, out);
    return true;
  }
  if (now_s >= deadline_) {  // a firmware that sends no TELEMETRY is not waited for
    ready(now_s);
    return true;
  }
  return false;
}

// Waiting for the homing to end.
bool StreamSession::advance_homing(double now_s, SessionOutput& out) {
  const bool stop = stop_requested_;
  if ((stats_.firmware_faults & kFaultHoming) == 0) {
    event(now_s, (stats_.firmware_faults & kFaultNotHomed) != 0
                     ? "homing ended without every switch: the steering counts from where it stopped (fault 'not homed')"
                     : "steering homed");
    ready(now_s);
    return true;
  }
  if (stop || now_s >= deadline_) {
    if (!stop) {
      message_ = port_ + ": the firmware was still homing its steering after " + std::to_string(o_.homing_timeout_ms) +
                 " ms (a home switch that does not switch?)";
    }
    setup_failed(now_s, StreamEnd::homing_timeout, out);
    return true;
  }
  return false;
}

void StreamSession::ready(double now_s) {
  state_ = State::streaming;
  if (reconnecting_) {
    reconnecting_ = false;
    ++stats_.reconnects;
    event(now_s, "reconnected");
    return;  // the schedule goes on where the clock is
  }
  stream_start_ = now_s;
  tick_ = 0;
  next_tick_ = now_s;
  next_progress_ = now_s;
}

void StreamSession::stream(double now_s, SessionOutput& out) {
  if (estop_) {
    event(now_s, "emergency stop pressed");
    finish(now_s, StreamEnd::estop, true, StopReason::error, out);
    return;
  }
  if (stop_requested_) {
    finish(now_s, StreamEnd::user_stop, true, StopReason::user, out);
    return;
  }
  stats_.stream_time_s = now_s - *stream_start_;
  if (now_s >= next_progress_) {
    observer_.on_progress(stats_, source_.duration_s());
    next_progress_ += o_.progress_period_s;
  }
  const double period = 1.0 / o_.rate_hz;
  if (now_s >= next_tick_) {
    // The source is sampled at the tick's nominal time, not when the step
    // came: the schedule is replayed exactly.
    const SourceStep step = source_.next(static_cast<double>(tick_) / o_.rate_hz);
    if (step.kind == SourceStep::Kind::finished) {
      finish(now_s, StreamEnd::end_of_plan, true, StopReason::end_of_plan, out);
      return;
    }
    if (step.kind == SourceStep::Kind::setpoint) {
      Setpoint s = step.setpoint;
      s.valid_ms = o_.valid_ms;
      send(to_frame(s, seq_++), now_s, out);
      ++stats_.setpoints_sent;
    }
    // Tick n is due at n periods after the start, counted, not summed: the
    // nominal times carry no rounding drift.
    next_tick_ = *stream_start_ + static_cast<double>(++tick_) / o_.rate_hz;
    // A driver that falls behind catches up (every setpoint is still sent);
    // one more than ten periods behind skips ahead rather than burst.
    if (now_s - next_tick_ > 10.0 * period) {
      stats_.late_ticks += static_cast<std::uint32_t>((now_s - next_tick_) / period);
      tick_ = static_cast<std::uint64_t>(std::floor((now_s - *stream_start_) * o_.rate_hz)) + 1;
      next_tick_ = *stream_start_ + static_cast<double>(tick_) / o_.rate_hz;
    }
  }
  out.wake_at_s = next_tick_;
}

void StreamSession::finish(double now_s, StreamEnd end, bool send_stop, StopReason reason, SessionOutput& out) {
  result_.end = end;
  result_.message = message_;
  if (send_stop) {
    send(to_frame(Stop{reason}, seq_++), now_s, out);
    result_.stop_sent = true;  // unless the driver reports the write failed
    state_ = State::stopping;
  } else {
    end_now(now_s, out);
  }
}

void StreamSession::end_now(double now_s, SessionOutput& out) {
  state_ = State::ended;
  result_given_ = true;
  stats_.stream_time_s = stream_time(now_s);
  result_.stats = stats_;
  out.result = result_;
}

SessionOutput StreamSession::step(double now_s) {
  SessionOutput out;
  out.wake_at_s = now_s + 0.05;
  // Each pass may move the session on (booting -> configuring sends CONFIG
  // at once); it settles when a state waits.
  for (int pass = 0; pass < 8; ++pass) {
    switch (state_) {
      case State::opening:
        return out;  // until the driver reports the port opened or failed
      case State::booting:
      case State::configuring:
      case State::first_telemetry:
      case State::homing:
        if (!advance_setup(now_s, out)) {
          out.wake_at_s = std::min(out.wake_at_s, deadline_);
          return out;
        }
        continue;
      case State::streaming:
        stream(now_s, out);
        if (state_ == State::streaming) return out;
        continue;
      case State::reconnect_wait:
        if (stop_requested_ || now_s >= reconnect_deadline_) {
          // The port did not come back: STOP cannot be sent.
          message_ = lost_why_ + "; STOP could not be sent";
          result_.end = StreamEnd::link_lost;
          result_.message = message_;
          result_.stop_sent = false;
          end_now(now_s, out);
          return out;
        }
        if (now_s >= retry_at_) {
          state_ = State::opening;
          out.open_port = true;
          return out;
        }
        out.wake_at_s = std::min(retry_at_, reconnect_deadline_);
        return out;
      case State::stopping:
        if (!out.bytes.empty()) return out;  // the driver writes STOP first
        state_ = State::lingering;
        deadline_ = now_s + o_.linger_s;
        continue;
      case State::lingering:
        if (now_s >= deadline_) {
          end_now(now_s, out);
          return out;
        }
        out.wake_at_s = deadline_;
        return out;
      case State::ended:
        // Ended by an event (a STOP that could not be written, the first
        // open failing): the result goes out now, once.
        if (!result_given_) {
          if (result_.message.empty()) result_.message = message_;
          end_now(now_s, out);
        }
        return out;
    }
  }
  return out;
}

}  // namespace rowpilot::link
