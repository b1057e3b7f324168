#pragma once
// Drawing in field coordinates (metres, east-north-up) to SVG or PNG with
// cairo. The view keeps the aspect ratio and puts north up.

#include <memory>
#include <string>
#include <vector>

#include "rowpilot/core/geometry.hpp"

// cairo's own names for its types, declared as cairo.h does.
typedef struct _cairo cairo_t;                  // NOLINT(bugprone-reserved-identifier)
typedef struct _cairo_surface cairo_surface_t;  // NOLINT(bugprone-reserved-identifier)

namespace rowpilot::cli {

struct Colour {
  double r, g, b, a = 1.0;
};

class Canvas {
 public:
  // The world box [min, max] drawn into width_px x height_px (+ margins).
  // The format follows the path's extension: .svg or .png.
  Canvas(const std::string& path, Vec2 world_min, Vec2 world_max, double width_px);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  void polygon(const std::vector<std::vector<Vec2>>& rings, Colour fill, Colour stroke, double stroke_px);
  void polyline(const std::vector<Vec2>& points, Colour stroke, double stroke_px, bool dashed = false);
  void circle(Vec2 centre, double radius_px, Colour fill);
  void text(Vec2 at_world, const std::string& label, double size_px, Colour colour);
  void text_px(double x_px, double y_px, const std::string& label, double size_px, Colour colour);
  // A scale bar (a round length) at the bottom left and a north arrow at the top right.
  void decorations();
  // Writes the file (temporary + rename); throws rowpilot::Error naming the path.
  void finish();

 private:
  [[nodiscard]] double px_x(double x) const { return margin_ + (x - min_.x) * scale_; }
  [[nodiscard]] double px_y(double y) const { return margin_ + (max_.y - y) * scale_; }

  std::string path_, tmp_path_;
  bool png_ = false;
  Vec2 min_, max_;
  double scale_ = 1.0, margin_ = 40.0, width_ = 0.0, height_ = 0.0;
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
};

}  // namespace rowpilot::cli
