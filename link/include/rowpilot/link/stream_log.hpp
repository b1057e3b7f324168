#pragma once
// The stream log (docs/formats.md, "Stream log"): one CSV row per frame sent
// or received and per event, with host timestamps, the raw firmware-unit
// fields and the same values in SI (degrees and m/s, as a person reads them).

#include <ostream>
#include <string_view>

#include "rowpilot/link/streamer.hpp"
#include "rowpilot/vehicle_model/firmware_units.hpp"

namespace rowpilot::link {

class CsvStreamLog final : public StreamObserver {
 public:
  // Writes the header at once. `out` must outlive the log.
  CsvStreamLog(std::ostream& out, const FirmwareUnits& units);

  void on_frame(double host_time_s, Direction direction, const protocol::Frame& frame, double stream_time_s) override;
  void on_event(double host_time_s, std::string_view text) override;

  [[nodiscard]] static std::string_view header() noexcept;

 private:
  std::ostream& out_;
  FirmwareUnits units_;
};

// Forwards every callback to two observers (a log and a progress display).
class TeeObserver final : public StreamObserver {
 public:
  TeeObserver(StreamObserver& a, StreamObserver& b) : a_(a), b_(b) {}
  void on_frame(double h, Direction d, const protocol::Frame& f, double s) override {
    a_.on_frame(h, d, f, s);
    b_.on_frame(h, d, f, s);
  }
  void on_event(double h, std::string_view t) override {
    a_.on_event(h, t);
    b_.on_event(h, t);
  }
  void on_progress(const StreamStats& st, double d) override {
    a_.on_progress(st, d);
    b_.on_progress(st, d);
  }

 private:
  StreamObserver& a_;
  StreamObserver& b_;
};

}  // namespace rowpilot::link
