#pragma once
// Trajectory files (docs/formats.md, "Trajectory"). JSON is the exchange
// format: {"format": "rowpilot-trajectory", "version": 1, "columns": [...],
// "samples": [[...], ...]} with one row per sample in the order of "columns".

#include <filesystem>
#include <string>

#include "rowpilot/planner/trajectory.hpp"

namespace rowpilot::planner {

[[nodiscard]] std::string trajectory_to_json(const Trajectory& trajectory);
// Throws rowpilot::Error (bad_input) naming `source` (the file) and what is wrong.
[[nodiscard]] Trajectory trajectory_from_json(const std::string& text, const std::string& source);
[[nodiscard]] Trajectory load_trajectory(const std::filesystem::path& path);

[[nodiscard]] std::string trajectory_to_csv(const Trajectory& trajectory);

}  // namespace rowpilot::planner
