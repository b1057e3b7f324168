#pragma once
// The steering profiles of the paper's no-load bench experiment (its Fig. 7 and
// Table 2): the body runs at a constant V = 2.778 m/s (10 km/h) in
// counter-phase while the front axle-centre angle delta_front follows
//   Case 1, straight line:  delta = 0                       (Table 2 samples t = 15 s)
//   Case 2, periodic steer: delta = 15 deg * sin(2 pi t / 16 s)
//                           (peaks +15 at t = 4, -15 at t = 12, +15 at t = 20)
//   Case 3, dynamic steer:  delta = A(t) * cos(pi (t - 5 s) / 3 s),
//                           A(t) = clamp(5 deg * (t - 2 s) / 3 s, 0, 30 deg)
//                           (peaks 5, -10, 15, -20, 25, -30 deg at t = 5, 8, ..., 20)
// The paper gives the profiles only as a figure and the sample points of
// Table 2; these closed forms pass through every Table 2 sample exactly and
// are smooth, which is what the figure shows.

#include <optional>
#include <span>
#include <string_view>

namespace rowpilot {

enum class PaperCase { straight = 1, periodic = 2, dynamic = 3 };

inline constexpr double kPaperBenchSpeedMps = 2.778;

[[nodiscard]] std::optional<PaperCase> parse_paper_case(std::string_view name) noexcept;  // "paper-case1" ...
[[nodiscard]] std::string_view to_string(PaperCase c) noexcept;

// delta_front (rad, left is +) at t seconds from the start of the profile.
[[nodiscard]] double paper_bench_delta_front_rad(PaperCase c, double t_s) noexcept;
// How long the profile runs: a little past the last Table 2 sample.
[[nodiscard]] double paper_bench_duration_s(PaperCase c) noexcept;

// A Table 2 sample point: time, commanded angle, and the printed wheel speeds
// (simulation and experiment, fl fr rl rr, m/s).
struct PaperTableRow {
  double t_s;
  double delta_deg;
  double sim_mps[4];
  double exp_mps[4];
};
[[nodiscard]] std::span<const PaperTableRow> paper_table2(PaperCase c) noexcept;

}  // namespace rowpilot
