#pragma once
// A strictly convex quadratic programme in three variables with a few linear
// inequalities, solved exactly:
//     minimise (t - t_d)' Q (t - t_d)   subject to   A t <= b,
// Q diagonal (positive).
// The envelope (envelope.cpp) solves one per control step, with 12 to 20 rows, and
// the decoupled law's whole step must stay within a few microseconds: no
// Debian 12 package ships a small dense QP solver (OSQP, qpOASES, quadprog
// are not packaged), and a general NLP solver costs a hundred times more.
//
// Method: Goldfarb and Idnani's dual active-set method (Math. Programming
// 27, 1983). With u = Q^(1/2) t the problem is the projection of u_d onto a
// polyhedron. Starting from the unconstrained optimum, the most violated
// constraint is added and the point moved toward it along the part of its
// normal orthogonal to the active ones, dropping an active constraint whose
// multiplier would turn negative; each iteration keeps the multipliers
// non-negative and raises the dual objective, so it ends in a few steps at
// the optimum (the KKT conditions hold exactly), or finds that the violated
// constraint cannot be met with the active ones (no feasible point). At most
// three constraints are active, and each step is a solve of at most three
// unknowns.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace rowpilot::tracker::detail {

inline constexpr int kMaxQpRows = 20;
using QpRows = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor, kMaxQpRows, 3>;
using QpVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxQpRows, 1>;

// Cones that meet only at their common apex (homogeneous rows, b = 0, as
// the envelope's direction problem has) may, within rounding, be reported
// as admitting no point rather than the apex: the envelope takes either as
// "no direction fits".
//
// nullopt when the constraints admit no point (to `tol`, in the units of b
// after each row is normalised to unit length).
[[nodiscard]] inline std::optional<Eigen::Vector3d> solve_small_qp(const Eigen::Vector3d& q, const Eigen::Vector3d& t_d, QpRows A,
                                                                   QpVector b, double tol = 1e-10) {
  // To u = Q^(1/2) t: the rows become A Q^(-1/2), then unit length; a zero
  // row is 0 <= b, which holds or cannot.
  const Eigen::Vector3d root = q.cwiseSqrt();
  const Eigen::Index m_in = A.rows();
  Eigen::Index m = 0;
  for (Eigen::Index j = 0; j < m_in; ++j) {
    const Eigen::RowVector3d row = A.row(j).cwiseQuotient(root.transpose());
    const double n = row.norm();
    if (!(n > 1e-300)) {
      if (b(j) < -tol) return std::nullopt;
      continue;
    }
    A.row(m) = row / n;
    b(m) = b(j) / n;
    ++m;
  }
  Eigen::Vector3d u = root.cwiseProduct(t_d);
  const auto back = [&] { return Eigen::Vector3d(u.cwiseQuotient(root)); };

  // The active set: its rows' indices and multipliers (at most three,
  // linearly independent).
  std::array<Eigen::Index, 3> active{};
  std::array<double, 3> lambda{};
  int k = 0;
  const auto drop = [&](int i) {
    for (int j = i; j + 1 < k; ++j)
      active[static_cast<std::size_t>(j)] = active[static_cast<std::size_t>(j + 1)],
      lambda[static_cast<std::size_t>(j)] = lambda[static_cast<std::size_t>(j + 1)];
    --k;
  };
  // Each step adds a constraint or drops one. The method is finite and takes
  // a handful; the bound only guards against rounding cycling it.
  constexpr int kMaxSteps = 64 + 8 * kMaxQpRows;
  int steps = 0;
  for (;;) {
    // The most violated constraint.
    Eigen::Index p = -1;
    double worst = tol;
    for (Eigen::Index j = 0; j < m; ++j) {
      const double s = A.row(j).dot(u) - b(j);
      if (s > worst) worst = s, p = j;
    }
    if (p < 0) return back();
    const Eigen::Vector3d n_p = A.row(p).transpose();
    double lambda_p = 0.0;
    // Move toward p until it holds, dropping actives on the way.
    for (;;) {
      if (++steps > kMaxSteps) return std::nullopt;
      // r = N+ n_p (the actives' share of n_p), z = n_p - N r (the rest).
      Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 3> N(3, k);
      for (int i = 0; i < k; ++i) N.col(i) = A.row(active[static_cast<std::size_t>(i)]).transpose();
      Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> r(k);
      if (k > 0) r = (N.transpose() * N).ldlt().solve(N.transpose() * n_p);
      // (With three actives n_p lies in their span: z is rounding.)
      const Eigen::Vector3d z = k == 3 ? Eigen::Vector3d::Zero() : k > 0 ? Eigen::Vector3d(n_p - N * r) : n_p;
      // The partial step: the first active multiplier to reach zero.
      double t1 = std::numeric_limits<double>::infinity();
      int leaving = -1;
      for (int i = 0; i < k; ++i) {
        if (r(i) > 1e-12) {
          const double ti = lambda[static_cast<std::size_t>(i)] / r(i);
          if (ti < t1) t1 = ti, leaving = i;
        }
      }
      // The full step: the one that makes p hold with equality.
      const double zz = z.squaredNorm();
      const double s_p = n_p.dot(u) - b(p);
      const double t2 = zz > 1e-12 ? s_p / zz : std::numeric_limits<double>::infinity();
      const double t = std::min(t1, t2);
      if (!std::isfinite(t)) return std::nullopt;  // p cannot hold with the actives
      if (std::isfinite(t2)) u -= t * z;
      for (int i = 0; i < k; ++i) lambda[static_cast<std::size_t>(i)] -= t * r(i);
      lambda_p += t;
      if (t2 <= t1) {
        active[static_cast<std::size_t>(k)] = p;
        lambda[static_cast<std::size_t>(k)] = lambda_p;
        ++k;
        break;
      }
      drop(leaving);
    }
  }
}

}  // namespace rowpilot::tracker::detail
