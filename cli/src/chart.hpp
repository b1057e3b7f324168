#pragma once
// Time-series charts (SVG or PNG): one or more panels stacked over a shared
// x axis, each with its axes, round-numbered ticks, a label with its unit,
// reference lines (a limit) and a legend. A NaN y breaks a line: a gap (the
// robot stood, re-steering).

#include <string>
#include <vector>

#include "plot.hpp"
#include "rowpilot/core/geometry.hpp"

namespace rowpilot::cli {

struct ChartSeries {
  std::string label;
  std::vector<Vec2> points;  // (x, y); y NaN: a gap
  Colour colour{0.1, 0.35, 0.85};
  double width_px = 1.4;
  bool dashed = false;
};

struct ChartLine {
  double y = 0.0;
  std::string label;
  Colour colour{0.6, 0.0, 0.0};
};

struct ChartPanel {
  std::string y_label;  // with its unit: "cross-track (cm)"
  std::vector<ChartSeries> series;
  std::vector<ChartLine> lines;
};

// Throws rowpilot::Error (bad_input) for a path that is not .svg/.png or cannot be written.
void draw_chart(const std::string& path, const std::string& title, const std::string& x_label, const std::vector<ChartPanel>& panels);

// Distinct colours for up to eight series, then repeating.
[[nodiscard]] Colour series_colour(std::size_t k);

}  // namespace rowpilot::cli
