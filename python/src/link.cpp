// rowpilot._rowpilot, the wire protocol (docs/protocol.md): frames as dicts
// with the documented field names, encode and a decoder, SI <-> wire
// conversions, and the firmware emulator in simulated time or on a
// pseudo-terminal.

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "module.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/named.hpp"
#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/link/protocol/messages.hpp"
#include "rowpilot/link/serial_port.hpp"
#include "rowpilot/link/wire_units.hpp"

namespace py = pybind11;
using namespace rowpilot;
using namespace rowpilot::link::protocol;

namespace {

constexpr const char* kTypeNames[] = {"", "setpoint", "telemetry", "heartbeat", "stop", "config", "ack", "nack", "error"};

std::string type_name(FrameType t) { return kTypeNames[static_cast<std::uint8_t>(t)]; }

std::optional<FrameType> type_of(const std::string& name) {
  for (std::uint8_t t = 1; t <= 8; ++t) {
    if (name == kTypeNames[t]) return static_cast<FrameType>(t);
  }
  return std::nullopt;
}

// A frame's fields as a dict being read for encoding: every key used once,
// each value an integer within its wire type.
class Fields {
 public:
  Fields(const py::dict& d, std::string type) : d_(d), type_(std::move(type)) {}
  template <class T>
  T get(const char* key) {
    used_.emplace(key);
    if (!d_.contains(key)) return T{};
    return fit<T>(d_[key], key);
  }
  template <class T>
  void get4(const char* key, T (&out)[4]) {
    used_.emplace(key);
    if (!d_.contains(key)) return;
    const py::object v = d_[key];  // owned: a dict subclass may make the value as it is asked for
    if (!py::isinstance<py::sequence>(v) || py::isinstance<py::str>(v) || py::len(v) != 4) {
      throw bad(std::string(key) + " must be 4 integers (fl, fr, rl, rr)");
    }
    const auto items = value_of<std::vector<py::object>>(v, type_ + ": " + key);
    for (std::size_t i = 0; i < 4; ++i) out[i] = fit<T>(items[i], key);
  }
  void finish() const {
    for (const auto& [k, v] : d_) {
      const std::string key = py::str(k);
      if (key != "type" && key != "seq" && used_.count(key) == 0) throw bad("unknown field '" + key + "'");
    }
  }

 private:
  template <class T>
  T fit(const py::handle& v, const char* key) const {
    return static_cast<T>(integer_of(v, type_ + ": " + key, std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
  }
  [[nodiscard]] Error bad(const std::string& what) const { return Error(ErrorKind::bad_input, type_ + ": " + what); }
  const py::dict& d_;
  std::string type_;
  std::set<std::string> used_;
};

Frame frame_of(const py::dict& d) {
  if (!d.contains("type"))
    throw Error(ErrorKind::bad_input, "frame: no 'type' (setpoint, telemetry, heartbeat, stop, config, ack, nack or error)");
  const std::string name = py::str(d["type"]);
  const auto type = type_of(name);
  if (!type)
    throw Error(ErrorKind::bad_input, "frame: type '" + name + "' is not setpoint, telemetry, heartbeat, stop, config, ack, nack or error");
  Fields f(d, name);
  const auto seq = static_cast<std::uint16_t>(d.contains("seq") ? integer_of(d["seq"], name + ": seq", 0, 65535) : 0);
  Frame out;
  switch (*type) {
    case FrameType::setpoint: {
      Setpoint m;
      m.mode = static_cast<WireMode>(f.get<std::uint8_t>("mode"));
      f.get4("angle", m.angle_steps);
      f.get4("speed", m.speed_counts_x16);
      m.valid_ms = f.get<std::uint16_t>("valid_ms");
      out = to_frame(m, seq);
      break;
    }
    case FrameType::telemetry: {
      Telemetry m;
      f.get4("speed", m.speed_counts_x16);
      f.get4("angle", m.angle_steps);
      m.faults = f.get<std::uint16_t>("faults");
      m.last_seq = f.get<std::uint16_t>("last_seq");
      m.time_ms = f.get<std::uint32_t>("time_ms");
      m.status = f.get<std::uint8_t>("status");
      m.stale_setpoints = f.get<std::uint16_t>("stale_setpoints");
      out = to_frame(m, seq);
      break;
    }
    case FrameType::heartbeat:
      out = to_frame(Heartbeat{f.get<std::uint32_t>("time_ms")}, seq);
      break;
    case FrameType::stop:
      out = to_frame(Stop{static_cast<StopReason>(f.get<std::uint8_t>("reason"))}, seq);
      break;
    case FrameType::config: {
      Config m;
      m.kp_q16 = f.get<std::uint16_t>("kp");
      m.ki_q16 = f.get<std::uint16_t>("ki");
      m.kd_q16 = f.get<std::uint16_t>("kd");
      m.output_limit_pct = d.contains("output_limit") ? f.get<std::uint8_t>("output_limit") : m.output_limit_pct;
      m.watchdog_ms = d.contains("watchdog_ms") ? f.get<std::uint16_t>("watchdog_ms") : m.watchdog_ms;
      m.steer_rate_steps_s = f.get<std::uint16_t>("steer_rate");
      m.steer_accel_steps_s2 = f.get<std::uint16_t>("steer_accel");
      m.control_tick_hz = d.contains("control_tick_hz") ? f.get<std::uint16_t>("control_tick_hz") : m.control_tick_hz;
      f.get4("angle_min", m.angle_min_steps);
      f.get4("angle_max", m.angle_max_steps);
      f.get4("home_offset", m.home_offset_steps);
      m.brake_decel_x16 = f.get<std::uint16_t>("brake_decel");
      m.flags = f.get<std::uint8_t>("flags");
      out = to_frame(m, seq);
      break;
    }
    case FrameType::ack:
    case FrameType::nack: {
      const std::uint8_t answered = f.get<std::uint8_t>("answered_type");
      // An ACK or NACK carries a type number; the frame is built by hand so that any byte can be sent.
      out = *type == FrameType::ack ? to_frame(Ack{}, seq) : to_frame(Nack{}, seq);
      out.payload[0] = answered;
      put_u16(out.payload + 1, f.get<std::uint16_t>("answered_seq"));
      if (*type == FrameType::nack) out.payload[3] = f.get<std::uint8_t>("reason");
      break;
    }
    case FrameType::error: {
      out = to_frame(ErrorReport{static_cast<ErrorCode>(f.get<std::uint8_t>("code")), f.get<std::uint16_t>("count")}, seq);
      break;
    }
  }
  f.finish();
  return out;
}

template <class T>
py::list list4(const T (&v)[4]) {
  py::list out;
  for (const T x : v) out.append(x);
  return out;
}

// A decoded frame as a dict, or nullopt when a field is outside its range.
std::optional<py::dict> dict_of(const Frame& f) {
  py::dict d;
  d["type"] = type_name(f.type);
  d["seq"] = f.seq;
  switch (f.type) {
    case FrameType::setpoint: {
      Setpoint m;
      if (!parse(f, m)) return std::nullopt;
      d["mode"] = static_cast<int>(m.mode), d["angle"] = list4(m.angle_steps), d["speed"] = list4(m.speed_counts_x16),
      d["valid_ms"] = m.valid_ms;
      break;
    }
    case FrameType::telemetry: {
      Telemetry m;
      if (!parse(f, m)) return std::nullopt;
      d["speed"] = list4(m.speed_counts_x16), d["angle"] = list4(m.angle_steps), d["faults"] = m.faults, d["last_seq"] = m.last_seq;
      d["time_ms"] = m.time_ms, d["status"] = m.status, d["stale_setpoints"] = m.stale_setpoints;
      break;
    }
    case FrameType::heartbeat: {
      Heartbeat m;
      if (!parse(f, m)) return std::nullopt;
      d["time_ms"] = m.time_ms;
      break;
    }
    case FrameType::stop: {
      Stop m;
      if (!parse(f, m)) return std::nullopt;
      d["reason"] = static_cast<int>(m.reason);
      break;
    }
    case FrameType::config: {
      Config m;
      if (!parse(f, m)) return std::nullopt;
      d["kp"] = m.kp_q16, d["ki"] = m.ki_q16, d["kd"] = m.kd_q16, d["output_limit"] = m.output_limit_pct, d["watchdog_ms"] = m.watchdog_ms;
      d["steer_rate"] = m.steer_rate_steps_s, d["steer_accel"] = m.steer_accel_steps_s2, d["control_tick_hz"] = m.control_tick_hz;
      d["angle_min"] = list4(m.angle_min_steps), d["angle_max"] = list4(m.angle_max_steps), d["home_offset"] = list4(m.home_offset_steps);
      d["brake_decel"] = m.brake_decel_x16, d["flags"] = m.flags;
      break;
    }
    case FrameType::ack: {
      Ack m;
      if (!parse(f, m)) return std::nullopt;
      d["answered_type"] = static_cast<int>(m.type), d["answered_seq"] = m.seq;
      break;
    }
    case FrameType::nack: {
      Nack m;
      if (!parse(f, m)) return std::nullopt;
      d["answered_type"] = static_cast<int>(m.type), d["answered_seq"] = m.seq, d["reason"] = static_cast<int>(m.reason);
      break;
    }
    case FrameType::error: {
      ErrorReport m;
      if (!parse(f, m)) return std::nullopt;
      d["code"] = static_cast<int>(m.code), d["count"] = m.count;
      break;
    }
  }
  return d;
}

py::bytes encode_frame(const py::object& frame) {
  const Frame f = frame_of(value_of<py::dict>(frame, "encode: frame"));
  std::uint8_t out[kMaxEncoded];
  const std::size_t n = encode(f, out, sizeof out);
  if (n == 0) throw Error(ErrorKind::bad_input, type_name(f.type) + ": the frame does not encode");
  return {reinterpret_cast<const char*>(out), n};
}

constexpr const char* status_name(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::oversized:
      return "oversized";
    case DecodeStatus::bad_cobs:
      return "bad_cobs";
    case DecodeStatus::bad_length:
      return "bad_length";
    case DecodeStatus::bad_version:
      return "bad_version";
    case DecodeStatus::unknown_type:
      return "unknown_type";
    case DecodeStatus::bad_crc:
      return "bad_crc";
    default:
      return "";
  }
}

// bytes, bytearray, memoryview or any other buffer as bytes; BadInput otherwise.
std::string bytes_of(const py::handle& data, const char* what) {
  if (!PyObject_CheckBuffer(data.ptr())) {
    throw Error(ErrorKind::bad_input, std::string(what) + " must be bytes (or a bytearray, a memoryview), not a " +
                                          py::str(data.get_type().attr("__name__")).cast<std::string>());
  }
  PyObject* bytes = PyBytes_FromObject(data.ptr());
  if (bytes == nullptr) throw py::error_already_set();  // a buffer that will not export (a released memoryview)
  return py::reinterpret_steal<py::bytes>(bytes).cast<std::string>();
}

// The byte-at-a-time receiver, for a host reading a serial line.
struct PyDecoder {
  Decoder decoder;
  std::map<std::string, int> errors;
  py::list feed(const py::object& data) {
    py::list out;
    const std::string bytes = bytes_of(data, "data");
    for (const char c : bytes) {
      const DecodeStatus s = decoder.feed(static_cast<std::uint8_t>(c));
      if (s == DecodeStatus::frame) {
        if (auto d = dict_of(decoder.frame()))
          out.append(*d);
        else
          ++errors["bad_payload"];
      } else if (s != DecodeStatus::incomplete && s != DecodeStatus::empty) {
        ++errors[status_name(s)];
      }
    }
    return out;
  }
};

std::array<double, 4> four(const std::vector<double>& v, const char* what) {
  if (v.size() != 4) throw Error(ErrorKind::bad_input, std::string(what) + " must be 4 values (fl, fr, rl, rr)");
  return {v[0], v[1], v[2], v[3]};
}

// A SETPOINT dict from SI wheel angles and speeds (to_wire_setpoint).
py::dict setpoint(const VehicleProfile& v, const py::object& mode_value, const py::object& angles, const py::object& speeds,
                  const py::object& valid_ms_value, const py::object& seq_value) {
  const std::string mode_name = value_of<std::string>(mode_value, "setpoint: mode");
  const auto mode = std::optional<SteeringMode>(value_named(kSteeringModes, mode_name, "setpoint: mode"));
  const auto valid_ms = integer_of(valid_ms_value, "setpoint: valid_ms", 0, 65535);
  const auto seq = integer_of(seq_value, "setpoint: seq", 0, 65535);
  const auto a = four(value_of<std::vector<double>>(angles, "setpoint: angles_rad"), "setpoint: angles_rad");
  const auto s = four(value_of<std::vector<double>>(speeds, "setpoint: speeds_mps"), "setpoint: speeds_mps");
  WheelStates w{};
  for (std::size_t i = 0; i < 4; ++i) w[i] = {a[i], s[i]};
  const auto sp = link::to_wire_setpoint(*mode, w, link::wire_units(v), static_cast<std::uint16_t>(valid_ms));
  if (!sp) throw Error(ErrorKind::bad_input, "setpoint: an angle or speed is not finite or does not fit the wire's 16-bit fields");
  auto d = *dict_of(to_frame(*sp, static_cast<std::uint16_t>(seq)));
  return d;
}

// A SETPOINT's or TELEMETRY's wheels in SI: (angles rad, speeds m/s).
py::tuple wheels(const VehicleProfile& v, const py::object& frame) {
  const Frame f = frame_of(value_of<py::dict>(frame, "wheels: frame"));
  WheelStates w{};
  Setpoint sp;
  Telemetry t;
  if (parse(f, sp))
    w = link::wheels_of(sp, link::wire_units(v));
  else if (parse(f, t))
    w = link::wheels_of(t, link::wire_units(v));
  else
    throw Error(ErrorKind::bad_input, "wheels: a setpoint or telemetry frame is needed, not " + type_name(f.type));
  py::list angles, speeds;
  for (const WheelState& x : w) angles.append(x.angle_rad), speeds.append(x.speed_mps);
  return py::make_tuple(angles, speeds);
}

firmware::EmulatorOptions emulator_options(const py::object& watchdog_ms, const py::object& telemetry_hz, const py::object& home,
                                           const py::object& estop_at_s) {
  firmware::EmulatorOptions o;
  o.watchdog_ms = static_cast<std::uint16_t>(integer_of(watchdog_ms, "emulator: watchdog_ms", kMinWatchdogMs, kMaxWatchdogMs));
  o.telemetry_hz = value_of<double>(telemetry_hz, "emulator: telemetry_hz");
  if (!(o.telemetry_hz > 0.0 && o.telemetry_hz <= 1000.0))
    throw Error(ErrorKind::bad_input, "emulator: telemetry_hz must be in (0, 1000] Hz");
  if (!home.is_none()) {
    const auto steps = value_of<std::vector<py::object>>(home, "emulator: home_switch_steps");
    if (steps.size() != 4) throw Error(ErrorKind::bad_input, "emulator: home_switch_steps must be 4 step counts (fl, fr, rl, rr)");
    std::array<std::int32_t, 4> h{};
    for (std::size_t i = 0; i < 4; ++i) {
      h[i] = static_cast<std::int32_t>(integer_of(steps[i], "emulator: home_switch_steps[" + std::to_string(i) + "]", 0, 32767));
    }
    o.home_switch_steps = h;
  }
  if (!estop_at_s.is_none()) {
    o.estop_at_ms = static_cast<std::uint32_t>(std::lround(1000.0 * number_in(estop_at_s, "emulator: estop_at_s", 0.0, 86400.0, "s")));
  }
  return o;
}

// The emulator in simulated time, with its clock: a call's now_ms may not go
// back, nor forward by more than an hour (3.6 million 1 ms steps) at once.
struct SimEmulator {
  SimEmulator(const VehicleProfile& v, const firmware::EmulatorOptions& o) : core(v, o, 0) {}
  std::uint32_t clock_to(const py::handle& value) {
    const long long hi = std::min<long long>(static_cast<long long>(now_ms) + kMaxStepMs, std::numeric_limits<std::uint32_t>::max());
    now_ms = static_cast<std::uint32_t>(integer_of(value, "now_ms", now_ms, hi));
    return now_ms;
  }
  static constexpr long long kMaxStepMs = 3600000;
  firmware::FirmwareEmulator core;
  std::uint32_t now_ms = 0;
};

// The emulator served on a pseudo-terminal by a thread of its own, in real time.
class PtyEmulator {
 public:
  PtyEmulator(const VehicleProfile& v, const firmware::EmulatorOptions& o, std::string link_path)
      : pty_(link::PseudoTerminal::open()), emulator_(v, o, 0), link_(std::move(link_path)) {
    if (!link_.empty()) {
      std::error_code ec;
      std::filesystem::remove(link_, ec);
      std::filesystem::create_symlink(pty_.slave_path(), link_, ec);
      if (ec) throw Error(ErrorKind::link, link_ + ": cannot create the link (" + ec.message() + ")");
    }
    thread_ = std::thread([this] {
      try {
        firmware::serve(emulator_, pty_, std::chrono::steady_clock::now(), stop_);
      } catch (const std::exception& e) {
        failure_ = e.what();
      }
      done_ = true;
    });
  }
  // The thread never takes the GIL: joining it with the GIL held is safe (it
  // sees stop_ within a millisecond).
  ~PtyEmulator() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    remove_link();
  }
  PtyEmulator(const PtyEmulator&) = delete;
  PtyEmulator& operator=(const PtyEmulator&) = delete;

  [[nodiscard]] std::string path() const { return link_.empty() ? pty_.slave_path() : link_; }
  // Ends the service; LinkError if it had failed.
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    remove_link();
    if (!failure_.empty()) throw Error(ErrorKind::link, "emulator: " + failure_);
  }
  [[nodiscard]] bool running() const { return thread_.joinable() && !done_; }
  [[nodiscard]] std::uint32_t frames_received() const { return emulator_.frames_received(); }
  [[nodiscard]] std::uint32_t decode_errors() const { return emulator_.decode_errors(); }

 private:
  link::PseudoTerminal pty_;
  firmware::FirmwareEmulator emulator_;
  std::string link_;
  void remove_link() const {
    std::error_code ec;
    if (!link_.empty()) std::filesystem::remove(link_, ec);
  }
  std::atomic<bool> stop_{false}, done_{false};
  std::string failure_;
  std::thread thread_;
};

}  // namespace

void bind_link(py::module_& m) {
  py::module_ p = m.def_submodule("protocol", "The wire protocol's frames (docs/protocol.md)");
  p.attr("VERSION") = kVersion;
  p.attr("CONTROL_TICK_HZ") = kControlTickHz;
  p.def("encode", &encode_frame, py::arg("frame"),
        "The wire bytes (COBS, then 0x00) of a frame given as a dict: 'type', 'seq' and the payload's fields by their documented names");
  p.def(
      "decode",
      [](const py::object& data) {
        PyDecoder d;
        return d.feed(data);
      },
      py::arg("data"), "Every valid frame in the bytes, as dicts (a fresh Decoder)");
  py::class_<PyDecoder>(p, "Decoder", "Byte-at-a-time receiver: feed() what the line delivers, get the frames it completed")
      .def(py::init<>())
      .def("feed", &PyDecoder::feed, py::arg("data"))
      .def_readonly("errors", &PyDecoder::errors,
                    "Frames dropped, by reason (bad_crc, bad_cobs, bad_length, ...; bad_payload: a field out of its range)");
  p.def("setpoint", &setpoint, py::arg("vehicle"), py::arg("mode"), py::arg("angles_rad"), py::arg("speeds_mps"), py::arg("valid_ms") = 0,
        py::arg("seq") = 0, "A SETPOINT frame dict from SI wheel angles and rim speeds, in the vehicle's firmware units");
  p.def(
      "config",
      [](const VehicleProfile& v, const py::object& watchdog_ms, const py::object& seq) {
        const auto w = static_cast<std::uint16_t>(integer_of(watchdog_ms, "config: watchdog_ms", kMinWatchdogMs, kMaxWatchdogMs));
        return *dict_of(to_frame(link::to_wire_config(v, w), static_cast<std::uint16_t>(integer_of(seq, "config: seq", 0, 65535))));
      },
      py::arg("vehicle"), py::arg("watchdog_ms") = 200, py::arg("seq") = 0, "The CONFIG frame dict the host sends for this vehicle");
  p.def("wheels", &wheels, py::arg("vehicle"), py::arg("frame"), "A SETPOINT's or TELEMETRY's wheels in SI: (angles rad, speeds m/s)");

  // Calls hold the GIL throughout (a step is tens of nanoseconds): another
  // Python thread never sees the emulator between two of its writes.
  py::class_<SimEmulator>(m, "Emulator",
                          "The Mega firmware's core and the robot's actuators in simulated time (docs/firmware.md): "
                          "receive() the host's bytes, advance() the clock, take_output() the replies")
      .def(py::init([](const VehicleProfile& v, const py::object& watchdog_ms, const py::object& telemetry_hz, const py::object& home,
                       const py::object& estop_at_s) {
             return std::make_unique<SimEmulator>(v, emulator_options(watchdog_ms, telemetry_hz, home, estop_at_s));
           }),
           py::arg("vehicle"), py::arg("watchdog_ms") = 200, py::arg("telemetry_hz") = 50.0, py::arg("home_switch_steps") = py::none(),
           py::arg("estop_at_s") = py::none())
      .def(
          "receive",
          [](SimEmulator& e, const py::object& data, const py::object& now_ms) {
            const std::string b = bytes_of(data, "data");
            const std::uint32_t t = e.clock_to(now_ms);
            e.core.receive(reinterpret_cast<const std::uint8_t*>(b.data()), b.size(), t);
          },
          py::arg("data"), py::arg("now_ms"))
      .def(
          "advance", [](SimEmulator& e, const py::object& now_ms) { e.core.advance(e.clock_to(now_ms)); }, py::arg("now_ms"))
      .def("take_output",
           [](SimEmulator& e) {
             const std::vector<std::uint8_t> out = e.core.take_output();
             return py::bytes(reinterpret_cast<const char*>(out.data()), out.size());
           })
      .def_property_readonly("now_ms", [](const SimEmulator& e) { return e.now_ms; })
      .def_property_readonly("wheel_speed_counts_x16", [](const SimEmulator& e) { return e.core.wheel_speed_counts_x16(); })
      .def_property_readonly("steering_steps", [](const SimEmulator& e) { return e.core.steering_steps(); })
      .def_property_readonly("faults", [](const SimEmulator& e) { return e.core.faults(); })
      .def_property_readonly("brake", [](const SimEmulator& e) { return e.core.brake(); })
      .def_property_readonly("watchdog_ms", [](const SimEmulator& e) { return e.core.watchdog_ms(); })
      .def_property_readonly("frames_received", [](const SimEmulator& e) { return e.core.frames_received(); })
      .def_property_readonly("decode_errors", [](const SimEmulator& e) { return e.core.decode_errors(); })
      .def(
          "set_estop", [](SimEmulator& e, const py::object& pressed) { e.core.set_estop(flag_of(pressed, "set_estop: pressed")); },
          py::arg("pressed"));

  py::class_<PtyEmulator>(m, "PtyEmulator", "The emulator served on a pseudo-terminal in real time (rowpilot emulate --pty)")
      .def_property_readonly("path", &PtyEmulator::path)
      .def_property_readonly("running", &PtyEmulator::running)
      .def_property_readonly("frames_received", &PtyEmulator::frames_received)
      .def_property_readonly("decode_errors", &PtyEmulator::decode_errors)
      .def("stop", &PtyEmulator::stop)
      .def(
          "__enter__", [](PtyEmulator& e) -> PtyEmulator& { return e; }, py::return_value_policy::reference)
      .def("__exit__", [](PtyEmulator& e, const py::args&) { e.stop(); });
  m.def(
      "emulate",
      [](const VehicleProfile& v, const py::object& watchdog_ms, const py::object& telemetry_hz, const py::object& home,
         const py::object& estop_at_s, const py::object& link_path) {
        return std::make_unique<PtyEmulator>(v, emulator_options(watchdog_ms, telemetry_hz, home, estop_at_s),
                                             link_path.is_none() || path_of(link_path, "emulate: link").empty()
                                                 ? std::string()
                                                 : std::filesystem::absolute(path_of(link_path, "emulate: link")).string());
      },
      py::arg("vehicle"), py::arg("watchdog_ms") = 200, py::arg("telemetry_hz") = 50.0, py::arg("home_switch_steps") = py::none(),
      py::arg("estop_at_s") = py::none(), py::arg("link") = "",
      "Serves the emulated firmware on a new pseudo-terminal from a background thread; .path is its device, stop() (or a with block) ends "
      "it");
}
