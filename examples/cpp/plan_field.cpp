// Plans a field for a vehicle, smooths the plan and writes it: what
// `rowpilot plan` does, in a few calls.
//   plan_field FIELD VEHICLE.yaml OUT.json

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "rowpilot/core/error.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: plan_field FIELD VEHICLE.yaml OUT.json\n";
    return 2;
  }
  try {
    const rowpilot::VehicleProfile vehicle = rowpilot::load_vehicle_profile(argv[2]);
    const rowpilot::pipeline::PreparedField field = rowpilot::pipeline::prepare_field(argv[1], vehicle);
    rowpilot::pipeline::PlanJob job;
    job.plan.seed = 1;  // the same inputs and seed give the same plan
    const rowpilot::pipeline::FieldPlan result = rowpilot::pipeline::plan_field(field, job);
    // Written beside its name, then renamed: a reader never sees half a file.
    const std::string out = argv[3], tmp = out + ".tmp";
    std::ofstream(tmp) << rowpilot::planner::trajectory_to_json(result.plan.trajectory);
    if (std::rename(tmp.c_str(), out.c_str()) != 0) throw rowpilot::Error(rowpilot::ErrorKind::bad_input, out + ": cannot be written");
    std::cout << field.field.name << ": " << result.plan.route.size() << " of " << field.layout.lanes.size() << " lanes, "
              << result.plan.transitions.size() << " transitions, " << result.plan.trajectory.length_m() << " m, "
              << result.plan.trajectory.duration_s() << " s\n";
    return 0;
  } catch (const rowpilot::Error& e) {
    std::cerr << "plan_field: " << e.what() << "\n";
    return rowpilot::exit_code(e.kind());
  }
}
