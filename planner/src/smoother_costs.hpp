#pragma once
// The smoother's cost terms (Ceres residuals) over the points of one run;
// only smoother.cpp includes this.

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <cmath>

namespace rowpilot::planner::smoothing {

//
// Points p_i = (x_i, y_i) of one run; ds is the planned spacing.

// Even spacing: (|p_{i+1} - p_i| - ds) / ds. Without it the points slide
// along the path and bunch, and discrete curvature over bunched points is noise.
struct Spacing {
  double w, ds;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    r[0] = T(w / ds) * (ceres::sqrt(dx * dx + dy * dy + T(1e-18)) - T(ds));
    return true;
  }
};

// Discrete (Menger) curvature at b: the circle through a, b, c.
template <typename T>
T curvature_at(const T* a, const T* b, const T* c) {
  const T ux = b[0] - a[0], uy = b[1] - a[1], vx = c[0] - b[0], vy = c[1] - b[1];
  const T wx = ux + vx, wy = uy + vy;
  const T denom = ceres::sqrt((ux * ux + uy * uy) * (vx * vx + vy * vy) * (wx * wx + wy * wy) + T(1e-24));
  return T(2) * (ux * vy - uy * vx) / denom;
}

template <typename T>
T hinge(const T& x) {
  return x > T(0) ? x : T(0);
}

// max(0, |k| - k_max): the mode's curvature limit.
struct CurvatureLimit {
  double w, k_max;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    r[0] = T(w) * hinge(ceres::abs(curvature_at(a, b, c)) - T(k_max));
    return true;
  }
};

// Smoothness: k(c) - k(b), the change of curvature between neighbours
// (continuous curvature is what the steering can follow; second differences
// of the points would instead pull every bend straight).
struct CurvatureChange {
  double w;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, const T* d, T* r) const {
    r[0] = T(w) * (curvature_at(b, c, d) - curvature_at(a, b, c));
    return true;
  }
};

// max(0, |k(c) - k(b)| / ds - rate_max): the curvature rate the steering
// follows at the planned speed.
struct CurvatureRate {
  double w, inv_ds, rate_max;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, const T* d, T* r) const {
    r[0] = T(w) * hinge(ceres::abs(curvature_at(b, c, d) - curvature_at(a, b, c)) * T(inv_ds) - T(rate_max));
    return true;
  }
};

// The heading at the start of a window that starts at rest: the tangent at
// the first point a of the circle through it and its two neighbours b and c
// (the chord a -> b turned back by half the arc it spans) equals the start
// heading (hx, hy). The first point is held and its neighbours are free to
// lie on the arc of the curvature there, so that the wheels, set to that
// curvature standing, drive the first interval as the poses turn.
struct StartHeading {
  double w, hx, hy;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    const T ux = b[0] - a[0], uy = b[1] - a[1];
    const T chord = ceres::sqrt(ux * ux + uy * uy + T(1e-18));
    const T half = ceres::asin(T(0.5) * curvature_at(a, b, c) * chord);
    const T chord_dir = ceres::atan2(T(hx) * uy - T(hy) * ux, T(hx) * ux + T(hy) * uy);  // from the heading
    r[0] = T(w) * (chord_dir - half);
    return true;
  }
};

// p_i - p0_i: stay near the planned path.
struct Deviation {
  double w, x0, y0;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    r[0] = T(w) * (p[0] - T(x0));
    r[1] = T(w) * (p[1] - T(y0));
    return true;
  }
};

// max(0, distance from the planned point - half width): the lane corridor.
struct Corridor {
  double w, x0, y0, half_width;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    const T dx = p[0] - T(x0), dy = p[1] - T(y0);
    r[0] = T(w) * hinge(ceres::sqrt(dx * dx + dy * dy + T(1e-18)) - T(half_width));
    return true;
  }
};

using Interpolator = ceres::BiCubicInterpolator<ceres::Grid2D<double, 1>>;

// Clearance of the footprint's covering circles at b, the heading along
// a -> c (a counter-phase run) or fixed (crab): max(0, target - (d - radius))
// per circle, d from the distance field's bicubic interpolation.
struct Clearance {
  const Interpolator* field;
  const maps::GridSpec* grid;
  const std::vector<Vec2>* circles;
  double w, radius, target;
  double fixed_heading;  // NaN: along the path
  // Dynamic: as many residuals as circles; parameters a, b, c.
  template <typename T>
  bool operator()(T const* const* p, T* r) const {
    const T *a = p[0], *b = p[1], *c = p[2];
    T h = std::isnan(fixed_heading) ? ceres::atan2(c[1] - a[1], c[0] - a[0]) : T(fixed_heading);
    const T ch = ceres::cos(h), sh = ceres::sin(h);
    for (std::size_t k = 0; k < circles->size(); ++k) {
      const Vec2 o = (*circles)[k];
      const T x = b[0] + ch * o.x - sh * o.y, y = b[1] + sh * o.x + ch * o.y;
      const T row = (y - T(grid->origin_m.y)) / T(grid->resolution_m) - T(0.5);
      const T col = (x - T(grid->origin_m.x)) / T(grid->resolution_m) - T(0.5);
      T d;
      field->Evaluate(row, col, &d);
      r[k] = T(w) * hinge(T(target + radius) - d);
    }
    return true;
  }
};

}  // namespace rowpilot::planner::smoothing
