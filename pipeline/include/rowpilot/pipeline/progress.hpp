#pragma once
// The progress of a field while it is streamed (docs/formats.md, "Progress
// file"): which lanes of the plan's field have been driven to their end,
// the lane being driven and how far along, and the robot's last pose. The
// stream rewrites it whole (core/atomic_file.hpp) whenever a lane is done
// and every second, so a stop of any kind (an E-stop, a lost link, a battery
// swap, a killed process) leaves the last complete record; `rowpilot plan
// --resume` and `stream --resume` read it to plan the rest of the field.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/planner/trajectory.hpp"

namespace rowpilot::pipeline {

struct FieldProgress {
  // Whose: the vehicle's and the field's names, and the ids of the lanes of
  // the layout the plan was made on (planner::Trajectory::field, lanes).
  std::string vehicle;
  std::string field;
  std::vector<std::string> lanes;
  std::vector<std::size_t> done;       // lanes driven to their end (indices into `lanes`), in the order driven
  std::optional<std::size_t> current;  // the lane being driven when it was written, if one was
  double current_m = 0.0;              // how far along it the robot was, m
  Pose2 pose{};                        // the robot's last pose (odometry, reset by external poses)
  Pose2 end{};                         // where the plan ends (the rest of the field ends there too)
  double stream_time_s = 0.0;
  bool finished = false;  // the plan was driven to its end

  // The lanes not done, in index order.
  [[nodiscard]] std::vector<std::size_t> lanes_left() const;
};

// The progress of a plan not yet driven. Throws rowpilot::Error (bad_input)
// for a plan without its field's lane list (one `rowpilot plan` did not
// write), naming `source`.
[[nodiscard]] FieldProgress progress_of(const planner::Trajectory& plan, const std::string& source);

[[nodiscard]] std::string progress_to_json(const FieldProgress& progress);
// Throws rowpilot::Error (bad_input) naming `source` and the field for text
// that is not a progress file of this version.
[[nodiscard]] FieldProgress progress_from_json(const std::string& text, const std::string& source);
[[nodiscard]] FieldProgress load_progress(const std::filesystem::path& path);
// Replaces the file atomically.
void write_progress(const std::filesystem::path& path, const FieldProgress& progress);

// Throws rowpilot::Error (bad_input) naming `source` unless the progress
// belongs to the field and vehicle a plan or layout is of: the same
// vehicle name, field name and lane ids.
void check_progress_belongs(const FieldProgress& progress, const std::string& vehicle, const std::string& field,
                            const std::vector<std::string>& lanes, const std::string& source);

// The job that plans what is left of `field` after `progress`: the lanes not
// done, from the progress's pose (unless the job sets a start) to the
// plan's end (unless it sets an end). Throws rowpilot::Error (bad_input,
// naming `source`) unless the progress belongs to the field's layout and
// vehicle, and when every lane is done.
[[nodiscard]] PlanJob rest_of_field(const PreparedField& field, const FieldProgress& progress, PlanJob job, const std::string& source);

}  // namespace rowpilot::pipeline
