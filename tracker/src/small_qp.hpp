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
// Method: in three variables the optimum has at most three active
// constraints, and a set S of them is optimal exactly when the minimiser on
// A_S t = b_S is feasible and its multipliers are >= 0 (the KKT conditions,
// sufficient for a convex problem). Every optimal set with a positive
// multiplier contains a row violated at t_d, so the sets are enumerated by
// size, each holding a violated row: a handful in the common case, a few
// hundred at worst, each a 1-3 unknown solve on a precomputed Gram matrix.

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <optional>

namespace rowpilot::tracker::detail {

inline constexpr int kMaxQpRows = 20;
using QpRows = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor, kMaxQpRows, 3>;
using QpVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxQpRows, 1>;

// nullopt when the constraints admit no point (to `tol`, in the units of b
// after each row is normalised to unit length).
[[nodiscard]] inline std::optional<Eigen::Vector3d> solve_small_qp(const Eigen::Vector3d& q, const Eigen::Vector3d& t_d, QpRows A, QpVector b,
                                                                   double tol = 1e-10) {
  const Eigen::Index m_in = A.rows();
  // Normalise the rows; a zero row is 0 <= b, which holds or cannot.
  Eigen::Index m = 0;
  for (Eigen::Index j = 0; j < m_in; ++j) {
    const double n = A.row(j).norm();
    if (!(n > 1e-300)) {
      if (b(j) < -tol) return std::nullopt;
      continue;
    }
    A.row(m) = A.row(j) / n;
    b(m) = b(j) / n;
    ++m;
  }
  A.conservativeResize(m, 3);
  b.conservativeResize(m);
  const QpVector r = A * t_d - b;  // > 0: violated at t_d
  if (m == 0 || r.maxCoeff() <= tol) return t_d;

  const Eigen::Vector3d h = q.cwiseInverse();  // Q^-1, diagonal
  const QpRows AH = A * h.asDiagonal();
  // The Gram matrix P = A H A', a column at a time as the sets need them
  // (most steps need one or two).
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxQpRows, kMaxQpRows> gram(m, m);
  std::array<bool, kMaxQpRows> have{};
  const auto column = [&](Eigen::Index j) {
    if (!have[static_cast<std::size_t>(j)]) gram.col(j) = A * AH.row(j).transpose(), have[static_cast<std::size_t>(j)] = true;
  };
  const auto P = [&](Eigen::Index i, Eigen::Index j) { return gram(i, j); };
  const auto violated = [&](Eigen::Index j) { return r(j) > tol; };

  // The candidate of active set {j...} with multipliers lambda: feasible?
  const auto feasible = [&](std::initializer_list<std::pair<Eigen::Index, double>> active) {
    for (const auto& [j, lambda] : active) {
      if (lambda < -tol) return false;
    }
    for (const auto& [j, lambda] : active) column(j);
    for (Eigen::Index i = 0; i < m; ++i) {
      double after = r(i);
      for (const auto& [j, lambda] : active) after -= P(i, j) * lambda;
      if (after > tol) return false;
    }
    return true;
  };
  const auto point = [&](std::initializer_list<std::pair<Eigen::Index, double>> active) {
    Eigen::Vector3d t = t_d;
    for (const auto& [j, lambda] : active) t -= AH.row(j).transpose() * lambda;
    return t;
  };

  for (Eigen::Index j = 0; j < m; ++j) {
    if (!violated(j)) continue;
    column(j);
    const double lambda = r(j) / P(j, j);
    if (feasible({{j, lambda}})) return point({{j, lambda}});
  }
  for (Eigen::Index j = 0; j < m; ++j) {
    for (Eigen::Index k = j + 1; k < m; ++k) {
      if (!violated(j) && !violated(k)) continue;
      column(j), column(k);
      const double det = P(j, j) * P(k, k) - P(j, k) * P(k, j);
      if (!(std::abs(det) > 1e-12 * P(j, j) * P(k, k))) continue;  // parallel rows
      const double lj = (P(k, k) * r(j) - P(j, k) * r(k)) / det;
      const double lk = (P(j, j) * r(k) - P(k, j) * r(j)) / det;
      if (feasible({{j, lj}, {k, lk}})) return point({{j, lj}, {k, lk}});
    }
  }
  for (Eigen::Index j = 0; j < m; ++j) {
    for (Eigen::Index k = j + 1; k < m; ++k) {
      for (Eigen::Index l = k + 1; l < m; ++l) {
        if (!violated(j) && !violated(k) && !violated(l)) continue;
        column(j), column(k), column(l);
        Eigen::Matrix3d G;
        G << P(j, j), P(j, k), P(j, l), P(k, j), P(k, k), P(k, l), P(l, j), P(l, k), P(l, l);
        const double scale = P(j, j) * P(k, k) * P(l, l);
        if (!(std::abs(G.determinant()) > 1e-10 * scale)) continue;  // dependent rows
        const Eigen::Vector3d lambda = G.inverse() * Eigen::Vector3d(r(j), r(k), r(l));
        if (feasible({{j, lambda(0)}, {k, lambda(1)}, {l, lambda(2)}})) return point({{j, lambda(0)}, {k, lambda(1)}, {l, lambda(2)}});
      }
    }
  }
  return std::nullopt;
}

}  // namespace rowpilot::tracker::detail
