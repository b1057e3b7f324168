// The rowpilot executable end to end: exit codes, messages, JSON shape.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace {

using testing::HasSubstr;

struct Invocation {
  int exit_code;
  std::string out;  // stdout and stderr together
};

const std::string kVehicle = std::string(ROWPILOT_SOURCE_DIR) + "/examples/vehicles/paper_prototype.yaml";

Invocation rowpilot(const std::string& args) {
  const std::string command = std::string(ROWPILOT_BIN) + " " + args + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe)) out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

Invocation eds(const std::string& args) { return rowpilot("eds --vehicle " + kVehicle + " " + args); }

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::stringstream s(text);
  for (std::string line; std::getline(s, line);) out.push_back(nlohmann::json::parse(line));
  return out;
}

TEST(Cli, VersionAndHelpExitZero) {
  EXPECT_THAT(rowpilot("--version").out, HasSubstr("rowpilot 0.1.0"));
  EXPECT_EQ(rowpilot("--version").exit_code, 0);
  const Invocation help = rowpilot("eds --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_THAT(help.out, HasSubstr("--sweep"));
  EXPECT_EQ(rowpilot("vehicle check --help").exit_code, 0);
  EXPECT_EQ(rowpilot("").exit_code, 2);  // a subcommand is required
  EXPECT_EQ(rowpilot("fly").exit_code, 2);
}

TEST(Cli, EdsJsonHasTheDocumentedShape) {
  const Invocation r = eds("--mode counter-phase --speed 2.778 --steer 15 --format json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto lines = json_lines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  const auto& j = lines[0];
  EXPECT_EQ(j["model"], "exact");
  EXPECT_EQ(j["mode"], "counter-phase");
  for (const char* w : {"fl", "fr", "rl", "rr"}) {
    for (const char* k : {"angle_deg", "speed_mps", "omega_radps", "steps", "counts_per_tick"}) {
      EXPECT_TRUE(j["wheels"][w].contains(k)) << w << "." << k;
    }
  }
  EXPECT_NEAR(j["wheels"]["fl"]["angle_deg"].get<double>(), 19.32, 0.01);
  EXPECT_NEAR(j["wheels"]["fr"]["speed_mps"].get<double>() / j["wheels"]["fr"]["omega_radps"].get<double>(), 0.065, 1e-12);
}

TEST(Cli, SweepPrintsOneObjectPerAngleAndModel) {
  const Invocation r = eds("--mode counter-phase --speed 2.778 --sweep 5:30:5 --model both --format json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto lines = json_lines(r.out);
  ASSERT_EQ(lines.size(), 12u);
  EXPECT_EQ(lines[0]["model"], "exact");
  EXPECT_EQ(lines[1]["model"], "paper");
  EXPECT_DOUBLE_EQ(lines[10]["steer_deg"].get<double>(), 30.0);
  EXPECT_NEAR(lines[3]["wheels"]["fl"]["speed_mps"].get<double>(), 2.7835, 0.0001);  // paper at 10 deg
  const Invocation table = eds("--mode counter-phase --speed 2.778 --sweep 5:30:5 --model both");
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_THAT(table.out, HasSubstr("slip the paper's mapping implies"));
}

TEST(Cli, BadInputExitsTwoAndNamesTheProblem) {
  EXPECT_EQ(eds("--mode counter-phase --speed nan --steer 15").exit_code, 2);
  EXPECT_THAT(eds("--mode counter-phase --speed nan --steer 15").out, HasSubstr("--speed: must be a finite number"));
  EXPECT_THAT(eds("--mode counter-phase --speed 1").out, HasSubstr("--steer: required by --mode counter-phase"));
  EXPECT_THAT(eds("--mode crab --speed 1 --crab 10 --steer 3").out, HasSubstr("--steer: does not apply to --mode crab"));
  EXPECT_THAT(eds("--mode counter-phase --speed 1 --steer 95").out, HasSubstr("strictly between -90 and 90"));
  EXPECT_THAT(eds("--mode counter-phase --speed 1 --sweep 0:30").out, HasSubstr("FROM:TO:STEP"));
  EXPECT_THAT(eds("--mode pivot --yaw-rate 1 --model paper").out, HasSubstr("counter-phase and general only"));
  EXPECT_EQ(eds("--mode sideways --speed 1").exit_code, 2);

  const auto dir = std::filesystem::temp_directory_path() / "rowpilot_cli_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "broken.yaml") << "name: x\ngeometry:\n  wheelbase_m: -0.5\n";
  const Invocation broken = rowpilot("eds --vehicle " + (dir / "broken.yaml").string() + " --mode pivot --yaw-rate 1");
  EXPECT_EQ(broken.exit_code, 2);
  EXPECT_THAT(broken.out, HasSubstr("broken.yaml: geometry.wheelbase_m: -0.5 is outside"));
  EXPECT_EQ(rowpilot("vehicle check --vehicle " + (dir / "broken.yaml").string()).exit_code, 2);
}

TEST(Cli, InfeasibleCommandExitsThree) {
  const Invocation r = eds("--mode crab --speed 1 --crab 80");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.out, HasSubstr("must point at 80.0 deg"));
}

TEST(Cli, OutWritesTheFileAtomically) {
  const auto path = std::filesystem::temp_directory_path() / "rowpilot_cli_out.json";
  std::filesystem::remove(path);
  const Invocation r = eds("--mode pivot --yaw-rate 0.5 --format json --out " + path.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(r.out.empty());
  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["mode"], "pivot");
  // An infeasible sweep still writes every row and then exits 3.
  const Invocation sweep = eds("--mode crab --speed 1 --sweep 50:70:10 --format json --out " + path.string());
  EXPECT_EQ(sweep.exit_code, 3);
  std::ifstream again(path);
  std::string text((std::istreambuf_iterator<char>(again)), {});
  EXPECT_EQ(json_lines(text).size(), 3u);
}

TEST(Cli, VehicleCheckPrintsDerivedCapabilities) {
  const Invocation r = rowpilot("vehicle check --vehicle " + kVehicle);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("min radius 0.364 m"));
  EXPECT_THAT(r.out, HasSubstr("4800 counts per wheel turn"));
}

}  // namespace
