// The actuator envelope: the small QP against exhaustive enumeration; a
// twist inside the bands is realised exactly; long random sequences of
// wishes give setpoints within every limit, from rigid twists; re-steering
// reaches its target on the fastest profile without overshoot; braking
// stops within the drive's limits; the range is never left.

#include "rowpilot/tracker/envelope.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <random>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"
#include "small_qp.hpp"
#include "support/test_data.hpp"

namespace rowpilot::tracker {
namespace {

constexpr double kDt = 0.02;

// The QP's optimum by brute force: every subset of up to three rows taken
// as equalities, the best feasible point (feasibility as the solver's).
std::optional<Eigen::Vector3d> brute_force(const Eigen::Matrix3d& Q, const Eigen::Vector3d& t_d, const detail::QpRows& A,
                                           const detail::QpVector& b) {
  const auto m = A.rows();
  const auto feasible = [&](const Eigen::Vector3d& t) {
    for (Eigen::Index j = 0; j < m; ++j) {
      if (A.row(j).dot(t) - b(j) > 1e-9 * A.row(j).norm()) return false;
    }
    return true;
  };
  std::optional<Eigen::Vector3d> best;
  double best_cost = 1e300;
  const auto consider = [&](const Eigen::Vector3d& t) {
    const double cost = (t - t_d).dot(Q * (t - t_d));
    if (feasible(t) && cost < best_cost) best_cost = cost, best = t;
  };
  consider(t_d);
  const Eigen::Matrix3d H = Q.inverse();
  std::vector<Eigen::Index> rows;
  const auto solve = [&] {
    const auto k = static_cast<Eigen::Index>(rows.size());
    Eigen::MatrixXd As(k, 3);
    Eigen::VectorXd bs(k);
    for (Eigen::Index i = 0; i < k; ++i) As.row(i) = A.row(rows[static_cast<std::size_t>(i)]), bs(i) = b(rows[static_cast<std::size_t>(i)]);
    const Eigen::MatrixXd G = As * H * As.transpose();
    if (std::abs(G.determinant()) < 1e-14) return;
    const Eigen::VectorXd lambda = G.inverse() * (As * t_d - bs);
    consider(t_d - H * As.transpose() * lambda);
  };
  for (Eigen::Index i = 0; i < m; ++i) {
    rows = {i};
    solve();
    for (Eigen::Index j = i + 1; j < m; ++j) {
      rows = {i, j};
      solve();
      for (Eigen::Index k = j + 1; k < m; ++k) {
        rows = {i, j, k};
        solve();
      }
    }
  }
  return best;
}

TEST(SmallQp, FindsTheOptimumThatExhaustiveEnumerationFinds) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  int infeasible = 0;
  const int trials = test::kSanitized ? 200 : 1000;
  for (int trial = 0; trial < trials; ++trial) {
    const int m = 4 + trial % 17;
    detail::QpRows A(m, 3);
    detail::QpVector b(m);
    for (int j = 0; j < m; ++j) {
      A.row(j) << n(rng), n(rng), n(rng);
      b(j) = 0.3 * n(rng) + 0.2;
    }
    // Degenerate rows as the envelope makes them: a repeated row, and a
    // scaled copy of another.
    if (trial % 5 == 0) A.row(m - 1) = A.row(0), b(m - 1) = b(0);
    if (trial % 7 == 0) A.row(m - 2) = 3.0 * A.row(1), b(m - 2) = 3.0 * b(1);
    const Eigen::Vector3d q(0.1 + std::abs(n(rng)), 0.1 + std::abs(n(rng)), 0.1 + std::abs(n(rng)));
    const Eigen::Matrix3d Q = q.asDiagonal();
    const Eigen::Vector3d t_d(2 * n(rng), 2 * n(rng), 2 * n(rng));
    const auto mine = detail::solve_small_qp(q, t_d, A, b);
    const auto theirs = brute_force(Q, t_d, A, b);
    ASSERT_EQ(mine.has_value(), theirs.has_value()) << "trial " << trial;
    if (!mine) {
      ++infeasible;
      continue;
    }
    const double mine_cost = (*mine - t_d).dot(Q * (*mine - t_d)), their_cost = (*theirs - t_d).dot(Q * (*theirs - t_d));
    EXPECT_NEAR(mine_cost, their_cost, 1e-7 * (1.0 + their_cost)) << "trial " << trial;
    EXPECT_LT((*mine - *theirs).norm(), 1e-5) << "trial " << trial;
  }
  // Both kinds of problem were met.
  EXPECT_GT(infeasible, trials / 20);
  EXPECT_LT(infeasible, trials - trials / 20);
}

TEST(Envelope, ATwistInsideTheBandsIsRealisedExactly) {
  const VehicleProfile p = test::paper_prototype();
  const InverseKinematics ik(p);
  ActuatorEnvelope e(p, kDt);
  const Twist2 t{0.8, 0.05, 0.3};
  const IkResult at = ik.solve(t, {});
  // Rolling at that twist already: the same twist again is inside every band.
  e.reset(at.wheels);
  const Realised r = e.realise(t);
  EXPECT_TRUE(r.rigid);
  EXPECT_FALSE(r.changed);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(r.setpoints[i].angle_rad, at.wheels[i].angle_rad, 1e-12);
    EXPECT_NEAR(r.setpoints[i].speed_mps, at.wheels[i].speed_mps, 1e-12);
  }
}

// Random wishes (a random walk of curvature and crab, with jumps, forwards
// and backwards, and stops), each realised and sent: every step within the
// steering and drive limits (checked from the setpoints alone), nearly
// always from a rigid twist whose wheels do not scrub.
TEST(Envelope, RandomWishesGiveSetpointsWithinEveryLimitFromRigidTwists) {
  const VehicleProfile p = test::paper_prototype();
  const ForwardKinematics fk(p.geometry);
  ActuatorEnvelope e(p, kDt);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double kappa = 0.0, beta = 0.0, speed = 0.0, target = 1.0;
  WheelStates last{};
  WheelArray<double> rate{};
  int non_rigid = 0, steps = 0;
  double worst_scrub = 0.0;
  const double speed_step = std::max(p.drive.max_accel_mps2, p.drive.brake_decel_mps2) * kDt;
  for (int k = 0; k < 30000; ++k) {
    if (u(rng) < 0.002) target = (u(rng) < 0.3 ? -1.0 : 1.0) * 3.0 * u(rng);       // a new speed, sometimes reversing
    if (u(rng) < 0.01) kappa = 2.5 * (u(rng) - 0.5), beta = 0.8 * (u(rng) - 0.5);  // a jump
    kappa = 0.99 * kappa + 0.05 * n(rng);
    beta = 0.99 * beta + 0.02 * n(rng);
    speed += std::clamp(target - speed, -0.04, 0.04);
    const Twist2 wish{speed * std::cos(beta), speed * std::sin(beta), std::abs(speed) * kappa};
    const Realised r = e.realise(wish);
    ASSERT_TRUE(e.admits(r.setpoints)) << "step " << k;
    for (std::size_t i = 0; i < 4; ++i) {
      const double q = (r.setpoints[i].angle_rad - last[i].angle_rad) / kDt;
      ASSERT_LE(std::abs(q), p.steering.rate_max_radps * (1 + 1e-9)) << "step " << k;
      ASSERT_LE(std::abs(q - rate[i]) / kDt, p.steering.accel_max_radps2 * (1 + 1e-6)) << "step " << k;
      ASSERT_GE(r.setpoints[i].angle_rad, p.steering.angle_min_rad - 1e-9);
      ASSERT_LE(r.setpoints[i].angle_rad, p.steering.angle_max_rad + 1e-9);
      ASSERT_LE(std::abs(r.setpoints[i].speed_mps - last[i].speed_mps), speed_step * (1 + 1e-6)) << "step " << k;
      ASSERT_LE(std::abs(r.setpoints[i].speed_mps), p.drive.max_speed_mps * (1 + 1e-9));
      rate[i] = q;
    }
    if (r.rigid) {
      EXPECT_LT(fk.solve(r.setpoints).residual_rms_mps, 1e-9) << "step " << k;
    } else {
      ++non_rigid;
      worst_scrub = std::max(worst_scrub, fk.solve(r.setpoints).residual_rms_mps);
    }
    ++steps;
    last = r.setpoints;
    e.commit(r.setpoints);
  }
  // Rarely (a jump of the wish while the wheels swing) no rigid twist fits;
  // the wheels then disagree by centimetres a second at most.
  EXPECT_LT(non_rigid, steps / 200);
  EXPECT_LT(worst_scrub, 0.03);
}

TEST(Envelope, ReSteeringArrivesAtRestOnTheFastestProfileWithoutOvershoot) {
  const VehicleProfile p = test::paper_prototype();
  ActuatorEnvelope e(p, kDt);
  const WheelAngles target{deg_to_rad(55.0), deg_to_rad(-40.0), deg_to_rad(10.0), 0.0};
  int ticks = 0;
  double peak = 0.0;
  for (; ticks < 500 && !(e.at_rest() && angles_of(e.last()) == target); ++ticks) {
    const WheelStates w = e.steer_toward(target);
    peak = std::max(peak, w[0].angle_rad);
    e.commit(w);
  }
  ASSERT_LT(ticks, 500);
  EXPECT_LE(peak, target[0] + 1e-12);  // never past it
  // The 55 deg move's time-optimal duration (trapezoid: 0.25 s to full rate) and a few ticks of the discrete braking.
  const double optimal = steering_move_time_s(p.steering, target[0]);
  EXPECT_LE(ticks * kDt, optimal + 0.12);
  EXPECT_GE(ticks * kDt, optimal - kDt);
}

TEST(Envelope, BrakingStopsWithinTheDriveLimitsAndTheRangeIsNeverLeft) {
  const VehicleProfile p = test::paper_prototype();
  ActuatorEnvelope e(p, kDt);
  // Steering hard toward the range's end at full rate, then braking.
  WheelStates w{};
  for (int k = 0; k < 200; ++k) {
    w = e.steer_toward({deg_to_rad(200.0), deg_to_rad(200.0), deg_to_rad(-200.0), deg_to_rad(-200.0)});
    for (const WheelState& s : w) {
      ASSERT_LE(s.angle_rad, p.steering.angle_max_rad + 1e-12);
      ASSERT_GE(s.angle_rad, p.steering.angle_min_rad - 1e-12);
    }
    e.commit(w);
  }
  EXPECT_NEAR(w[0].angle_rad, p.steering.angle_max_rad, 1e-9);  // it got there, and stopped
  EXPECT_TRUE(e.at_rest());
  // At 2 m/s on every wheel, brake: zero after v / a, never faster.
  e.reset({{{0.0, 2.0}, {0.0, 2.0}, {0.0, 2.0}, {0.0, 2.0}}});
  int ticks = 0;
  for (; ticks < 200 && !e.at_rest(); ++ticks) e.commit(e.brake());
  EXPECT_NEAR(ticks * kDt, 2.0 / std::max(p.drive.max_accel_mps2, p.drive.brake_decel_mps2), kDt + 1e-9);
}

TEST(Envelope, FrontOnlyKeepsTheRearWheelsStraight) {
  const VehicleProfile p = test::paper_prototype();
  ActuatorEnvelope e(p, kDt);
  for (int k = 0; k < 100; ++k) {
    const Realised r = e.realise(Twist2{0.05 * k, 0.0, 0.02 * k}, true);
    EXPECT_EQ(r.setpoints[2].angle_rad, 0.0);
    EXPECT_EQ(r.setpoints[3].angle_rad, 0.0);
    e.commit(r.setpoints);
  }
  EXPECT_GT(e.last()[0].angle_rad, deg_to_rad(5.0));
}

}  // namespace
}  // namespace rowpilot::tracker
