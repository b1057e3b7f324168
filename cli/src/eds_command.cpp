// rowpilot eds: the four wheel setpoints (EDS) for one steering command or a
// sweep of steering angles, by the exact kinematics, the paper's mapping, or both.

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "output.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/vehicle_model/eds_evaluation.hpp"
#include "rowpilot/vehicle_model/firmware_units.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot::cli {
namespace {

struct EdsOptions {
  std::string vehicle_path;
  std::string mode_name;
  double speed_mps = 0.0;
  double steer_deg = 0.0;
  double rear_steer_deg = 0.0;
  double crab_deg = 0.0;
  double yaw_rate_radps = 0.0;
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  std::string model = "exact";
  std::string format = "table";
  std::string sweep;
  std::vector<double> current_deg;
  std::string out_path;

  CLI::Option* speed = nullptr;
  CLI::Option* steer = nullptr;
  CLI::Option* rear_steer = nullptr;
  CLI::Option* crab = nullptr;
  CLI::Option* yaw_rate = nullptr;
  CLI::Option* vx = nullptr;
  CLI::Option* vy = nullptr;
  CLI::Option* sweep_opt = nullptr;
};

struct Row {
  double swept_deg = 0.0;  // the --steer or --crab value of this row
  std::vector<EdsEvaluation> evaluations;
};

// How a mode treats each option. "swept" is required unless --sweep varies it.
enum class Use { refused, optional, required, swept };

struct ModeOptions {
  Use speed, steer, rear_steer, crab, yaw_rate, vx_vy;
};

ModeOptions options_for(SteeringMode mode) {
  using enum Use;
  switch (mode) {
    case SteeringMode::counter_phase:
      return {required, swept, optional, refused, refused, refused};
    case SteeringMode::general_4ws:
      return {required, swept, required, refused, refused, refused};
    case SteeringMode::front_ackermann:
      return {required, swept, refused, refused, refused, refused};
    case SteeringMode::crab:
      return {required, refused, refused, swept, refused, refused};
    case SteeringMode::pivot:
      return {refused, refused, refused, refused, required, refused};
    case SteeringMode::twist:
      return {refused, refused, refused, refused, optional, optional};
  }
  return {};
}

void check_finite(double x, const char* option) {
  if (!std::isfinite(x)) throw_bad_input(std::string(option) + ": must be a finite number");
}

void check_axle_angle(double angle_deg, const char* option) {
  check_finite(angle_deg, option);
  if (std::abs(angle_deg) >= 90.0) {
    throw_bad_input(std::string(option) + ": " + fixed(angle_deg, 3) +
                    " deg: axle-centre angles must lie strictly between -90 and 90 deg (use --mode crab for sideways travel)");
  }
}

std::vector<double> parse_sweep(const std::string& text) {
  std::vector<double> parts;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ':')) {
    try {
      std::size_t used = 0;
      parts.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw_bad_input("--sweep: '" + text + "' must be FROM:TO:STEP in degrees, e.g. 0:30:5");
    }
  }
  if (parts.size() != 3) throw_bad_input("--sweep: '" + text + "' must be FROM:TO:STEP in degrees, e.g. 0:30:5");
  const double from = parts[0], to = parts[1], step = parts[2];
  for (double x : parts) check_finite(x, "--sweep");
  if (step == 0.0 || (to - from) * step < 0.0) {
    throw_bad_input("--sweep: STEP must be non-zero and go from FROM towards TO");
  }
  const double count = std::floor((to - from) / step + 1e-9) + 1.0;
  if (count > 100000.0) throw_bad_input("--sweep: more than 100000 rows");
  std::vector<double> values;
  values.reserve(static_cast<std::size_t>(count));
  for (int k = 0; k < static_cast<int>(count); ++k) values.push_back(from + k * step);
  return values;
}

ModeCommand make_command(SteeringMode mode, const EdsOptions& o, double swept_deg) {
  const double rear_deg = o.rear_steer->count() > 0 ? o.rear_steer_deg : swept_deg;
  switch (mode) {
    case SteeringMode::counter_phase:
      if (o.rear_steer->count() > 0) return General4ws{o.speed_mps, deg_to_rad(swept_deg), deg_to_rad(rear_deg)};
      return CounterPhase{o.speed_mps, deg_to_rad(swept_deg)};
    case SteeringMode::general_4ws:
      return General4ws{o.speed_mps, deg_to_rad(swept_deg), deg_to_rad(rear_deg)};
    case SteeringMode::front_ackermann:
      return FrontAckermann{o.speed_mps, deg_to_rad(swept_deg)};
    case SteeringMode::crab:
      return Crab{o.speed_mps, deg_to_rad(swept_deg)};
    case SteeringMode::pivot:
      return Pivot{o.yaw_rate_radps};
    case SteeringMode::twist:
      return BodyTwist{{o.vx_mps, o.vy_mps, o.yaw_rate_radps}};
  }
  return BodyTwist{};
}

nlohmann::json wheels_json(const EdsEvaluation& e, const VehicleProfile& profile, const FirmwareUnits& units) {
  nlohmann::json wheels = nlohmann::json::object();
  for (Wheel w : kWheels) {
    const WheelState& s = e.wheels[index(w)];
    nlohmann::json j{{"angle_deg", rad_to_deg(s.angle_rad)},
                     {"speed_mps", s.speed_mps},
                     {"omega_radps", s.speed_mps / profile.geometry.wheel_radius_m},
                     {"steps", units.angle_to_steps(s.angle_rad)},
                     {"counts_per_tick", units.quantized_counts_per_tick(s.speed_mps)}};
    if (e.slip_vs_exact_pct) j["slip_vs_exact_pct"] = (*e.slip_vs_exact_pct)[index(w)];
    wheels[wheel_name(w)] = j;
  }
  return wheels;
}

std::string render_json(const std::vector<Row>& rows, SteeringMode mode, bool sweep, const char* swept_key,
                        const std::vector<ModeCommand>& commands, const VehicleProfile& profile, const FirmwareUnits& units) {
  std::string out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (const EdsEvaluation& e : rows[i].evaluations) {
      nlohmann::json j{{"model", to_string(e.model)},
                       {"mode", std::string(to_string(mode))},
                       {"vehicle", profile.name},
                       {"command", describe(mode, commands[i])}};
      if (sweep) j[swept_key] = rows[i].swept_deg;
      j["feasible"] = !e.error.has_value();
      if (e.error) {
        j["error"] = *e.error;
      } else {
        j["twist"] = {{"vx_mps", e.twist.vx_mps}, {"vy_mps", e.twist.vy_mps}, {"omega_radps", e.twist.omega_radps}};
        if (e.model == EdsModel::exact) j["speed_scale"] = e.speed_scale;
        j["fk_residual_rms_mps"] = e.fk_residual_rms_mps;
        j["wheels"] = wheels_json(e, profile, units);
      }
      out += j.dump() + "\n";
    }
  }
  return out;
}

std::string render_single_table(const Row& row, const ModeCommand& command, SteeringMode mode, const VehicleProfile& profile,
                                const std::string& vehicle_path, const FirmwareUnits& units) {
  std::string out = "vehicle  " + profile.name + " (" + vehicle_path + ")\n";
  out += "command  " + describe(mode, command) + "\n";
  for (const EdsEvaluation& e : row.evaluations) {
    out += "\n";
    out += e.model == EdsModel::exact ? "exact rigid-body kinematics (v_i = v + omega x r_i)\n" : "paper's mapping, eq. (1)-(4) verbatim\n";
    if (e.error) {
      out += "  infeasible: " + *e.error + "\n";
      continue;
    }
    out += std::string(e.model == EdsModel::exact ? "  twist  " : "  least-squares twist  ") + "vx " + fixed(e.twist.vx_mps, 4) +
           " m/s, vy " + fixed(e.twist.vy_mps, 4) + " m/s, omega " + fixed(e.twist.omega_radps, 4) + " rad/s";
    if (const auto c = icr(e.twist)) out += "; ICR at (" + fixed(c->x, 3) + ", " + fixed(c->y, 3) + ") m";
    out += "\n";
    if (e.speed_scale < 1.0) {
      out += "  desaturated: the fastest wheel is held to drive.max_speed_mps = " + fixed(profile.drive.max_speed_mps, 3) +
             " m/s, twist scaled by " + fixed(e.speed_scale, 4) + "\n";
    }
    if (e.model == EdsModel::paper) {
      out += "  rigid-body residual of these setpoints: " + fixed(e.fk_residual_rms_mps, 4) + " m/s rms (0 = no scrub)\n";
    }
    out += "  wheel  angle_deg  speed_mps  omega_radps   steps  counts_per_tick";
    if (e.slip_vs_exact_pct) out += "  slip_vs_exact_%";
    out += "\n";
    for (Wheel w : kWheels) {
      const WheelState& s = e.wheels[index(w)];
      out += "  " + std::string(wheel_name(w)) + "   " + pad(fixed(rad_to_deg(s.angle_rad), 3), 10) + pad(fixed(s.speed_mps, 4), 11) +
             pad(fixed(s.speed_mps / profile.geometry.wheel_radius_m, 3), 13) + pad(std::to_string(units.angle_to_steps(s.angle_rad)), 8) +
             pad(fixed(units.quantized_counts_per_tick(s.speed_mps), 3), 17);
      if (e.slip_vs_exact_pct) out += pad(fixed((*e.slip_vs_exact_pct)[index(w)], 2), 17);
      out += "\n";
    }
  }
  return out;
}

std::string render_sweep_tables(const std::vector<Row>& rows, SteeringMode mode, const char* swept_key, const EdsOptions& o,
                                const VehicleProfile& profile) {
  std::string out = "vehicle " + profile.name + " (" + o.vehicle_path + "), mode " + std::string(to_string(mode));
  if (o.speed->count() > 0) out += ", speed " + fixed(o.speed_mps, 3) + " m/s at the body origin";
  if (o.rear_steer->count() > 0) out += ", delta_rear " + fixed(o.rear_steer_deg, 3) + " deg";
  out += "\nangles in deg (left is +), rim speeds in m/s\n";
  const std::size_t n_models = rows.empty() ? 0 : rows.front().evaluations.size();
  for (std::size_t m = 0; m < n_models; ++m) {
    const EdsModel model = rows.front().evaluations[m].model;
    out += "\n" + std::string(model == EdsModel::exact ? "exact rigid-body kinematics" : "paper's mapping, eq. (1)-(4)") + "\n";
    out += pad(swept_key, 10);
    for (const char* h : {"fl_deg", "fr_deg", "rl_deg", "rr_deg", "fl_mps", "fr_mps", "rl_mps", "rr_mps"}) out += pad(h, 9);
    out += model == EdsModel::exact ? "    scale" : "  resid_mps";
    out += "\n";
    for (const Row& row : rows) {
      const EdsEvaluation& e = row.evaluations[m];
      out += pad(fixed(row.swept_deg, 2), 10);
      if (e.error) {
        out += "  infeasible: " + *e.error + "\n";
        continue;
      }
      for (const WheelState& s : e.wheels) out += pad(fixed(rad_to_deg(s.angle_rad), 3), 9);
      for (const WheelState& s : e.wheels) out += pad(fixed(s.speed_mps, 4), 9);
      out += model == EdsModel::exact ? pad(fixed(e.speed_scale, 4), 9) : pad(fixed(e.fk_residual_rms_mps, 4), 11);
      out += "\n";
    }
    if (model == EdsModel::paper) {
      out += "\nslip the paper's mapping implies: (paper - exact) / exact rim speed, %\n";
      out += pad(swept_key, 10);
      for (const char* h : {"fl_%", "fr_%", "rl_%", "rr_%"}) out += pad(h, 9);
      out += "\n";
      for (const Row& row : rows) {
        const EdsEvaluation& e = row.evaluations[m];
        if (!e.slip_vs_exact_pct) continue;
        out += pad(fixed(row.swept_deg, 2), 10);
        for (double s : *e.slip_vs_exact_pct) out += pad(fixed(s, 2), 9);
        out += "\n";
      }
    }
  }
  return out;
}

// Every option the mode needs is required, and every other one is refused:
// a silently ignored --crab would make the printed table lie.
void check_options(const EdsOptions& o, const ModeOptions& takes) {
  const bool sweep = o.sweep_opt->count() > 0;
  const auto check_use = [&](Use use, const CLI::Option* opt, const char* name) {
    const bool given = opt->count() > 0;
    if (use == Use::refused && given) throw_bad_input(std::string(name) + ": does not apply to --mode " + o.mode_name);
    if ((use == Use::required || (use == Use::swept && !sweep)) && !given) {
      throw_bad_input(std::string(name) + ": required by --mode " + o.mode_name);
    }
    if (use == Use::swept && sweep && given) throw_bad_input(std::string(name) + ": --sweep already sets it");
  };
  check_use(takes.speed, o.speed, "--speed");
  check_use(takes.steer, o.steer, "--steer");
  check_use(takes.rear_steer, o.rear_steer, "--rear-steer");
  check_use(takes.crab, o.crab, "--crab");
  check_use(takes.yaw_rate, o.yaw_rate, "--yaw-rate");
  check_use(takes.vx_vy, o.vx, "--vx");
  check_use(takes.vx_vy, o.vy, "--vy");

  for (auto [value, name] : {std::pair{o.speed_mps, "--speed"},
                             {o.crab_deg, "--crab"},
                             {o.yaw_rate_radps, "--yaw-rate"},
                             {o.vx_mps, "--vx"},
                             {o.vy_mps, "--vy"}}) {
    check_finite(value, name);
  }
  if (o.steer->count() > 0) check_axle_angle(o.steer_deg, "--steer");
  if (o.rear_steer->count() > 0) check_axle_angle(o.rear_steer_deg, "--rear-steer");
}

WheelAngles current_angles(const EdsOptions& o) {
  WheelAngles current{};
  if (o.current_deg.empty()) return current;
  if (o.current_deg.size() != 4) throw_bad_input("--current: give four angles in degrees, fl,fr,rl,rr");
  for (std::size_t i = 0; i < 4; ++i) {
    check_finite(o.current_deg[i], "--current");
    current[i] = deg_to_rad(o.current_deg[i]);
  }
  return current;
}

std::vector<EdsModel> models_of(const EdsOptions& o, SteeringMode mode) {
  std::vector<EdsModel> models;
  if (o.model == "exact" || o.model == "both") models.push_back(EdsModel::exact);
  if (o.model == "paper" || o.model == "both") {
    if (!paper_command(make_command(mode, o, 0.0))) {
      throw_bad_input("--model " + o.model + ": the paper's mapping (eq. 1-4) covers --mode counter-phase and general only");
    }
    models.push_back(EdsModel::paper);
  }
  return models;
}

int run_eds(const EdsOptions& o) {
  const VehicleProfile profile = load_vehicle_profile(o.vehicle_path);
  const SteeringMode mode = value_named(kSteeringModes, o.mode_name, "--mode");
  const ModeOptions takes = options_for(mode);
  check_options(o, takes);
  const WheelAngles current = current_angles(o);

  const bool sweep = o.sweep_opt->count() > 0;
  const bool sweeps_crab = takes.crab == Use::swept;
  if (sweep && takes.steer != Use::swept && !sweeps_crab) throw_bad_input("--sweep: --mode " + o.mode_name + " has no angle to sweep");
  const char* swept_key = sweeps_crab ? "crab_deg" : "steer_deg";
  std::vector<double> swept = sweep ? parse_sweep(o.sweep) : std::vector<double>{sweeps_crab ? o.crab_deg : o.steer_deg};
  if (sweep && !sweeps_crab) {
    for (double d : swept) check_axle_angle(d, "--sweep");
  }
  const std::vector<EdsModel> models = models_of(o, mode);

  std::vector<Row> rows;
  std::vector<ModeCommand> commands;
  for (double value : swept) {
    const ModeCommand command = make_command(mode, o, value);
    Row row{value, {}};
    for (EdsModel m : models) {
      row.evaluations.push_back(m == EdsModel::exact ? evaluate_exact(command, profile, current) : evaluate_paper(command, profile));
    }
    rows.push_back(std::move(row));
    commands.push_back(command);
  }

  const FirmwareUnits units(profile);
  std::string text;
  if (o.format == "json") {
    text = render_json(rows, mode, sweep, swept_key, commands, profile, units);
  } else if (sweep) {
    text = render_sweep_tables(rows, mode, swept_key, o, profile);
  } else {
    text = render_single_table(rows.front(), commands.front(), mode, profile, o.vehicle_path, units);
  }
  emit(o.out_path, text);
  for (const Row& row : rows) {
    for (const EdsEvaluation& e : row.evaluations) {
      if (e.error) throw Error(ErrorKind::infeasible, std::string(to_string(e.model)) + " model: " + *e.error);
    }
  }
  return 0;
}

}  // namespace

Run add_eds_command(CLI::App& app) {
  auto o = std::make_shared<EdsOptions>();
  CLI::App* cmd =
      app.add_subcommand("eds", "Wheel setpoints (steering angle, speed, firmware units) of the electronic differential for one command");
  cmd->footer(
      "Speeds are of the body origin (the geometric centre); negative drives in reverse.\n"
      "--steer is the front axle-centre angle delta_front of the paper (left is +). counter-phase\n"
      "uses delta_rear = delta_front unless --rear-steer is given (the paper's sign: + is counter-phase).\n"
      "--sweep varies --steer (or --crab in crab mode) and prints one row per angle.\n"
      "Exit codes: 0 ok, 2 bad input, 3 a command the steering range cannot realise.\n\n"
      "Examples:\n"
      "  rowpilot eds --vehicle examples/vehicles/paper_prototype.yaml --mode counter-phase --speed 2.778 --steer 15\n"
      "  rowpilot eds --vehicle examples/vehicles/paper_prototype.yaml --mode counter-phase --speed 2.778 \\\n"
      "      --sweep 5:30:5 --model both");
  cmd->add_option("--vehicle", o->vehicle_path, "Vehicle profile (YAML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--mode", o->mode_name, "Steering mode: " + described(kSteeringModes))
      ->required()
      ->check(CLI::IsMember(choices(kSteeringModes)));
  o->speed = cmd->add_option("--speed", o->speed_mps, "Body-origin speed, m/s (counter-phase, general, ackermann, crab)");
  o->steer = cmd->add_option("--steer", o->steer_deg, "Front axle-centre angle delta_front, deg");
  o->rear_steer = cmd->add_option("--rear-steer", o->rear_steer_deg, "Rear axle-centre angle delta_rear, deg (paper sign)");
  o->crab = cmd->add_option("--crab", o->crab_deg, "Crab: direction of travel relative to the heading, deg");
  o->yaw_rate = cmd->add_option("--yaw-rate", o->yaw_rate_radps, "Yaw rate, rad/s (pivot, twist; CCW is +)");
  o->vx = cmd->add_option("--vx", o->vx_mps, "Twist: forward velocity, m/s");
  o->vy = cmd->add_option("--vy", o->vy_mps, "Twist: lateral velocity, m/s (left is +)");
  cmd->add_option("--model", o->model, "exact rigid-body kinematics, the paper's eq. (1)-(4), or both")
      ->check(CLI::IsMember({"exact", "paper", "both"}))
      ->capture_default_str();
  cmd->add_option("--format", o->format, "Output format; json prints one object per line")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();
  o->sweep_opt = cmd->add_option("--sweep", o->sweep, "FROM:TO:STEP in degrees: one row per steering angle");
  cmd->add_option("--current", o->current_deg, "Present wheel angles fl,fr,rl,rr in deg (default 0): flips prefer the nearer")
      ->delimiter(',')
      ->expected(4);
  cmd->add_option("--out", o->out_path, "Write to this file (atomically) instead of stdout");
  return [o] { return run_eds(*o); };
}

}  // namespace rowpilot::cli
