#include "rowpilot/link/stream_log.hpp"

#include <cstdio>
#include <string>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/link/wire_units.hpp"

namespace rowpilot::link {

using namespace protocol;

namespace {

std::string_view type_name(FrameType t) {
  switch (t) {
    case FrameType::setpoint:
      return "SETPOINT";
    case FrameType::telemetry:
      return "TELEMETRY";
    case FrameType::heartbeat:
      return "HEARTBEAT";
    case FrameType::stop:
      return "STOP";
    case FrameType::config:
      return "CONFIG";
    case FrameType::ack:
      return "ACK";
    case FrameType::nack:
      return "NACK";
    case FrameType::error:
      return "ERROR";
  }
  return "?";
}

std::string num(double v, const char* fmt) {
  char b[32];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

// CSV field: quoted when it holds a comma, quote or newline.
std::string csv_text(std::string_view text) {
  if (text.find_first_of(",\"\n") == std::string_view::npos) return std::string(text);
  std::string q = "\"";
  for (char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

constexpr int kColumns = 29;  // as in header()

}  // namespace

std::string_view CsvStreamLog::header() noexcept {
  return "host_time_s,direction,type,seq,stream_time_s,mode,"
         "angle_steps_fl,angle_steps_fr,angle_steps_rl,angle_steps_rr,"
         "speed_x16_fl,speed_x16_fr,speed_x16_rl,speed_x16_rr,"
         "valid_ms,faults,last_seq,firmware_time_ms,"
         "angle_deg_fl,angle_deg_fr,angle_deg_rl,angle_deg_rr,"
         "speed_mps_fl,speed_mps_fr,speed_mps_rl,speed_mps_rr,status,stale_setpoints,note";
}

CsvStreamLog::CsvStreamLog(std::ostream& out, const FirmwareUnits& units) : out_(out), units_(units) { out_ << header() << '\n'; }

void CsvStreamLog::on_frame(double host_time_s, Direction direction, const Frame& f, double stream_time_s) {
  std::string row = num(host_time_s, "%.4f") + (direction == Direction::host_to_firmware ? ",tx," : ",rx,") +
                    std::string(type_name(f.type)) + "," + std::to_string(f.seq) + "," + num(stream_time_s, "%.4f") + ",";
  std::string fields[kColumns - 6];  // mode .. stale_setpoints: empty unless the frame has them
  std::string note;
  const auto put_wheels = [&](const auto& m) {
    const WheelStates w = wheels_of(m, units_);
    for (std::size_t i = 0; i < 4; ++i) {
      fields[1 + i] = std::to_string(m.angle_steps[i]);
      fields[5 + i] = std::to_string(m.speed_counts_x16[i]);
      fields[13 + i] = num(rad_to_deg(w[i].angle_rad), "%.3f");
      fields[17 + i] = num(w[i].speed_mps, "%.4f");
    }
  };
  if (Setpoint s; parse(f, s)) {
    fields[0] = std::to_string(static_cast<int>(s.mode));
    put_wheels(s);
    fields[9] = std::to_string(s.valid_ms);
  } else if (Telemetry t; parse(f, t)) {
    put_wheels(t);
    fields[10] = std::to_string(t.faults);
    fields[11] = std::to_string(t.last_seq);
    fields[12] = std::to_string(t.time_ms);
    fields[21] = std::to_string(t.status);
    fields[22] = std::to_string(t.stale_setpoints);
  } else if (Heartbeat h; parse(f, h)) {
    fields[12] = std::to_string(h.time_ms);
  } else if (Stop st; parse(f, st)) {
    static constexpr const char* kReasons[] = {"user", "end of plan", "error", "link lost"};
    note = std::string("reason: ") + kReasons[static_cast<int>(st.reason)];
  } else if (Ack a; parse(f, a)) {
    note = "of " + std::string(type_name(a.type)) + " seq " + std::to_string(a.seq);
  } else if (Nack n; parse(f, n)) {
    static constexpr const char* kReasons[] = {"out of range", "not now", "unsupported"};
    note = "of " + std::string(type_name(n.type)) + " seq " + std::to_string(n.seq) + ": " + kReasons[static_cast<int>(n.reason)];
  } else if (ErrorReport e; parse(f, e)) {
    static constexpr const char* kCodes[] = {"crc", "framing", "length", "version", "type", "internal"};
    note = std::string(kCodes[static_cast<int>(e.code)]) + " errors: " + std::to_string(e.count);
  } else if (f.type == FrameType::config) {
    note = "config";
  }
  for (const std::string& field : fields) row += field + ",";
  out_ << row << csv_text(note) << '\n';
}

void CsvStreamLog::on_event(double host_time_s, std::string_view text) {
  out_ << num(host_time_s, "%.4f") << ",event,,,,";
  for (int i = 6; i < kColumns; ++i) out_ << ",";
  out_ << csv_text(text) << '\n';
}

}  // namespace rowpilot::link
