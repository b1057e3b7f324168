// Vehicle profile loading: every field is required, finite and in range, and
// every error names the file and the field.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "rowpilot/core/error.hpp"
#include "test_profiles.hpp"

namespace rowpilot {
namespace {

using testing::AllOf;
using testing::HasSubstr;

std::string example_text() {
  std::ifstream in(test::source_path("examples/vehicles/paper_prototype.yaml"));
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The example without its optional `driving` section (the lines from
// "driving:" to the next blank line).
std::string without_driving(const std::string& text) {
  const auto at = text.find("\ndriving:\n");
  if (at == std::string::npos) return text;
  const auto end = text.find("\n\n", at + 1);
  return text.substr(0, at + 1) + (end == std::string::npos ? "" : text.substr(end + 2));
}

struct FieldLine {
  std::size_t line;
  std::string section, key, value;
};

// "  key: value   # comment" lines with the section they belong to.
std::vector<FieldLine> field_lines(const std::vector<std::string>& lines) {
  std::vector<FieldLine> out;
  std::string section;
  const std::regex section_re(R"(^([a-z_]+):\s*(#.*)?$)"), field_re(R"(^  ([a-z0-9_]+):\s*([^ #]+))");
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::smatch m;
    if (std::regex_search(lines[i], m, section_re))
      section = m[1];
    else if (std::regex_search(lines[i], m, field_re))
      out.push_back({i, section, m[1], m[2]});
  }
  return out;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream s(text);
  for (std::string l; std::getline(s, l);) lines.push_back(l);
  return lines;
}

std::string join(const std::vector<std::string>& lines) {
  std::string t;
  for (const auto& l : lines) t += l + "\n";
  return t;
}

std::string error_of(const std::string& yaml) {
  try {
    (void)parse_vehicle_profile(yaml, "vehicle.yaml");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    return e.what();
  }
  return "";
}

TEST(VehicleProfile, ExampleHoldsThePapersTable1) {
  const VehicleProfile p = test::paper_prototype();
  EXPECT_EQ(p.name, "paper_prototype");
  EXPECT_DOUBLE_EQ(p.geometry.wheelbase_m, 0.5);
  EXPECT_DOUBLE_EQ(p.geometry.track_m, 0.44);
  EXPECT_DOUBLE_EQ(p.geometry.wheel_radius_m, 0.065);
  EXPECT_DOUBLE_EQ(p.stepper.gear_ratio, 15.0);
  EXPECT_EQ(p.encoder.ppr, 600);
  EXPECT_DOUBLE_EQ(p.encoder.gear_ratio, 2.0);
  EXPECT_NEAR(p.steering.angle_max_rad, deg_to_rad(60.0), 1e-15);
}

TEST(VehicleProfile, EveryFieldIsRequired) {
  const auto lines = split_lines(example_text());
  const auto fields = field_lines(lines);
  ASSERT_GE(fields.size(), 30u);
  for (const FieldLine& f : fields) {
    // Optional sections (TheSimulatorsSectionsAreOptional, TheDrivingSectionSetsTheReversePolicy).
    if (f.section == "dynamics" || f.section == "gnss" || f.section == "driving" || f.section == "safety") continue;
    auto edited = lines;
    edited.erase(edited.begin() + static_cast<std::ptrdiff_t>(f.line));
    EXPECT_THAT(error_of(join(edited)), AllOf(HasSubstr("vehicle.yaml"), HasSubstr(f.section + "." + f.key + ": missing")));
  }
}

TEST(VehicleProfile, NanAndNegativeValuesAreRefusedByName) {
  const auto lines = split_lines(example_text());
  for (const FieldLine& f : field_lines(lines)) {
    for (const char* bad : {".nan", "-1", ".inf", "fast"}) {
      if (f.key == "angle_min_deg" && std::string(bad) == "-1") continue;                    // a legal minimum angle
      if ((f.key == "cog_x_m" || f.key == "cog_y_m") && std::string(bad) == "-1") continue;  // legal, then outside the wheels (below)
      auto edited = lines;
      edited[f.line] = "  " + f.key + ": " + bad;
      EXPECT_THAT(error_of(join(edited)), HasSubstr("vehicle.yaml: " + f.section + "." + f.key + ":")) << f.key << " = " << bad;
    }
  }
}

TEST(VehicleProfile, OutOfRangeUnknownAndMalformedAreRefused) {
  const std::string text = example_text();
  const auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  EXPECT_THAT(error_of(replace("angle_max_deg: 60", "angle_max_deg: 200")),
              HasSubstr("steering.angle_max_deg: 200 is outside [0.000000, 180.000000]"));
  EXPECT_THAT(error_of(replace("microsteps: 8", "microsteps: 2.5")), HasSubstr("stepper.microsteps: must be a whole number"));
  // The name goes into every trajectory file: Latin-1 bytes are refused, UTF-8 is kept.
  EXPECT_THAT(error_of(replace("name: paper_prototype", "name: prototype_\xe9")), HasSubstr("name: not UTF-8 text"));
  EXPECT_EQ(parse_vehicle_profile(replace("name: paper_prototype", "name: prototype_\xc3\xa9"), "p.yaml").name, "prototype_\xc3\xa9");
  EXPECT_THAT(error_of(replace("wheelbase_m: 0.5", "wheelbase_m: 0.5\n  wheelbase_mm: 500")),
              HasSubstr("geometry.wheelbase_mm: unknown field"));
  EXPECT_THAT(error_of(replace("encoder:", "encoders:")), HasSubstr("encoders: unknown section"));
  EXPECT_THAT(error_of(replace("track_m: 0.44", "track_m: [0.44]")), HasSubstr("geometry.track_m: must be a number"));
  EXPECT_THAT(error_of("geometry: {wheelbase_m: 0.5"), HasSubstr("not valid YAML"));
  EXPECT_THAT(error_of("- a\n- list\n"), HasSubstr("must be a mapping"));
  EXPECT_THAT(error_of(""), HasSubstr("must be a mapping"));
  // Per-wheel lists: four numbers, each checked as a single number would be and named by its index.
  const std::string offsets = "angle_max_deg: 60\n  home_offset_deg: ";
  EXPECT_THAT(error_of(replace("angle_max_deg: 60", offsets + "[1, 2, 3]")),
              HasSubstr("steering.home_offset_deg: must be a list of four numbers, fl, fr, rl, rr"));
  EXPECT_THAT(error_of(replace("angle_max_deg: 60", offsets + "[1, 2, 400, 4]")),
              HasSubstr("steering.home_offset_deg[2]: 400 is outside [-360.000000, 360.000000]"));
  EXPECT_THAT(error_of(replace("angle_max_deg: 60", offsets + "[1, .nan, 3, 4]")),
              HasSubstr("steering.home_offset_deg[1]: must be finite"));
  EXPECT_THAT(error_of(replace("angle_max_deg: 60", offsets + "[x, 2, 3, 4]")),
              HasSubstr("steering.home_offset_deg[0]: 'x' is not a number"));
  EXPECT_THAT(error_of(replace("angle_max_deg: 60", offsets + "[[1], 2, 3, 4]")),
              HasSubstr("steering.home_offset_deg[0]: must be a number"));
}

// The optional driving section: where the robot may reverse.
// Without one: lanes forwards, at most 3 m backwards at a time, a metre
// backwards costed as a second; the bundled profile writes the same out.
TEST(VehicleProfile, TheDrivingSectionSetsTheReversePolicy) {
  const std::string text = without_driving(example_text());
  ASSERT_EQ(text.find("driving:"), std::string::npos);
  const VehicleProfile none = parse_vehicle_profile(text, "vehicle.yaml");
  EXPECT_EQ(none.driving.reverse, ReverseUse::transitions);
  EXPECT_EQ(none.driving.reverse_limit_m(), 3.0);
  EXPECT_EQ(none.driving.reverse_cost_s_per_m, 1.0);
  EXPECT_EQ(none.driving.origin, "default");
  EXPECT_THAT(describe_with_origin(none.driving), HasSubstr("(the default: the profile has no driving section)"));
  const VehicleProfile bundled = parse_vehicle_profile(example_text(), "vehicle.yaml");
  EXPECT_EQ(bundled.driving.reverse, none.driving.reverse);
  EXPECT_EQ(bundled.driving.max_reverse_m, none.driving.max_reverse_m);
  EXPECT_EQ(bundled.driving.reverse_cost_s_per_m, none.driving.reverse_cost_s_per_m);
  EXPECT_EQ(bundled.driving.origin, "profile");
  const VehicleProfile any =
      parse_vehicle_profile(text + "\ndriving:\n  reverse: anywhere\n  reverse_cost_s_per_m: 0.25\n", "vehicle.yaml");
  EXPECT_FALSE(any.driving.reverse_limit_m());
  EXPECT_EQ(any.driving.reverse_cost_s_per_m, 0.25);
  for (const char* bad : {"-1", ".nan", "fast"}) {
    EXPECT_THAT(error_of(text + "\ndriving:\n  reverse_cost_s_per_m: " + bad + "\n"), HasSubstr("driving.reverse_cost_s_per_m: "));
  }
  const VehicleProfile some = parse_vehicle_profile(text + "\ndriving:\n  reverse: transitions\n  max_reverse_m: 2.5\n", "vehicle.yaml");
  EXPECT_EQ(some.driving.reverse, ReverseUse::transitions);
  EXPECT_EQ(some.driving.reverse_limit_m(), 2.5);
  EXPECT_TRUE(some.driving.lanes_forwards());
  EXPECT_EQ(describe(some.driving), "in transitions, at most 2.5 m at a time");
  const VehicleProfile never = parse_vehicle_profile(text + "\ndriving:\n  reverse: never\n", "vehicle.yaml");
  EXPECT_EQ(never.driving.reverse_limit_m(), 0.0);
  EXPECT_THAT(error_of(text + "\ndriving:\n  reverse: sometimes\n"),
              HasSubstr("driving.reverse: 'sometimes' is not anywhere, transitions or never"));
  EXPECT_THAT(error_of(text + "\ndriving:\n  reverse: transitions\n  max_reverse_m: -1\n"),
              HasSubstr("driving.max_reverse_m: -1 is outside"));
  EXPECT_THAT(error_of(text + "\ndriving:\n  backwards: no\n"), HasSubstr("driving.backwards: unknown field"));
  EXPECT_THAT(error_of(text + "\ndriving: fast\n"), HasSubstr("driving: must be a mapping"));
}

// The overrides a front end puts over the profile's policy, merged in one
// place for the CLI and Python: a stretch alone means transitions, the
// origin names what set it, and each refusal names the option as given.
TEST(VehicleProfile, ReverseOptionsOverTheProfilesPolicy) {
  const DrivingPolicy profile{ReverseUse::anywhere, 3.0, 0.5, "profile"};
  const DrivingPolicy kept = with_reverse_options(profile, std::nullopt, std::nullopt);
  EXPECT_EQ(kept.reverse, ReverseUse::anywhere);
  EXPECT_EQ(kept.origin, "profile");
  EXPECT_EQ(kept.reverse_cost_s_per_m, 0.5);
  const DrivingPolicy stretch = with_reverse_options(profile, std::nullopt, 1.5);
  EXPECT_EQ(stretch.reverse, ReverseUse::transitions);
  EXPECT_EQ(stretch.reverse_limit_m(), 1.5);
  EXPECT_EQ(stretch.origin, "--max-reverse-m");
  const DrivingPolicy never = with_reverse_options(profile, std::string("never"), std::nullopt);
  EXPECT_EQ(never.reverse_limit_m(), 0.0);
  EXPECT_EQ(never.origin, "--reverse");
  EXPECT_EQ(with_reverse_options(profile, std::string("transitions"), 2.0).origin, "--reverse, --max-reverse-m");
  const auto refused = [&](const std::optional<std::string>& use, std::optional<double> m, const ReverseOptionNames& names = {}) {
    try {
      (void)with_reverse_options(profile, use, m, names);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  EXPECT_EQ(refused(std::string("sideways"), std::nullopt), "--reverse: 'sideways' is not anywhere, transitions or never");
  EXPECT_EQ(refused(std::string("never"), 2.0), "--max-reverse-m goes with --reverse transitions");
  EXPECT_EQ(refused(std::nullopt, -1.0), "--max-reverse-m must be in [0, 1000] m");
  EXPECT_EQ(refused(std::string("anywhere"), 1.0, {"plan: reverse", "plan: max_reverse_m", "reverse='transitions'"}),
            "plan: max_reverse_m goes with reverse='transitions'");
}

// The simulator's sections: left out, the documented defaults (the example
// profile spells them out); given, checked field by field like the rest.
TEST(VehicleProfile, TheSimulatorsSectionsAreOptionalWithTheDocumentedDefaults) {
  std::string text = example_text();
  const VehicleProfile spelled = parse_vehicle_profile(text, "vehicle.yaml");
  text = text.substr(0, text.find("\n# Optional: how the robot meets the ground"));
  const VehicleProfile left_out = parse_vehicle_profile(text, "vehicle.yaml");
  EXPECT_EQ(left_out.dynamics.mass_kg, 45.0);
  EXPECT_EQ(left_out.dynamics.drive_force_max_n, 300.0);
  EXPECT_EQ(left_out.gnss.sigma_m, 0.012);
  EXPECT_EQ(left_out.gnss.fix_losses_per_hour, 0.0);
  for (const auto& [a, b] : {std::pair{spelled.dynamics.mass_kg, left_out.dynamics.mass_kg},
                             {spelled.dynamics.yaw_inertia_kgm2, left_out.dynamics.yaw_inertia_kgm2},
                             {spelled.dynamics.cornering_stiffness_per_rad, left_out.dynamics.cornering_stiffness_per_rad},
                             {spelled.dynamics.rolling_resistance, left_out.dynamics.rolling_resistance},
                             {spelled.gnss.tau_s, left_out.gnss.tau_s},
                             {spelled.gnss.heading_sigma_rad, left_out.gnss.heading_sigma_rad},
                             {spelled.gnss.float_sigma_m, left_out.gnss.float_sigma_m}}) {
    EXPECT_NEAR(a, b, 1e-15);
  }
  const VehicleProfile heavy =
      parse_vehicle_profile(text + "\ndynamics:\n  mass_kg: 120\ngnss:\n  fix_losses_per_hour: 6\n", "vehicle.yaml");
  EXPECT_EQ(heavy.dynamics.mass_kg, 120.0);
  EXPECT_EQ(heavy.dynamics.cog_height_m, 0.30);
  EXPECT_EQ(heavy.gnss.fix_losses_per_hour, 6.0);
  EXPECT_THAT(error_of(text + "\ndynamics:\n  mass_kg: 0\n"), HasSubstr("dynamics.mass_kg: 0 is outside"));
  EXPECT_THAT(error_of(text + "\ndynamics:\n  cog_x_m: 0.3\n"),
              HasSubstr("dynamics.cog_x_m/cog_y_m: the centre of gravity must lie inside"));
  EXPECT_THAT(error_of(text + "\ngnss:\n  tau_s: .nan\n"), HasSubstr("gnss.tau_s"));
  EXPECT_THAT(error_of(text + "\ngnss:\n  sigma: 1\n"), HasSubstr("gnss.sigma: unknown field"));
}

TEST(VehicleProfile, TheSafetySectionSetsTheObstacleMargin) {
  std::string text = example_text();
  text.erase(text.find("safety:"));
  EXPECT_EQ(parse_vehicle_profile(text, "vehicle.yaml").safety.obstacle_margin_m, 0.30);
  EXPECT_EQ(parse_vehicle_profile(text + "safety:\n  obstacle_margin_m: 0.5\n", "vehicle.yaml").safety.obstacle_margin_m, 0.5);
  EXPECT_THAT(error_of(text + "safety:\n  obstacle_margin_m: -0.1\n"), HasSubstr("safety.obstacle_margin_m: -0.1 is outside"));
  EXPECT_THAT(error_of(text + "safety:\n  margin: 1\n"), HasSubstr("safety.margin: unknown field"));
}

TEST(VehicleProfile, CrossFieldChecksNameTheFields) {
  const std::string text = example_text();
  const auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    return t.replace(t.find(from), from.size(), to);
  };
  EXPECT_THAT(error_of(replace("footprint_width_m: 0.6", "footprint_width_m: 0.3")), HasSubstr("geometry.footprint_width_m"));
  EXPECT_THAT(error_of(replace("footprint_length_m: 0.8", "footprint_length_m: 0.55")), HasSubstr("geometry.footprint_length_m"));
  EXPECT_THAT(error_of(replace("rate_max_deg_s: 90", "rate_max_deg_s: 500")),
              HasSubstr("steering.rate_max_deg_s: 500.00 deg/s needs more than stepper.max_step_rate_hz allows (120.00"));
  EXPECT_THAT(error_of(replace("crab_mps: 3.5", "crab_mps: 9")), HasSubstr("mode_speed_limits.crab_mps"));
  EXPECT_EQ(error_of(replace("angle_min_deg: -60", "angle_min_deg: -2")), "");  // asymmetric ranges are fine
  EXPECT_THAT(error_of(replace("angle_max_deg: 60", "angle_max_deg: 1").replace(text.find("angle_min_deg: -60"), 18, "angle_min_deg: -1 ")),
              HasSubstr("span"));
}

TEST(VehicleProfile, MissingFileNamesThePath) {
  try {
    (void)load_vehicle_profile("/nonexistent/robot.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/robot.yaml: cannot open"));
  }
}

}  // namespace
}  // namespace rowpilot
