#include "chart.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rowpilot/core/format.hpp"

namespace rowpilot::cli {

namespace {

constexpr double kWidth = 1100.0, kPanelHeight = 300.0, kLeft = 80.0, kRight = 190.0, kTop = 40.0, kGap = 50.0, kBottom = 50.0;

// A round step (1, 2 or 5 x 10^k) giving at most `max_ticks` intervals over [lo, hi].
double tick_step(double lo, double hi, int max_ticks) {
  const double span = std::max(hi - lo, 1e-12);
  const double raw = span / max_ticks;
  const double p10 = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p10 >= raw) return m * p10;
  }
  return 10.0 * p10;
}

int decimals_for(double step) { return step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9)); }

}  // namespace

Colour series_colour(std::size_t k) {
  static const Colour c[] = {{0.10, 0.35, 0.85}, {0.85, 0.25, 0.20}, {0.10, 0.60, 0.20}, {0.90, 0.55, 0.00},
                             {0.55, 0.20, 0.70}, {0.00, 0.60, 0.65}, {0.45, 0.45, 0.45}, {0.75, 0.45, 0.60}};
  return c[k % 8];
}

void draw_chart(const std::string& path, const std::string& title, const std::string& x_label, const std::vector<ChartPanel>& panels) {
  const double n = static_cast<double>(std::max<std::size_t>(panels.size(), 1));
  const double height = kTop + n * kPanelHeight + (n - 1.0) * kGap + kBottom;
  // One pixel per world unit, y up: the canvas keeps its margins.
  Canvas c(path, {0.0, 0.0}, {kWidth, height}, kWidth);
  const Colour ink{0, 0, 0}, grid{0.88, 0.88, 0.88}, faint{0.35, 0.35, 0.35};
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
  for (const ChartPanel& p : panels) {
    for (const ChartSeries& s : p.series) {
      for (const Vec2& q : s.points) x_lo = std::min(x_lo, q.x), x_hi = std::max(x_hi, q.x);
    }
  }
  if (!(x_hi > x_lo)) x_lo = 0.0, x_hi = 1.0;
  const double plot_w = kWidth - kLeft - kRight;
  const auto px = [&](double x) { return kLeft + (x - x_lo) / (x_hi - x_lo) * plot_w; };
  c.text_px(kLeft, 24, title, 15, ink);
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const ChartPanel& p = panels[k];
    // The panel's box in world units (y up): from the top.
    const double top = height - kTop - static_cast<double>(k) * (kPanelHeight + kGap);
    const double bottom = top - kPanelHeight;
    double y_lo = std::numeric_limits<double>::infinity(), y_hi = -y_lo;
    for (const ChartSeries& s : p.series) {
      for (const Vec2& q : s.points) {
        if (std::isfinite(q.y)) y_lo = std::min(y_lo, q.y), y_hi = std::max(y_hi, q.y);
      }
    }
    for (const ChartLine& l : p.lines) y_lo = std::min(y_lo, l.y), y_hi = std::max(y_hi, l.y);
    if (!(y_hi >= y_lo)) y_lo = -1.0, y_hi = 1.0;
    if (y_hi - y_lo < 1e-9) y_lo -= 1.0, y_hi += 1.0;
    const double margin = 0.06 * (y_hi - y_lo);
    y_lo -= margin, y_hi += margin;
    const auto py = [&](double y) { return bottom + (y - y_lo) / (y_hi - y_lo) * kPanelHeight; };
    // Grid and ticks.
    const double ys = tick_step(y_lo, y_hi, 6);
    for (double y = std::ceil(y_lo / ys) * ys; y <= y_hi + 1e-12; y += ys) {
      c.polyline({{kLeft, py(y)}, {kLeft + plot_w, py(y)}}, grid, 0.8);
      c.polyline({{kLeft - 5, py(y)}, {kLeft, py(y)}}, ink, 1.0);
      c.text({kLeft - 62, py(y) - 4}, fixed(std::abs(y) < 1e-12 ? 0.0 : y, decimals_for(ys)), 11, faint);
    }
    const double xs = tick_step(x_lo, x_hi, 10);
    for (double x = std::ceil(x_lo / xs) * xs; x <= x_hi + 1e-12; x += xs) {
      c.polyline({{px(x), bottom}, {px(x), top}}, grid, 0.8);
      c.polyline({{px(x), bottom - 5}, {px(x), bottom}}, ink, 1.0);
      c.text({px(x) - 10, bottom - 18}, fixed(x, decimals_for(xs)), 11, faint);
    }
    c.polyline({{kLeft, bottom}, {kLeft + plot_w, bottom}, {kLeft + plot_w, top}, {kLeft, top}, {kLeft, bottom}}, ink, 1.0);
    c.text({kLeft, top + 8}, p.y_label, 12, ink);
    // Reference lines, then the series (each broken at its gaps).
    double legend_y = top - 16;
    for (const ChartLine& l : p.lines) {
      c.polyline({{kLeft, py(l.y)}, {kLeft + plot_w, py(l.y)}}, l.colour, 1.0, true);
      if (!l.label.empty()) {
        c.polyline({{kLeft + plot_w + 12, legend_y + 4}, {kLeft + plot_w + 32, legend_y + 4}}, l.colour, 1.0, true);
        c.text({kLeft + plot_w + 38, legend_y}, l.label, 11, ink);
        legend_y -= 16;
      }
    }
    for (const ChartSeries& s : p.series) {
      std::vector<Vec2> run;
      const auto flush = [&] {
        if (run.size() >= 2) c.polyline(run, s.colour, s.width_px, s.dashed);
        run.clear();
      };
      for (const Vec2& q : s.points) {
        if (!std::isfinite(q.y)) {
          flush();
          continue;
        }
        run.push_back({px(q.x), py(std::clamp(q.y, y_lo, y_hi))});
      }
      flush();
      if (!s.label.empty()) {
        c.polyline({{kLeft + plot_w + 12, legend_y + 4}, {kLeft + plot_w + 32, legend_y + 4}}, s.colour, 2.0, s.dashed);
        c.text({kLeft + plot_w + 38, legend_y}, s.label, 11, ink);
        legend_y -= 16;
      }
    }
  }
  c.text({kLeft + 0.5 * plot_w - 40, 12}, x_label, 12, ink);
  c.finish();
}

}  // namespace rowpilot::cli
