#include "rowpilot/tracker/envelope.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "small_qp.hpp"

namespace rowpilot::tracker {

namespace {

constexpr double kAdmitTol = 1e-9;

// The fastest rate (toward a point `distance` ahead, >= 0) from which the
// steering still stops there: moving r dt this tick, then braking at `accel`
// (covering at most r^2 / (2 accel)): r dt + r^2 / (2 accel) <= distance.
double stoppable_rate(double distance, double accel, double dt) noexcept {
  return accel * (-dt + std::sqrt(dt * dt + 2.0 * std::max(distance, 0.0) / accel));
}

Vec2 unit(double a) noexcept { return {std::cos(a), std::sin(a)}; }

}  // namespace

ActuatorEnvelope::ActuatorEnvelope(const VehicleProfile& p, double dt_s)
    : fk_(p.geometry),
      dt_(dt_s),
      rate_max_(p.steering.rate_max_radps),
      accel_max_(p.steering.accel_max_radps2),
      angle_min_(p.steering.angle_min_rad),
      angle_max_(p.steering.angle_max_rad),
      speed_max_(p.drive.max_speed_mps),
      wheel_accel_(p.drive.max_accel_mps2),
      wheel_decel_(std::max(p.drive.max_accel_mps2, p.drive.brake_decel_mps2)) {
  if (!(dt_s > 0.0 && dt_s <= 1.0)) throw_bad_input("the control period must be in (0, 1] s");
  for (Wheel w : kWheels) r_[index(w)] = p.geometry.wheel_position(w);
  reset(WheelStates{});
}

void ActuatorEnvelope::reset(const WheelStates& wheels) noexcept {
  last_ = wheels;
  wish_angle_.reset();
  for (std::size_t i = 0; i < 4; ++i) {
    last_[i].angle_rad = std::clamp(std::isfinite(wheels[i].angle_rad) ? wheels[i].angle_rad : 0.0, angle_min_, angle_max_);
    last_[i].speed_mps = std::isfinite(wheels[i].speed_mps) ? std::clamp(wheels[i].speed_mps, -speed_max_, speed_max_) : 0.0;
  }
  rate_ = {};
  update_bands();
}

void ActuatorEnvelope::commit(const WheelStates& sent, const std::optional<Twist2>& wish) noexcept {
  for (std::size_t i = 0; i < 4; ++i) {
    rate_[i] = (sent[i].angle_rad - last_[i].angle_rad) / dt_;
    last_[i] = sent[i];
  }
  wish_angle_.reset();
  if (wish && wish->is_finite()) {
    WheelArray<double> a{};
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec2 v = wish->velocity_at(r_[i]);
      // As a line: the representation nearest the angle sent.
      const double d = v.norm() > 1e-9 ? direction_of(v.y, v.x) : sent[i].angle_rad;
      const double e = angle_diff(d, sent[i].angle_rad);
      a[i] = sent[i].angle_rad + (std::abs(e) > 0.5 * kPi ? angle_diff(opposite_direction(d), sent[i].angle_rad) : e);
    }
    wish_angle_ = a;
  }
  update_bands();
}

bool ActuatorEnvelope::at_rest() const noexcept {
  for (std::size_t i = 0; i < 4; ++i) {
    if (last_[i].speed_mps != 0.0 || rate_[i] != 0.0) return false;
  }
  return true;
}

void ActuatorEnvelope::update_bands() noexcept {
  for (std::size_t i = 0; i < 4; ++i) {
    const double th = last_[i].angle_rad, r = rate_[i];
    double lo = std::max(-rate_max_, r - accel_max_ * dt_);
    double hi = std::min(rate_max_, r + accel_max_ * dt_);
    // Able to stop before either end of the range.
    const double up = stoppable_rate(angle_max_ - th, accel_max_, dt_);
    const double down = -stoppable_rate(th - angle_min_, accel_max_, dt_);
    if (up < lo) {
      hi = lo;  // too fast toward the upper end already: brake as hard as allowed
    } else if (down > hi) {
      lo = hi;
    } else {
      hi = std::min(hi, up);
      lo = std::max(lo, down);
    }
    // The band's cone (realise) must be narrower than a half turn.
    const double widest = 0.9 * kPi / dt_;
    if (hi - lo > widest) lo = 0.5 * (lo + hi) - 0.5 * widest, hi = lo + widest;
    WheelBand& b = bands_[i];
    b.angle_lo_rad = std::clamp(th + lo * dt_, angle_min_, angle_max_);
    b.angle_hi_rad = std::clamp(th + hi * dt_, angle_min_, angle_max_);
    const double s = last_[i].speed_mps;
    b.speed_hi_mps = std::min(speed_max_, s + (s >= 0.0 ? wheel_accel_ : wheel_decel_) * dt_);
    b.speed_lo_mps = std::max(-speed_max_, s - (s > 0.0 ? wheel_decel_ : wheel_accel_) * dt_);
  }
}

bool ActuatorEnvelope::admits(const WheelStates& w) const noexcept {
  for (std::size_t i = 0; i < 4; ++i) {
    const WheelBand& b = bands_[i];
    if (!(w[i].angle_rad >= b.angle_lo_rad - kAdmitTol && w[i].angle_rad <= b.angle_hi_rad + kAdmitTol)) return false;
    if (!(w[i].speed_mps >= b.speed_lo_mps - kAdmitTol && w[i].speed_mps <= b.speed_hi_mps + kAdmitTol)) return false;
  }
  return true;
}

double ActuatorEnvelope::speed_toward(std::size_t i, double target) const noexcept {
  return std::clamp(target, bands_[i].speed_lo_mps, bands_[i].speed_hi_mps);
}

double ActuatorEnvelope::angle_toward(std::size_t i, double target) const noexcept {
  const double th = last_[i].angle_rad;
  const double e = std::clamp(target, angle_min_, angle_max_) - th;
  const WheelBand& b = bands_[i];
  // Arrive this tick if the band allows it and the rate can be 0 at the next.
  if (th + e >= b.angle_lo_rad && th + e <= b.angle_hi_rad && std::abs(e) <= accel_max_ * dt_ * dt_) return th + e;
  const double r = std::copysign(std::min(rate_max_, stoppable_rate(std::abs(e), accel_max_, dt_)), e);
  return std::clamp(th + r * dt_, b.angle_lo_rad, b.angle_hi_rad);
}

WheelStates ActuatorEnvelope::steer_toward(const WheelAngles& target) const noexcept {
  WheelStates w{};
  for (std::size_t i = 0; i < 4; ++i) {
    w[i].angle_rad = angle_toward(i, std::isfinite(target[i]) ? target[i] : last_[i].angle_rad);
    w[i].speed_mps = speed_toward(i, 0.0);
  }
  return w;
}

WheelStates ActuatorEnvelope::brake() const noexcept {
  WheelStates w{};
  for (std::size_t i = 0; i < 4; ++i) {
    w[i].angle_rad = std::clamp(last_[i].angle_rad, bands_[i].angle_lo_rad, bands_[i].angle_hi_rad);
    w[i].speed_mps = speed_toward(i, 0.0);
  }
  return w;
}

namespace {

// One wheel's part of a fit: its steering band, the sense it rolls in
// (sigma) and its band of rolling speed in that sense.
struct WheelFit {
  WheelBand band;
  double sigma = 1.0;
  double speed_lo = 0.0, speed_hi = 0.0;  // >= 0, in the sense sigma
  [[nodiscard]] double mid() const noexcept { return 0.5 * (band.angle_lo_rad + band.angle_hi_rad); }
  [[nodiscard]] double half() const noexcept { return 0.5 * (band.angle_hi_rad - band.angle_lo_rad); }
};

}  // namespace

// The rigid twist nearest t_d whose wheels all fit (see realise), or nullopt.
static std::optional<Eigen::Vector3d> rigid_fit(const WheelArray<WheelFit>& f, const WheelArray<Vec2>& r, const Eigen::Vector3d& t_d) {
  // The rows of A t <= b. Wheel i's velocity is M_i t = (vx - omega y_i, vy + omega x_i).
  detail::QpRows A(detail::kMaxQpRows, 3);
  detail::QpVector rhs(detail::kMaxQpRows);
  int m = 0;
  const auto row = [&](std::size_t i, Vec2 g, double bound) {  // g . v_i <= bound
    A.row(m) << g.x, g.y, -g.x * r[i].y + g.y * r[i].x;
    rhs(m) = bound;
    ++m;
  };
  for (std::size_t i = 0; i < 4; ++i) {
    const double s = f[i].sigma;
    const Vec2 n_lo{-std::sin(f[i].band.angle_lo_rad), std::cos(f[i].band.angle_lo_rad)};
    const Vec2 n_hi{-std::sin(f[i].band.angle_hi_rad), std::cos(f[i].band.angle_hi_rad)};
    row(i, n_lo * -s, 0.0);              // s v_i is counter-clockwise of the band's low end...
    row(i, n_hi * s, 0.0);               // ...and clockwise of its high end...
    row(i, unit(f[i].mid()) * -s, 0.0);  // ...and not opposite the band (which a band of no width would allow)
  }
  // Nearest in the four wheels' velocities: sum |v_i - v_i,d|^2 is
  // 4 |v - v_d|^2 + sum |r_i|^2 (omega - omega_d)^2.
  double rho2 = 0.0;
  for (const Vec2& q : r) rho2 += 0.25 * q.dot(q);
  const Eigen::Vector3d Q(1.0, 1.0, rho2);  // the diagonal
  // First the direction: the twist nearest the desired whose wheels point
  // inside their steering bands (homogeneous cones: any multiple of it
  // points the same way). Then the speed: that twist scaled, as near to
  // itself as the wheels' speed bands allow. So what cannot be steered in
  // time is steered less, and what the wheels cannot speed up to in time is
  // driven slower.
  // A projection onto the apex (the desired points away from every
  // direction the bands allow) is no direction to scale.
  const auto point = [&](const std::optional<Eigen::Vector3d>& t) { return t && t_d.norm() > 1e-9 && t->norm() < 1e-6 * t_d.norm(); };
  const std::optional<Eigen::Vector3d> t = detail::solve_small_qp(Q, t_d, A.topRows(m), rhs.head(m));
  if (t && !point(t)) {
    const Twist2 dir{(*t)(0), (*t)(1), (*t)(2)};
    // Scaling a direction the QP brought to (nearly) nothing is no fit.
    const double floor = 1e-6 * std::max(1e-6, t_d.norm());
    double lo = 0.0, hi = 1e300;
    bool standing = false;
    for (std::size_t i = 0; i < 4; ++i) {
      const double n = dir.velocity_at(r[i]).norm();
      if (n > floor)
        lo = std::max(lo, f[i].speed_lo / n), hi = std::min(hi, f[i].speed_hi / n);
      else
        standing = standing || f[i].speed_lo > 0.0;  // a wheel that must keep rolling, asked to stand
    }
    if (!standing && lo <= hi && std::clamp(1.0, lo, hi) * t->norm() <= 1e3 * (1.0 + t_d.norm())) return *t * std::clamp(1.0, lo, hi);
  }
  // Direction and speed at once, the rolling speed bounded within the
  // band's cone by |v| cos(half) <= u_m . (s v) <= |v|.
  for (std::size_t i = 0; i < 4; ++i) {
    const double s = f[i].sigma;
    const Vec2 u_m = unit(f[i].mid());
    if (f[i].speed_lo > 0.0) row(i, u_m * -s, -f[i].speed_lo);
    row(i, u_m * s, f[i].speed_hi * std::cos(f[i].half()));
  }
  const std::optional<Eigen::Vector3d> joint = detail::solve_small_qp(Q, t_d, A.topRows(m), rhs.head(m));
  if (point(joint)) return std::nullopt;  // standing is all that fits: no fit to drive with
  return joint;
}

Realised ActuatorEnvelope::realise(const Twist2& desired_in, bool front_only) const noexcept {
  const Twist2 desired = desired_in.is_finite() ? desired_in : Twist2{};
  const Eigen::Vector3d t_d(desired.vx_mps, desired.vy_mps, desired.omega_radps);
  WheelArray<WheelFit> plain{}, braked{};
  WheelArray<Vec2> v_d{};
  for (std::size_t i = 0; i < 4; ++i) {
    WheelFit& f = plain[i];
    f.band = bands_[i];
    if (front_only && (i == index(Wheel::rl) || i == index(Wheel::rr))) {
      f.band.angle_lo_rad = f.band.angle_hi_rad = std::clamp(0.0, f.band.angle_lo_rad, f.band.angle_hi_rad);
    }
    // The sense it rolls now, or where the band holds both, the sense the desired motion asks for.
    v_d[i] = desired.velocity_at(r_[i]);
    const bool forward_ok = f.band.speed_hi_mps > 0.0, backward_ok = f.band.speed_lo_mps < 0.0;
    f.sigma = forward_ok && backward_ok ? (unit(f.mid()).dot(v_d[i]) >= 0.0 ? 1.0 : -1.0) : (backward_ok ? -1.0 : 1.0);
    f.speed_lo = f.sigma > 0 ? std::max(f.band.speed_lo_mps, 0.0) : std::max(-f.band.speed_hi_mps, 0.0);
    f.speed_hi = f.sigma > 0 ? std::max(f.band.speed_hi_mps, 0.0) : std::max(-f.band.speed_lo_mps, 0.0);
    // Braked: a wheel turning toward the angle the desired twist asks of it
    // turns no faster, relative to that angle's own motion, than it can
    // still stop on it (the steering is a double integrator: the nearest
    // reachable angle alone swings past the target and rings):
    // (r - r_t) dt + (r - r_t)^2 / (2 a) <= e.
    WheelFit& b = braked[i] = f;
    const Vec2 v = v_d[i] * f.sigma;
    if (v.norm() > 1e-9) {
      const double th = last_[i].angle_rad;
      const double e = angle_diff(direction_of(v.y, v.x), th);
      double target_rate = 0.0;
      if (wish_angle_) {
        const double moved = angle_diff(th + e, (*wish_angle_)[i]);
        if (std::abs(moved) < 0.5 * kPi) target_rate = std::clamp(moved / dt_, -rate_max_, rate_max_);
      }
      const double reach = stoppable_rate(std::abs(e), accel_max_, dt_);
      if (e >= 0.0)
        b.band.angle_hi_rad = std::clamp(th + (target_rate + reach) * dt_, b.band.angle_lo_rad, b.band.angle_hi_rad);
      else
        b.band.angle_lo_rad = std::clamp(th + (target_rate - reach) * dt_, b.band.angle_lo_rad, b.band.angle_hi_rad);
    }
  }
  Realised out;
  out.wish = desired;
  const auto finish = [&](const Eigen::Vector3d& t, const WheelArray<WheelFit>& f) {
    out.twist = {t(0), t(1), t(2)};
    out.changed = (t - t_d).norm() > 1e-9 * (1.0 + t_d.norm());
    for (std::size_t i = 0; i < 4; ++i) {
      const WheelBand& b = f[i].band;
      const Vec2 v = out.twist.velocity_at(r_[i]) * f[i].sigma;
      const double speed = v.norm();
      // The band's point for the wheel's direction (a wheel at rest brakes its steering).
      const double angle = speed > 1e-12 ? f[i].mid() + angle_diff(direction_of(v.y, v.x), f[i].mid()) : last_[i].angle_rad;
      out.setpoints[i].angle_rad = std::clamp(angle, b.angle_lo_rad, b.angle_hi_rad);
      out.setpoints[i].speed_mps = std::clamp(f[i].sigma * speed, b.speed_lo_mps, b.speed_hi_mps);
    }
    return out;
  };
  // Most ticks the wish itself fits every (braked) band: it is sent as it is.
  bool fits = true;
  for (std::size_t i = 0; i < 4 && fits; ++i) {
    const WheelFit& f = braked[i];
    const Vec2 v = v_d[i] * f.sigma;
    const double speed = v.norm();
    if (speed <= 1e-12) {
      fits = f.speed_lo <= 0.0;
      continue;
    }
    const double angle = f.mid() + angle_diff(direction_of(v.y, v.x), f.mid());
    fits = angle >= f.band.angle_lo_rad && angle <= f.band.angle_hi_rad && speed >= f.speed_lo && speed <= f.speed_hi;
  }
  if (fits) return finish(t_d, braked);
  if (const auto t = rigid_fit(braked, r_, t_d)) return finish(*t, braked);
  if (const auto t = rigid_fit(plain, r_, t_d)) return finish(*t, plain);
  out.changed = true;
  // No rigid twist fits the bands. Where every wheel can stand this tick,
  // stand and steer toward the desired twist's wheel angles (no wheel
  // rolls, so none scrubs): driving resumes once they agree.
  bool can_stand = true;
  for (const WheelFit& f : plain) can_stand = can_stand && f.speed_lo <= 0.0;
  if (can_stand) {
    // Toward the rigid twist nearest the desired that the steering's range
    // allows at all (a wish beyond the range would be waited for forever).
    WheelArray<WheelFit> reach = plain;
    const bool narrow = angle_max_ - angle_min_ < 0.9 * kPi;
    for (WheelFit& f : reach) {
      f.speed_lo = 0.0, f.speed_hi = 1e300;
      if (narrow) f.band.angle_lo_rad = angle_min_, f.band.angle_hi_rad = angle_max_;
    }
    const std::optional<Eigen::Vector3d> toward = narrow ? rigid_fit(reach, r_, t_d) : std::nullopt;
    const Twist2 aim = toward ? Twist2{(*toward)(0), (*toward)(1), (*toward)(2)} : desired;
    WheelAngles target{};
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec2 v = aim.velocity_at(r_[i]) * plain[i].sigma;
      target[i] = v.norm() > 1e-12 ? last_[i].angle_rad + angle_diff(direction_of(v.y, v.x), last_[i].angle_rad) : last_[i].angle_rad;
    }
    out.setpoints = steer_toward(target);
    out.twist = {};
    return out;
  }
  // Else the rigid twist that best fits where the wheels can be (each
  // band's middle at its present speed, by least squares), each wheel then
  // put at its band's point nearest it: they disagree only by what the
  // bands' own disagreement leaves.
  out.rigid = false;
  WheelStates centre{};
  for (std::size_t i = 0; i < 4; ++i) {
    centre[i].angle_rad = plain[i].mid();
    centre[i].speed_mps = plain[i].sigma * std::clamp(std::abs(last_[i].speed_mps), plain[i].speed_lo, plain[i].speed_hi);
  }
  const Twist2 fit = fk_.solve(centre).twist;
  for (std::size_t i = 0; i < 4; ++i) {
    const WheelFit& f = plain[i];
    const Vec2 v = fit.velocity_at(r_[i]) * f.sigma;
    const double angle = v.norm() > 1e-12 ? f.mid() + angle_diff(direction_of(v.y, v.x), f.mid()) : last_[i].angle_rad;
    out.setpoints[i].angle_rad = std::clamp(angle, f.band.angle_lo_rad, f.band.angle_hi_rad);
    const double along = v.dot(unit(out.setpoints[i].angle_rad));
    out.setpoints[i].speed_mps = std::clamp(f.sigma * std::max(along, 0.0), f.band.speed_lo_mps, f.band.speed_hi_mps);
  }
  out.twist = fit;
  return out;
}

}  // namespace rowpilot::tracker
