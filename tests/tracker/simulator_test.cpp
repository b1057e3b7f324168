// The simulator's physics against closed forms: steady-state cornering on
// linear tyres (every slip angle a_y / (g c)), saturation on the friction
// circle, loads and creep on a side slope, the speed loops on a grade, the
// steering's step planner following a moving target, and the RTK error's
// Gauss-Markov statistics and loss of fix.

#include "rowpilot/tracker/simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/tracker/pose_error.hpp"
#include "support/test_data.hpp"

namespace rowpilot::tracker {
namespace {

constexpr double kG = 9.81;

// Drives the twist open loop (exact inverse kinematics) for `seconds`; returns the simulator.
Simulator drive(const VehicleProfile& p, SimOptions so, const Twist2& twist, double seconds) {
  Simulator sim(p, so, {});
  const InverseKinematics ik(p);
  const WheelStates w = ik.solve(twist, {}).wheels;
  sim.command(w);
  for (double t = 0.02; t <= seconds + 1e-9; t += 0.02) sim.advance(t);
  return sim;
}

// Steady-state cornering on tyres whose cornering stiffness is proportional
// to the load (F_y = -c F_z alpha): the lateral forces carry m a_y, so the
// load-weighted slip angle is a_y / (g c), whatever the load transfer does
// to the loads (the speed-held wheels' longitudinal forces share the turn's
// yaw moment, so front and rear need not slip alike). Rolling resistance off:
// its traction, across the steered wheels, would carry part of the turn.
TEST(Simulator, SteadyCorneringSlipAnglesAreTheClosedForm) {
  VehicleProfile p = test::paper_prototype();
  p.dynamics.rolling_resistance = 0.0;
  const double c = p.dynamics.cornering_stiffness_per_rad;
  for (const double a_y : {0.25, 0.5, 1.0, 2.0}) {
    const double radius = 2.0, v = std::sqrt(a_y * radius);
    const Simulator sim = drive(p, SimOptions{}, {v, 0.0, v / radius}, 20.0);
    const Twist2 nu = sim.body_velocity();
    const double measured = std::hypot(nu.vx_mps, nu.vy_mps) * nu.omega_radps;  // a_y in a steady turn
    double weighted = 0.0, load = 0.0;
    for (const TyreState& t : sim.tyres()) {
      weighted += t.load_n * std::abs(t.slip_angle_rad), load += t.load_n;
      EXPECT_FALSE(t.sliding);
    }
    EXPECT_NEAR(weighted / load, measured / (kG * c), 0.05 * measured / (kG * c)) << "a_y " << a_y;
    EXPECT_NEAR(measured, a_y, 0.1 * a_y);  // the turn held its radius and speed
  }
}

TEST(Simulator, BeyondTheFrictionCircleTheTyresSlideAndNoMoreThanMuGAccelerates) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.mu = 0.2;  // a_y would be 4.5 m/s^2 against mu g = 2
  const double radius = 2.0, v = 3.0;
  Simulator sim(p, so, {});
  sim.command(InverseKinematics(p).solve({v, 0.0, v / radius}, {}).wheels);
  double worst = 0.0;
  int sliding = 0;
  Twist2 before = sim.body_velocity();
  for (int k = 1; k <= 6000; ++k) {
    sim.advance(0.001 * k);
    const Twist2 nu = sim.body_velocity();
    // The body's acceleration on flat ground: only the tyres push it.
    const double ax = (nu.vx_mps - before.vx_mps) / 0.001 - before.omega_radps * before.vy_mps;
    const double ay = (nu.vy_mps - before.vy_mps) / 0.001 + before.omega_radps * before.vx_mps;
    worst = std::max(worst, std::hypot(ax, ay));
    before = nu;
    for (const TyreState& t : sim.tyres()) sliding += t.sliding ? 1 : 0;
  }
  EXPECT_GT(sliding, 1000);
  EXPECT_LT(worst, 1.02 * so.mu * kG);
}

TEST(Simulator, OnASideSlopeTheDownhillWheelsCarryMoreAndTheRobotStandsStill) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.side_slope_rad = deg_to_rad(10.0);  // rises toward +y: downhill is the robot's right
  const Simulator sim = drive(p, so, {}, 3.0);
  const auto& t = sim.tyres();
  const double total = t[0].load_n + t[1].load_n + t[2].load_n + t[3].load_n;
  EXPECT_NEAR(total, p.dynamics.mass_kg * kG * std::cos(so.side_slope_rad), 1e-6 * total);
  // Right (fr, rr) heavier by the weight's component across the slope at the centre's height.
  const double shift = p.dynamics.mass_kg * kG * std::sin(so.side_slope_rad) * p.dynamics.cog_height_m / p.geometry.track_m;
  EXPECT_NEAR((t[1].load_n + t[3].load_n) - (t[0].load_n + t[2].load_n), 2.0 * shift, 0.02 * shift);
  EXPECT_LT(std::abs(sim.body_velocity().vy_mps), 0.005);  // creeps at most millimetres a second
  EXPECT_LT(std::abs(sim.true_pose().y_m), 0.01);
}

TEST(Simulator, TheSpeedLoopsClimbAGradeAndTheWheelsStillMeasureTheirOwnSpeed) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.grade_rad = deg_to_rad(10.0);
  const Simulator sim = drive(p, so, {1.0, 0.0, 0.0}, 6.0);
  EXPECT_NEAR(sim.body_velocity().vx_mps, 1.0, 0.05);  // the PID's integral carries the grade
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(sim.measured_speeds_mps()[i], sim.wheels()[i].speed_mps, 0.05);  // the encoders see the rims
    EXPECT_GT(sim.tyres()[i].force_long_n, 0.0);                                 // pushing uphill
  }
}

TEST(Simulator, TheStepPlannerFollowsAMovingTargetWithinATick) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.wheels_off_ground = true;
  Simulator sim(p, so, {});
  const double rate = deg_to_rad(60.0);
  double worst = 0.0;
  for (int k = 1; k <= 40; ++k) {
    // A ramp within the steering's rate (to 43 deg), its start within its acceleration.
    const double t = 0.02 * k;
    const double angle = t < 1.0 / 6.0 ? 0.5 * deg_to_rad(360.0) * t * t : rate * (t - 1.0 / 12.0);
    WheelStates w{};
    for (WheelState& s : w) s.angle_rad = angle;
    sim.command(w);
    sim.advance(t + 0.02);
    if (t > 0.4) worst = std::max(worst, std::abs(sim.wheels()[0].angle_rad - (angle + rate * 0.02)));
  }
  EXPECT_LT(worst, 0.5 * p.steering.backlash_rad + rate * 0.02 + 1e-3);
}

TEST(PoseError, TheRtkErrorHasTheGaussMarkovVarianceAndCorrelation) {
  const VehicleProfile p = test::paper_prototype();
  GnssErrorModel m = p.gnss;
  m.white_sigma_m = 0.0;
  PoseErrorProcess e(PoseErrorKind::rtk, m, 0.0, 0.0);
  std::mt19937_64 rng(3);
  std::vector<double> x;
  for (int k = 0; k < 200000; ++k) x.push_back(e.sample(0.02 * k, rng).x_m);
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
  double var = 0.0, lag = 0.0;
  const auto tau_steps = static_cast<std::size_t>(m.tau_s / 0.02);
  for (std::size_t k = 0; k < x.size(); ++k) {
    var += (x[k] - mean) * (x[k] - mean);
    if (k + tau_steps < x.size()) lag += (x[k] - mean) * (x[k + tau_steps] - mean);
  }
  var /= static_cast<double>(x.size());
  lag /= static_cast<double>(x.size() - tau_steps);
  EXPECT_NEAR(std::sqrt(var), m.sigma_m, 0.15 * m.sigma_m);
  EXPECT_NEAR(lag / var, std::exp(-1.0), 0.12);  // correlation e^-1 one correlation time apart
}

TEST(PoseError, LosingTheFixTakesTheExpectedShareOfTimeAndAddsTheFloatError) {
  GnssErrorModel m;
  m.fix_losses_per_hour = 60.0;
  m.float_duration_s = 20.0;
  PoseErrorProcess e(PoseErrorKind::rtk, m, 0.0, 0.0);
  std::mt19937_64 rng(9);
  int floating = 0, n = 0;
  double sq_float = 0.0, sq_fixed = 0.0;
  int n_float = 0, n_fixed = 0;
  for (int k = 0; k < 500000; ++k, ++n) {  // 10,000 s
    const Pose2 err = e.sample(0.02 * k, rng);
    (e.fixed() ? sq_fixed : sq_float) += err.x_m * err.x_m;
    (e.fixed() ? n_fixed : n_float) += 1;
    floating += e.fixed() ? 0 : 1;
  }
  // Alternating renewal: mean fixed 60 s, mean float 20 s: a quarter of the time in float.
  EXPECT_NEAR(static_cast<double>(floating) / n, 0.25, 0.08);
  EXPECT_GT(std::sqrt(sq_float / n_float), 3.0 * std::sqrt(sq_fixed / n_fixed));
}

TEST(PoseError, WhiteNoiseIsIndependentPerFix) {
  PoseErrorProcess e(PoseErrorKind::white, GnssErrorModel{}, 0.02, 0.0);
  std::mt19937_64 rng(1);
  double sq = 0.0, lag = 0.0, prev = 0.0;
  for (int k = 0; k < 100000; ++k) {
    const double x = e.sample(0.02 * k, rng).x_m;
    sq += x * x, lag += x * prev, prev = x;
    EXPECT_TRUE(e.fixed());
  }
  EXPECT_NEAR(std::sqrt(sq / 100000), 0.02, 0.001);
  EXPECT_NEAR(lag / sq, 0.0, 0.02);
}

}  // namespace
}  // namespace rowpilot::tracker
