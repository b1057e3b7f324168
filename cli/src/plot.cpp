#include "plot.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::cli {

Canvas::Canvas(const std::string& path, Vec2 world_min, Vec2 world_max, double width_px) : path_(path), min_(world_min), max_(world_max) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".png")
    png_ = true;
  else if (ext != ".svg")
    throw_bad_input(path + ": the output must end in .svg or .png");
  const double w = std::max(1e-6, max_.x - min_.x), h = std::max(1e-6, max_.y - min_.y);
  scale_ = width_px / w;
  width_ = width_px + 2 * margin_;
  height_ = h * scale_ + 2 * margin_;
  if (height_ > 20000.0) {  // keep a very tall field drawable
    scale_ *= 20000.0 / height_;
    width_ = w * scale_ + 2 * margin_;
    height_ = h * scale_ + 2 * margin_;
  }
  const std::filesystem::path p(path);
  tmp_path_ = (p.has_parent_path() ? p.parent_path() / ("." + p.filename().string() + ".tmp")
                                   : std::filesystem::path("." + p.filename().string() + ".tmp"))
                  .string();
  surface_ = png_ ? cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(width_), static_cast<int>(height_))
                  : cairo_svg_surface_create(tmp_path_.c_str(), width_, height_);
  if (const cairo_status_t status = cairo_surface_status(surface_); status != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(surface_);
    surface_ = nullptr;
    throw_bad_input(path + ": cannot create the drawing (" + cairo_status_to_string(status) + ")");
  }
  cr_ = cairo_create(surface_);
  cairo_set_source_rgb(cr_, 1, 1, 1);
  cairo_paint(cr_);
  cairo_select_font_face(cr_, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
}

Canvas::~Canvas() {
  if (cr_ != nullptr) cairo_destroy(cr_);
  if (surface_ != nullptr) cairo_surface_destroy(surface_);
  if (!tmp_path_.empty()) std::remove(tmp_path_.c_str());
}

void Canvas::polygon(const std::vector<std::vector<Vec2>>& rings, Colour fill, Colour stroke, double stroke_px) {
  cairo_new_path(cr_);
  for (const auto& ring : rings) {
    for (std::size_t i = 0; i < ring.size(); ++i) {
      (i == 0 ? cairo_move_to : cairo_line_to)(cr_, px_x(ring[i].x), px_y(ring[i].y));
    }
    cairo_close_path(cr_);
  }
  cairo_set_fill_rule(cr_, CAIRO_FILL_RULE_EVEN_ODD);
  cairo_set_source_rgba(cr_, fill.r, fill.g, fill.b, fill.a);
  cairo_fill_preserve(cr_);
  cairo_set_source_rgba(cr_, stroke.r, stroke.g, stroke.b, stroke.a);
  cairo_set_line_width(cr_, stroke_px);
  cairo_stroke(cr_);
}

void Canvas::polyline(const std::vector<Vec2>& points, Colour stroke, double stroke_px, bool dashed) {
  cairo_new_path(cr_);
  for (std::size_t i = 0; i < points.size(); ++i) {
    (i == 0 ? cairo_move_to : cairo_line_to)(cr_, px_x(points[i].x), px_y(points[i].y));
  }
  const double dash[] = {4.0, 3.0};
  cairo_set_dash(cr_, dash, dashed ? 2 : 0, 0.0);
  cairo_set_source_rgba(cr_, stroke.r, stroke.g, stroke.b, stroke.a);
  cairo_set_line_width(cr_, stroke_px);
  cairo_stroke(cr_);
  cairo_set_dash(cr_, dash, 0, 0.0);
}

void Canvas::circle(Vec2 c, double radius_px, Colour fill) {
  cairo_new_path(cr_);
  cairo_arc(cr_, px_x(c.x), px_y(c.y), radius_px, 0.0, 2.0 * M_PI);
  cairo_set_source_rgba(cr_, fill.r, fill.g, fill.b, fill.a);
  cairo_fill(cr_);
}

void Canvas::text(Vec2 at, const std::string& label, double size_px, Colour colour) {
  text_px(px_x(at.x), px_y(at.y), label, size_px, colour);
}

void Canvas::text_px(double x, double y, const std::string& label, double size_px, Colour colour) {
  cairo_set_font_size(cr_, size_px);
  cairo_set_source_rgba(cr_, colour.r, colour.g, colour.b, colour.a);
  cairo_move_to(cr_, x, y);
  cairo_show_text(cr_, label.c_str());
}

void Canvas::decorations() {
  // Scale bar: the round length (1, 2 or 5 x 10^k m) nearest a fifth of the width.
  const double target_m = 0.2 * (width_ - 2 * margin_) / scale_;
  const double p10 = std::pow(10.0, std::floor(std::log10(target_m)));
  double len = p10;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p10 <= target_m) len = m * p10;
  }
  const double x0 = margin_, y0 = height_ - 0.4 * margin_;
  cairo_set_source_rgb(cr_, 0, 0, 0);
  cairo_set_line_width(cr_, 2.0);
  cairo_move_to(cr_, x0, y0);
  cairo_line_to(cr_, x0 + len * scale_, y0);
  cairo_move_to(cr_, x0, y0 - 5);
  cairo_line_to(cr_, x0, y0 + 5);
  cairo_move_to(cr_, x0 + len * scale_, y0 - 5);
  cairo_line_to(cr_, x0 + len * scale_, y0 + 5);
  cairo_stroke(cr_);
  text_px(x0 + len * scale_ + 6, y0 + 4, (len >= 1.0 ? fixed(len, 0) : fixed(len, 2)) + " m", 12, {0, 0, 0});
  // North arrow (north is up: the frame is east-north-up).
  const double ax = width_ - 0.6 * margin_, ay = 0.9 * margin_;
  cairo_move_to(cr_, ax, ay - 22);
  cairo_line_to(cr_, ax - 7, ay);
  cairo_line_to(cr_, ax + 7, ay);
  cairo_close_path(cr_);
  cairo_fill(cr_);
  text_px(ax - 5, ay + 15, "N", 13, {0, 0, 0});
}

void Canvas::finish() {
  cairo_surface_flush(surface_);
  if (png_) {
    if (cairo_surface_write_to_png(surface_, tmp_path_.c_str()) != CAIRO_STATUS_SUCCESS) {
      throw Error(ErrorKind::bad_input, path_ + ": cannot write PNG");
    }
  } else {
    cairo_surface_finish(surface_);
    if (cairo_surface_status(surface_) != CAIRO_STATUS_SUCCESS) throw Error(ErrorKind::bad_input, path_ + ": cannot write SVG");
  }
  cairo_destroy(cr_);
  cr_ = nullptr;
  cairo_surface_destroy(surface_);
  surface_ = nullptr;
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) throw Error(ErrorKind::bad_input, path_ + ": cannot write output (" + ec.message() + ")");
  tmp_path_.clear();
}

}  // namespace rowpilot::cli
