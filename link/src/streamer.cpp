#include "rowpilot/link/streamer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <utility>

#include "rowpilot/core/error.hpp"
#include "rowpilot/link/serial_port.hpp"
#include "rowpilot/link/stream_session.hpp"

namespace rowpilot::link {

using namespace protocol;
using Clock = std::chrono::steady_clock;

std::string_view to_string(StreamEnd end) noexcept {
  switch (end) {
    case StreamEnd::end_of_plan:
      return "end of plan";
    case StreamEnd::user_stop:
      return "stopped by the user";
    case StreamEnd::link_lost:
      return "link lost";
    case StreamEnd::no_heartbeat:
      return "no heartbeat from the firmware";
    case StreamEnd::config_refused:
      return "configuration refused";
    case StreamEnd::homing_timeout:
      return "steering homing did not finish";
    case StreamEnd::estop:
      return "emergency stop";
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

SourceStep TimeLimitedSource::next(double t_s) {
  if (limit_s_ > 0.0 && t_s > limit_s_) return {SourceStep::Kind::finished, {}};
  return inner_.next(t_s);
}

std::string describe_faults(std::uint16_t faults) {
  using namespace protocol;
  static constexpr std::pair<std::uint16_t, const char*> kBits[] = {
      {kFaultWatchdog, "watchdog"}, {kFaultNotHomed, "not homed"}, {kFaultStall, "stall"},
      {kFaultEncoder, "encoder"},   {kFaultConfig, "no config"},   {kFaultExpired, "expired"},
      {kFaultStopped, "stopped"},   {kFaultHoming, "homing"},      {kFaultEStop, "E-stop"}};
  std::string s;
  for (const auto& [bit, name] : kBits) {
    if ((faults & bit) != 0) s += (s.empty() ? "" : ", ") + std::string(name);
  }
  return s.empty() ? "none" : s;
}

namespace {

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

// The session's driver: the serial port and the clock. Every decision is the
// session's (stream_session.hpp).
StreamResult stream_setpoints(const std::string& port_path, SetpointSource& source, const StreamOptions& options, StreamObserver& observer,
                              const std::atomic<bool>& stop_requested) {
  StreamSession session(port_path, options, source, observer);
  const Clock::time_point origin = Clock::now();
  const auto now = [origin] { return seconds(Clock::now() - origin); };
  std::optional<SerialPort> port;
  port.emplace(SerialPort::open(port_path, options.baud));  // a port that is not there at all is an Error
  session.port_opened(now());
  std::uint8_t buffer[256];
  for (;;) {
    if (stop_requested.load()) session.request_stop();
    SessionOutput out = session.step(now());
    if (!out.bytes.empty() && port) {
      try {
        port->write(out.bytes.data(), out.bytes.size(), 500);
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::link) throw;
        port.reset();
        session.port_failed(now(), e.what());
        continue;
      }
    }
    if (out.result) return *out.result;
    if (out.close_port) port.reset();
    if (out.open_port) {
      try {
        port.emplace(SerialPort::open(port_path, options.baud));
        session.port_opened(now());
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::link) throw;
        port.reset();
        session.port_failed(now(), e.what());
      }
      continue;
    }
    // Read what arrives until the session's next wake-up (50 ms at most, so
    // that a stop request is seen).
    const double wait_s = std::clamp(out.wake_at_s - now(), 0.0, 0.05);
    if (!port) {
      std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
      continue;
    }
    try {
      const std::size_t n = port->read(buffer, sizeof buffer, static_cast<int>(std::ceil(wait_s * 1e3)));
      session.bytes_received(buffer, n, now());
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::link) throw;
      port.reset();
      session.port_failed(now(), e.what());
    }
  }
}

}  // namespace rowpilot::link
