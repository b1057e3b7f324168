#include "rowpilot/vehicle_model/paper_profiles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace rowpilot {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Table 2 of the paper, verbatim.
constexpr PaperTableRow kCase1[] = {
    {15, 0, {2.778, 2.778, 2.778, 2.778}, {2.775, 2.775, 2.773, 2.774}},
};
constexpr PaperTableRow kCase2[] = {
    {4, 15, {2.768, 2.797, 2.763, 2.804}, {2.758, 2.797, 2.756, 2.797}},
    {12, -15, {2.797, 2.768, 2.804, 2.763}, {2.791, 2.777, 2.797, 2.767}},
    {20, 15, {2.768, 2.797, 2.763, 2.804}, {2.765, 2.799, 2.766, 2.805}},
};
constexpr PaperTableRow kCase3[] = {
    {5, 5, {2.777, 2.778, 2.777, 2.779}, {2.782, 2.772, 2.769, 2.770}},
    {8, -10, {2.783, 2.775, 2.785, 2.773}, {2.784, 2.771, 2.783, 2.778}},
    {11, 15, {2.756, 2.828, 2.747, 2.846}, {2.757, 2.827, 2.739, 2.845}},
    {14, -20, {2.887, 2.739, 2.920, 2.723}, {2.879, 2.736, 2.927, 2.711}},
    {17, 25, {2.739, 2.886, 2.723, 2.919}, {2.734, 2.881, 2.722, 2.914}},
    {20, -30, {2.988, 2.715, 3.033, 2.691}, {2.984, 2.723, 3.026, 2.688}},
};

}  // namespace

std::optional<PaperCase> parse_paper_case(std::string_view name) noexcept {
  if (name == "paper-case1") return PaperCase::straight;
  if (name == "paper-case2") return PaperCase::periodic;
  if (name == "paper-case3") return PaperCase::dynamic;
  return std::nullopt;
}

std::string_view to_string(PaperCase c) noexcept {
  switch (c) {
    case PaperCase::straight:
      return "paper-case1";
    case PaperCase::periodic:
      return "paper-case2";
    case PaperCase::dynamic:
      return "paper-case3";
  }
  return "?";
}

double paper_bench_delta_front_rad(PaperCase c, double t_s) noexcept {
  switch (c) {
    case PaperCase::straight:
      return 0.0;
    case PaperCase::periodic:
      return 15.0 * kDeg * std::sin(2.0 * std::numbers::pi * t_s / 16.0);
    case PaperCase::dynamic: {
      const double amplitude_deg = std::clamp(5.0 * (t_s - 2.0) / 3.0, 0.0, 30.0);
      return amplitude_deg * kDeg * std::cos(std::numbers::pi * (t_s - 5.0) / 3.0);
    }
  }
  return 0.0;
}

double paper_bench_duration_s(PaperCase c) noexcept {
  switch (c) {
    case PaperCase::straight:
      return 16.0;
    case PaperCase::periodic:
      return 21.0;
    case PaperCase::dynamic:
      return 21.0;
  }
  return 0.0;
}

std::span<const PaperTableRow> paper_table2(PaperCase c) noexcept {
  switch (c) {
    case PaperCase::straight:
      return kCase1;
    case PaperCase::periodic:
      return kCase2;
    case PaperCase::dynamic:
      return kCase3;
  }
  return {};
}

}  // namespace rowpilot
