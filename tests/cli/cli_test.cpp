// The rowpilot executable end to end: exit codes, messages, JSON shape.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include "rowpilot/tracker/controller.hpp"

#include <chrono>
#include <cstdlib>

#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/inputs/pose_auth.hpp"
#include "rowpilot/link/protocol/messages.hpp"
#include "rowpilot/link/serial_port.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/pipeline/progress.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace {

using testing::HasSubstr;

struct Invocation {
  int exit_code;
  std::string out;  // stdout and stderr together
};

const std::string kVehicle = std::string(ROWPILOT_SOURCE_DIR) + "/examples/vehicles/paper_prototype.yaml";
const std::string kExampleField = std::string(ROWPILOT_SOURCE_DIR) + "/examples/fields/example_local.geojson";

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
  EXPECT_THAT(r.out,
              HasSubstr("reverse: in transitions, at most 3.0 m at a time, 1.00 s per metre reversed (the profile's driving section); "
                        "lanes forwards"));
  // The same profile with other driving sections, and without one.
  std::string text;
  {
    std::ifstream in(kVehicle);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto at = text.find("\ndriving:\n");
  ASSERT_NE(at, std::string::npos);
  const std::string without = text.substr(0, at + 1) + text.substr(text.find("\n\n", at + 1) + 2);
  const auto profile = std::filesystem::temp_directory_path() / ("rowpilot_driving_" + std::to_string(::getpid()) + ".yaml");
  const auto check_with = [&](const std::string& driving) {
    std::ofstream(profile) << without << driving;
    return rowpilot("vehicle check --vehicle " + profile.string());
  };
  const Invocation none = check_with("");
  EXPECT_EQ(none.exit_code, 0) << none.out;
  EXPECT_THAT(none.out, HasSubstr("at most 3.0 m at a time, 1.00 s per metre reversed (the default: the profile has no driving section)"));
  const Invocation f = check_with("\ndriving:\n  reverse: transitions\n  max_reverse_m: 2\n");
  EXPECT_EQ(f.exit_code, 0) << f.out;
  EXPECT_THAT(
      f.out,
      HasSubstr("in transitions, at most 2.0 m at a time, 1.00 s per metre reversed (the profile's driving section); lanes forwards"));
  const Invocation any = check_with("\ndriving:\n  reverse: anywhere\n");
  EXPECT_THAT(any.out, HasSubstr("reverse: anywhere, 1.00 s per metre reversed (the profile's driving section); lanes either way"));
  const Invocation bad = check_with("\ndriving:\n  reverse_cost_s_per_m: -2\n");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.out, HasSubstr("driving.reverse_cost_s_per_m: -2 is outside"));
  std::filesystem::remove(profile);
}

const std::string kFields = std::string(ROWPILOT_SOURCE_DIR) + "/examples/fields/";

TEST(CliMap, InfoOnEveryRealFieldAndTheVineyardLanes) {
  for (const char* f : {"jojos_vineyard.geojson", "jojo_agrids.geojson", "fields2cover_test.json", "fields2cover_test.kml",
                        "ee_field_103.wkt", "example_de_nrw.json", "TASKDATA.XML"}) {
    const Invocation r = rowpilot("map info " + kFields + f);
    EXPECT_EQ(r.exit_code, 0) << f << "\n" << r.out;
  }
  // The role options go before the subcommand; a malformed map is bad input.
  EXPECT_EQ(rowpilot("--role-attribute kind --role-map Parcel=boundary map info " + kFields + "fields2cover_test.kml").exit_code, 0);
  const Invocation bad_map = rowpilot("--role-map Parcel map info " + kFields + "fields2cover_test.kml");
  EXPECT_EQ(bad_map.exit_code, 2);
  EXPECT_THAT(bad_map.out, HasSubstr("'Parcel' is not VALUE=ROLE"));
  // A boundary without rows has no lane for any vehicle: exit 3, saying how to get rows.
  const Invocation bare = rowpilot("map info " + kFields + "fields2cover_test.json --vehicle " + kVehicle);
  EXPECT_EQ(bare.exit_code, 3) << bare.out;
  EXPECT_THAT(bare.out, HasSubstr("map generate --boundary"));
  const Invocation v = rowpilot("map info " + kFields + "jojos_vineyard.geojson --vehicle " + kVehicle + " --format json");
  ASSERT_EQ(v.exit_code, 0) << v.out;
  const auto j = nlohmann::json::parse(v.out);
  EXPECT_EQ(j["rows"], 92);
  EXPECT_GE(j["lanes"].size(), 93u);
  EXPECT_TRUE(j["boundary_derived"].get<bool>());
}

TEST(CliMap, GenerateRenderAndFill) {
  const auto dir = std::filesystem::temp_directory_path() / "rowpilot_cli_map";
  std::filesystem::create_directories(dir);
  const std::string field = (dir / "gen.geojson").string();
  const Invocation g =
      rowpilot("map generate --rows 6 --spacing 2.5 --length 30 --curvature 0.01 --obstacles 2 --seed 7 --wgs84 51.5,-0.9 --out " + field);
  ASSERT_EQ(g.exit_code, 0) << g.out;
  const Invocation again = rowpilot(
      "map generate --rows 6 --spacing 2.5 --length 30 --curvature 0.01 --obstacles 2 --seed 7 --wgs84 51.5,-0.9 --out " + field + ".2");
  ASSERT_EQ(again.exit_code, 0);
  std::ifstream a(field), b(field + ".2");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}), std::string(std::istreambuf_iterator<char>(b), {}));
  for (const char* ext : {".svg", ".png"}) {
    const std::string out = (dir / (std::string("gen") + ext)).string();
    const Invocation r = rowpilot("map render " + field + " --vehicle " + kVehicle + " --out " + out);
    EXPECT_EQ(r.exit_code, 0) << r.out;
    EXPECT_GT(std::filesystem::file_size(out), 1000u);
  }
  const Invocation fill = rowpilot("map generate --boundary " + kFields + "TASKDATA.XML --guidance blt --spacing 3 --headland 5 --out " +
                                   (dir / "iso.geojson").string());
  EXPECT_EQ(fill.exit_code, 0) << fill.out;
  const Invocation none =
      rowpilot("map generate --boundary " + kFields + "TASKDATA.XML --guidance nosuch --spacing 3 --out " + (dir / "x.geojson").string());
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_THAT(none.out, HasSubstr("it has: "));
}

TEST(CliMap, BadFieldsExitTwoAndNameTheFile) {
  const auto dir = std::filesystem::temp_directory_path() / "rowpilot_cli_map";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bad.geojson")
      << R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"role":"row"},"geometry":{"type":"Point","coordinates":[0,0]}}]})";
  const Invocation r = rowpilot("map info " + (dir / "bad.geojson").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.out, HasSubstr("bad.geojson: feature 0 (row): a row must be a LineString"));
  EXPECT_EQ(rowpilot("map info /nonexistent.geojson").exit_code, 2);
  EXPECT_EQ(rowpilot("map render " + kFields + "TASKDATA.XML --out " + (dir / "x.jpg").string()).exit_code, 2);
  EXPECT_EQ(rowpilot("map generate --rows 0 --out " + (dir / "x.geojson").string()).exit_code, 2);
  const Invocation o = rowpilot("map from-octomap " + kVehicle + " --vehicle " + kVehicle + " --out " + (dir / "o.geojson").string());
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_THAT(o.out, HasSubstr("not an OctoMap file"));
}

TEST(CliMap, FromOctomapWritesAFieldThatNamesIt) {
  const auto dir = std::filesystem::temp_directory_path() / "rowpilot_cli_map";
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "building.geojson").string();
  const Invocation r = rowpilot("map from-octomap " + kFields + "geb079.bt --vehicle " + kVehicle + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("blocked above the 0.25 m clearance"));
  const Invocation info = rowpilot("map info " + out + " --format json");
  ASSERT_EQ(info.exit_code, 0) << info.out;
}

TEST(CliEmulate, AnswersConfigOverItsPseudoTerminal) {
  namespace lp = rowpilot::link::protocol;
  const auto link = std::filesystem::temp_directory_path() / "rowpilot_cli_emulate_link";
  std::filesystem::remove(link);
  const std::string cmd =
      std::string(ROWPILOT_BIN) + " emulate --pty --vehicle " + kVehicle + " --link " + link.string() + " --duration 8 > /dev/null 2>&1 &";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (int i = 0; i < 100 && !std::filesystem::exists(link); ++i) ::usleep(50'000);
  ASSERT_TRUE(std::filesystem::exists(link));
  rowpilot::link::SerialPort port = rowpilot::link::SerialPort::open(link.string());
  const lp::Config config = rowpilot::link::to_wire_config(rowpilot::load_vehicle_profile(kVehicle), 250);
  std::uint8_t w[lp::kMaxEncoded];
  const std::size_t n = lp::encode(lp::to_frame(config, 77), w, sizeof w);
  port.write(w, n);
  lp::Decoder d;
  bool acked = false, telemetry = false;
  std::uint8_t buf[256];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!(acked && telemetry) && std::chrono::steady_clock::now() < deadline) {
    const std::size_t r = port.read(buf, sizeof buf, 100);
    for (std::size_t i = 0; i < r; ++i) {
      if (d.feed(buf[i]) != lp::DecodeStatus::frame) continue;
      lp::Ack a;
      if (lp::parse(d.frame(), a) && a.seq == 77) acked = true;
      telemetry = telemetry || d.frame().type == lp::FrameType::telemetry;
    }
  }
  EXPECT_TRUE(acked);
  EXPECT_TRUE(telemetry);
}

// `rowpilot emulate` in the background on a symlinked pty; waits until it is up.
std::filesystem::path start_emulator(const std::string& name, double duration_s, const std::string& extra = "") {
  const auto link = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  std::filesystem::remove(link);
  const std::string cmd = std::string(ROWPILOT_BIN) + " emulate --pty --vehicle " + kVehicle + " --link " + link.string() + " --duration " +
                          std::to_string(duration_s) + " " + extra + " > /dev/null 2>&1 &";
  if (std::system(cmd.c_str()) != 0) return {};
  for (int i = 0; i < 100 && !std::filesystem::exists(link); ++i) ::usleep(50'000);
  return link;
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

TEST(CliStream, StreamsABenchProfileToTheEmulatorLosingNothing) {
  const auto port = start_emulator("rowpilot_cli_stream", 10);
  ASSERT_TRUE(std::filesystem::exists(port));
  const auto log = std::filesystem::temp_directory_path() / ("rowpilot_stream_" + std::to_string(::getpid()) + ".csv");
  const Invocation r = rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle +
                                " --profile paper-case2 --duration 1.5 --quiet --log " + log.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("end of plan"));
  EXPECT_THAT(r.out, HasSubstr("nothing lost"));
  EXPECT_THAT(r.out, HasSubstr("STOP sent"));
  const std::string csv = read_text(log);
  EXPECT_EQ(csv.rfind("host_time_s,direction,type,seq", 0), 0u);
  EXPECT_EQ(count(csv, ",tx,SETPOINT,"), 76u);  // 0 .. 1.5 s at 50 Hz
  EXPECT_GE(count(csv, ",rx,TELEMETRY,"), 70u);
  EXPECT_EQ(count(csv, ",tx,STOP,"), 1u);
  std::filesystem::remove(log);
}

// The board's emergency stop pressed mid-stream: stream sends STOP, says so
// and exits 4; the firmware's TELEMETRY carries the latched fault.
TEST(CliStream, AnEStopEndsTheStreamWithExitFour) {
  const auto port = start_emulator("rowpilot_cli_stream_estop", 8, "--estop-at 1.5");
  ASSERT_TRUE(std::filesystem::exists(port));
  const Invocation r =
      rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle + " --profile paper-case2 --duration 5 --quiet");
  EXPECT_EQ(r.exit_code, 4) << r.out;
  EXPECT_THAT(r.out, HasSubstr("emergency stop"));
  EXPECT_THAT(r.out, HasSubstr("E-stop"));  // the faults at the end
  EXPECT_THAT(r.out, HasSubstr("STOP sent"));
}

// An emulated board that homes its steering at power-up: stream waits for
// it (the log says so), then streams without a refused setpoint.
TEST(CliStream, WaitsForTheSteeringToHome) {
  const auto port = start_emulator("rowpilot_cli_stream_home", 8, "--home-switches 300,150,500,0");
  ASSERT_TRUE(std::filesystem::exists(port));
  const auto log = std::filesystem::temp_directory_path() / ("rowpilot_home_" + std::to_string(::getpid()) + ".csv");
  const Invocation r = rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle +
                                " --profile paper-case1 --duration 0.5 --quiet --log " + log.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("nothing lost"));
  const std::string csv = read_text(log);
  EXPECT_THAT(csv, HasSubstr("homing its steering"));
  EXPECT_THAT(csv, HasSubstr("steering homed"));
  EXPECT_EQ(count(csv, ",rx,NACK,"), 0u);
  std::filesystem::remove(log);
}

TEST(CliEmulate, RefusesNegativeHomeSwitches) {
  const Invocation r = rowpilot("emulate --pty --vehicle " + kVehicle + " --home-switches 0,0,-5,0 --duration 1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("--home-switches: axis 2"));
}

TEST(CliStream, ALostPortIsExitFourAndTheLogIsKept) {
  const auto port = start_emulator("rowpilot_cli_stream_lost", 1.5);
  ASSERT_TRUE(std::filesystem::exists(port));
  const auto log = std::filesystem::temp_directory_path() / ("rowpilot_lost_" + std::to_string(::getpid()) + ".csv");
  const Invocation r = rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle +
                                " --profile paper-case1 --quiet --reconnect-timeout-ms 300 --log " + log.string());
  EXPECT_EQ(r.exit_code, 4) << r.out;
  EXPECT_THAT(r.out, HasSubstr("link lost"));
  EXPECT_THAT(r.out, HasSubstr(port.string()));
  const std::string csv = read_text(log);
  EXPECT_GT(count(csv, ",tx,SETPOINT,"), 10u);
  EXPECT_THAT(csv, HasSubstr("link lost"));
  std::filesystem::remove(log);
}

TEST(CliStream, BadRequestsAreExitTwoAndAMissingPortIsExitFour) {
  const std::string base = "stream --vehicle " + kVehicle + " ";
  EXPECT_EQ(rowpilot(base + "--port /dev/null").exit_code, 2);  // neither --plan nor --profile
  EXPECT_EQ(rowpilot(base + "--port /dev/null --plan a.json --profile paper-case1").exit_code, 2);
  const Invocation unknown = rowpilot(base + "--port /dev/null --profile paper-case9");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.out, HasSubstr("paper-case9"));
  const Invocation missing = rowpilot(base + "--port /dev/rowpilot-none --profile paper-case1 --quiet");
  EXPECT_EQ(missing.exit_code, 4);
  EXPECT_THAT(missing.out, HasSubstr("/dev/rowpilot-none"));
  const auto bad = std::filesystem::temp_directory_path() / "rowpilot_bad_plan.json";
  std::ofstream(bad) << "{\"format\": \"rowpilot-trajectory\", \"version\": 1, \"columns\": 3}";
  const Invocation malformed = rowpilot(base + "--port /dev/null --plan " + bad.string());
  EXPECT_EQ(malformed.exit_code, 2);
  EXPECT_THAT(malformed.out, HasSubstr(bad.string()));
  EXPECT_THAT(malformed.out, HasSubstr("columns"));
}

// A short plan: 1 s straight at 0.5 m/s, a counter-phase arc, then a crab shift.
rowpilot::planner::Trajectory short_plan(double arc_curvature) {
  rowpilot::planner::Trajectory t;
  t.vehicle = "paper_prototype";
  double s = 0.0, x = 0.0, y = 0.0, heading = 0.0;
  for (int i = 0; i <= 60; ++i) {
    rowpilot::planner::TrajectorySample p;
    p.t_s = 0.05 * i;
    p.s_m = s;
    p.x_m = x;
    p.y_m = y;
    p.heading_rad = heading;
    p.speed_mps = 0.5;
    p.lane_id = 0;
    if (i >= 20 && i < 40) {
      p.curvature_1pm = arc_curvature;
      p.yaw_rate_radps = 0.5 * arc_curvature;
      p.kind = rowpilot::planner::SegmentKind::transition;
    } else if (i >= 40) {
      p.mode = rowpilot::SteeringMode::crab;
      p.crab_rad = 0.5;
      p.lane_id = 1;
    }
    t.samples.push_back(p);
    s += 0.025;
    heading = rowpilot::wrap_to_pi(heading + 0.025 * p.curvature_1pm);
    x += 0.025 * std::cos(heading + p.crab_rad);
    y += 0.025 * std::sin(heading + p.crab_rad);
  }
  return t;
}

TEST(CliStream, ReplaysAPlanFileThroughTheExactKinematics) {
  const auto port = start_emulator("rowpilot_cli_stream_plan", 10);
  ASSERT_TRUE(std::filesystem::exists(port));
  const auto plan = std::filesystem::temp_directory_path() / ("rowpilot_plan_" + std::to_string(::getpid()) + ".json");
  std::ofstream(plan) << rowpilot::planner::trajectory_to_json(short_plan(1.0));
  const auto log = std::filesystem::temp_directory_path() / ("rowpilot_plan_" + std::to_string(::getpid()) + ".csv");
  const Invocation r =
      rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle + " --plan " + plan.string() + " --quiet --log " + log.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("nothing lost"));
  const std::string csv = read_text(log);
  EXPECT_EQ(count(csv, ",tx,SETPOINT,"), 151u);  // 3 s of plan at 50 Hz
  // Crab rows: wire mode 1 and all four wheels at +0.5 rad (28.648 deg).
  EXPECT_THAT(csv, HasSubstr(",1,1910,1910,1910,1910,"));
  std::filesystem::remove(plan);
  std::filesystem::remove(log);
}

// The same plan followed by the tracker on the emulated firmware's odometry
// (one segment: the plan never stops, so the switch to crab is driven through;
// tests/pipeline/live_tracking_test.cpp drives real plans in simulated time).
TEST(CliStream, FollowsAPlanClosedLoopOnTheFirmwaresOdometry) {
  const auto port = start_emulator("rowpilot_cli_stream_closed", 12);
  ASSERT_TRUE(std::filesystem::exists(port));
  const auto plan = std::filesystem::temp_directory_path() / ("rowpilot_closed_" + std::to_string(::getpid()) + ".json");
  std::ofstream(plan) << rowpilot::planner::trajectory_to_json(short_plan(1.0));
  const auto svg = std::filesystem::temp_directory_path() / ("rowpilot_closed_" + std::to_string(::getpid()) + ".svg");
  const Invocation r = rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle + " --plan " + plan.string() +
                                " --closed-loop --quiet --svg " + svg.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(read_text(svg), HasSubstr("<svg"));
  std::filesystem::remove(svg);
  EXPECT_EQ(rowpilot("stream --port /dev/null --vehicle " + kVehicle + " --plan " + plan.string() + " --svg x.svg").exit_code, 2);
  EXPECT_THAT(r.out, HasSubstr("end of plan"));
  EXPECT_THAT(r.out, HasSubstr("closed loop: 1 of 1 segments"));
  EXPECT_THAT(r.out, testing::ContainsRegex("cross-track RMS [0-4]\\.[0-9] cm"));
  EXPECT_EQ(rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle + " --profile paper-case1 --closed-loop").exit_code, 2);
  // Unauthenticated poses from off this machine only when asked for.
  const Invocation open =
      rowpilot("stream --port /dev/null --vehicle " + kVehicle + " --plan " + plan.string() + " --closed-loop --pose-udp 0.0.0.0:5601");
  EXPECT_EQ(open.exit_code, 2) << open.out;
  EXPECT_THAT(open.out, HasSubstr("--pose-bind-nonlocal"));
  EXPECT_EQ(rowpilot("stream --port /dev/null --vehicle " + kVehicle + " --profile paper-case1 --pose-bind-nonlocal").exit_code, 2);
  std::filesystem::remove(plan);
}

// Sends UDP datagrams to 127.0.0.1:port every 10 ms from a thread until
// stopped: what `make(seconds since start, unix time in us)` returns.
class PoseSender {
 public:
  using Make = std::function<std::vector<std::string>(double, std::uint64_t)>;
  PoseSender(int port, Make make) : thread_([this, port, make = std::move(make)] { run(port, make); }) {}
  ~PoseSender() { stop(); }
  void stop() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run(int port, const Make& make) {
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    const auto start = std::chrono::steady_clock::now();
    while (!done_) {
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      for (const std::string& d : make(t, rowpilot::inputs::unix_time_us())) {
        ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::close(fd);
  }
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// Poses at the plan's start for 1 s, then 2 m away (a spoofed datagram or a
// receiver gone wrong): rejected as jumps, and ten in a row end the run with
// STOP and exit 4, saying why.
TEST(CliStream, PosesThatKeepJumpingEndTheRunWithExitFour) {
  const auto port = start_emulator("rowpilot_cli_stream_jump", 12);
  ASSERT_TRUE(std::filesystem::exists(port));
  const auto plan = std::filesystem::temp_directory_path() / ("rowpilot_jump_" + std::to_string(::getpid()) + ".json");
  const rowpilot::planner::Trajectory trajectory = short_plan(1.0);
  std::ofstream(plan) << rowpilot::planner::trajectory_to_json(trajectory);
  const int udp_port = 40000 + static_cast<int>(::getpid() % 10000);
  const auto& s0 = trajectory.samples.front();
  PoseSender sender(udp_port, [&](double t, std::uint64_t) {
    return std::vector<std::string>{std::to_string(s0.x_m + (t < 1.0 ? 0.0 : 2.0)) + " " + std::to_string(s0.y_m) + " " +
                                    std::to_string(s0.heading_rad)};
  });
  const Invocation r = rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle + " --plan " + plan.string() +
                                " --closed-loop --quiet --pose-udp " + std::to_string(udp_port));
  sender.stop();
  EXPECT_EQ(r.exit_code, 4) << r.out;
  EXPECT_THAT(r.out, HasSubstr("stream: stopped by the closed loop"));
  EXPECT_THAT(r.out, HasSubstr("10 pose(s) rejected as jumps"));
  EXPECT_THAT(r.out, HasSubstr("closed loop stopped before the plan's end: 10 external poses in a row disagree with the odometry"));
  EXPECT_THAT(r.out, HasSubstr("STOP sent"));
  std::filesystem::remove(plan);
}

// Poses authenticated with a key may come from the network (bound on every
// address without --pose-bind-nonlocal): sealed ones are used, forged and
// replayed ones counted and never used. A key file others may read is refused.
TEST(CliStream, AuthenticatedPosesFromTheNetwork) {
  const auto port = start_emulator("rowpilot_cli_stream_auth", 12);
  ASSERT_TRUE(std::filesystem::exists(port));
  const std::string tag = std::to_string(::getpid());
  const auto plan = std::filesystem::temp_directory_path() / ("rowpilot_auth_" + tag + ".json");
  const rowpilot::planner::Trajectory trajectory = short_plan(1.0);
  std::ofstream(plan) << rowpilot::planner::trajectory_to_json(trajectory);
  const auto key_path = std::filesystem::temp_directory_path() / ("rowpilot_auth_" + tag + ".key");
  std::ofstream(key_path) << "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n";
  std::filesystem::permissions(key_path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  const rowpilot::inputs::InputKey key = rowpilot::inputs::load_input_key(key_path.string());
  rowpilot::inputs::InputKey wrong = key;
  wrong.bytes[5] ^= 0x40;
  const int udp_port = 30000 + static_cast<int>(::getpid() % 10000);

  // The sender: the plan's start pose, a forged copy and a replay, every 10 ms.
  const auto& s0 = trajectory.samples.front();
  const std::string pose = std::to_string(s0.x_m) + " " + std::to_string(s0.y_m) + " " + std::to_string(s0.heading_rad);
  PoseSender sender(udp_port, [&](double, std::uint64_t now) {
    const std::string good = rowpilot::inputs::seal_pose_datagram(key, now, pose);
    return std::vector<std::string>{good, rowpilot::inputs::seal_pose_datagram(wrong, now + 1, pose), good};
  });
  const Invocation r =
      rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle + " --plan " + plan.string() +
               " --closed-loop --quiet --duration 1 --pose-udp 0.0.0.0:" + std::to_string(udp_port) + " --pose-key " + key_path.string());
  sender.stop();
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, testing::ContainsRegex("external poses: [1-9][0-9]* used of [1-9][0-9]* received"));
  EXPECT_THAT(r.out, testing::ContainsRegex("authentication: [1-9][0-9]* forged, [1-9][0-9]* replayed, 0 outside the clock window"));
  EXPECT_THAT(r.out, testing::Not(HasSubstr("warning")));

  std::filesystem::permissions(key_path, std::filesystem::perms::group_read, std::filesystem::perm_options::add);
  const Invocation open = rowpilot("stream --port /dev/null --vehicle " + kVehicle + " --plan " + plan.string() +
                                   " --closed-loop --pose-udp " + std::to_string(udp_port) + " --pose-key " + key_path.string());
  EXPECT_EQ(open.exit_code, 2) << open.out;
  EXPECT_THAT(open.out, HasSubstr(key_path.string() + ": the key file may be read or written by users other than its owner"));
  EXPECT_EQ(rowpilot("stream --port /dev/null --vehicle " + kVehicle + " --plan " + plan.string() + " --closed-loop --pose-key " +
                     key_path.string())
                .exit_code,
            2);
  std::filesystem::remove(plan);
  std::filesystem::remove(key_path);
}

// Obstacles over UDP while streaming closed loop: a wall across the plan's
// second half stops the robot before it (printed as it happens and counted
// in the summary) until its lifetime ends; one outside the plan's area and
// a datagram that is not reports are refused and counted. Unauthenticated
// obstacles from off this machine are refused unless asked for.
TEST(CliStream, AnObstacleReportedOverUdpStopsTheRobotUntilItGoes) {
  const auto port = start_emulator("rowpilot_cli_stream_obstacle", 14);
  ASSERT_TRUE(std::filesystem::exists(port));
  const std::string tag = std::to_string(::getpid());
  const auto plan = std::filesystem::temp_directory_path() / ("rowpilot_obstacle_" + tag + ".json");
  std::ofstream(plan) << rowpilot::planner::trajectory_to_json(short_plan(1.0));
  const int udp_port = 20000 + static_cast<int>(::getpid() % 10000);
  bool sent = false;
  PoseSender sender(udp_port, [&](double t, std::uint64_t) {
    if (sent || t < 0.3) return std::vector<std::string>{};
    sent = true;
    return std::vector<std::string>{"polygon wall 0.9 -3 3 -3 3 3 0.9 3 life=2", "disc far 500 0 1", "box 1 2 3"};
  });
  const auto log = std::filesystem::temp_directory_path() / ("rowpilot_obstacle_" + tag + ".csv");
  const Invocation r = rowpilot("stream --port " + port.string() + " --vehicle " + kVehicle + " --plan " + plan.string() +
                                " --closed-loop --duration 10 --log " + log.string() + " --obstacle-udp " + std::to_string(udp_port));
  sender.stop();
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("obstacles from UDP 127.0.0.1:" + std::to_string(udp_port)));
  EXPECT_THAT(r.out, HasSubstr("obstacle 'wall' ahead: stopping"));
  EXPECT_THAT(r.out, HasSubstr("refused: obstacle 'far' lies outside the field's boundary"));
  EXPECT_THAT(r.out, HasSubstr("obstacle 'wall': its lifetime ended"));
  EXPECT_THAT(r.out, HasSubstr("obstacles: 1 report(s) applied, 1 refused, of 3 datagram(s) (1 rejected, the last not reports: line 1: "
                               "'box' is not disc, polygon or clear); 1 stop(s) for one ahead (0 inside the braking distance)"));
  EXPECT_THAT(read_text(log), HasSubstr("obstacle 'wall' ahead: stopping"));
  std::filesystem::remove(log);

  const std::string base = "stream --port /dev/null --vehicle " + kVehicle + " --plan " + plan.string();
  const Invocation open = rowpilot(base + " --closed-loop --obstacle-udp 0.0.0.0:" + std::to_string(udp_port));
  EXPECT_EQ(open.exit_code, 2) << open.out;
  EXPECT_THAT(open.out, HasSubstr("--obstacle-udp: 0.0.0.0 is not a loopback address: any machine that can reach it could steer the "
                                  "robot with unauthenticated obstacles; authenticate them with --obstacle-key FILE, or give "
                                  "--obstacle-bind-nonlocal to bind it anyway"));
  EXPECT_EQ(rowpilot(base + " --obstacle-udp " + std::to_string(udp_port)).exit_code, 2);  // not closed loop
  const Invocation field = rowpilot(base + " --closed-loop --obstacle-udp " + std::to_string(udp_port) + " --field /nonexistent.geojson");
  EXPECT_EQ(field.exit_code, 2) << field.out;
  EXPECT_THAT(field.out, HasSubstr("/nonexistent.geojson"));
  std::filesystem::remove(plan);
}

// A stream killed while it records its progress leaves a whole progress
// file; plan --resume plans only the lanes it has not done, from where the
// robot was; a progress file of another vehicle or field is exit 2 naming it.
TEST(CliStream, AKilledStreamLeavesItsProgressAndPlanResumePlansTheRest) {
  const auto port = start_emulator("rowpilot_cli_stream_progress", 20);
  ASSERT_TRUE(std::filesystem::exists(port));
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_progress_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string plan = (dir / "plan.json").string(), progress = (dir / "run.progress").string();
  ASSERT_EQ(rowpilot("plan --field " + kExampleField + " --vehicle " + kVehicle + " --quiet --out " + plan).exit_code, 0);
  const std::string kill = "timeout -s KILL 6 " + std::string(ROWPILOT_BIN) + " stream --port " + port.string() + " --vehicle " + kVehicle +
                           " --plan " + plan + " --closed-loop --quiet --progress " + progress + " > /dev/null 2>&1";
  EXPECT_NE(std::system(kill.c_str()), 0);                                                  // killed
  const rowpilot::pipeline::FieldProgress p = rowpilot::pipeline::load_progress(progress);  // whole, whenever it was killed
  EXPECT_FALSE(p.finished);
  EXPECT_GT(p.stream_time_s, 1.0);
  EXPECT_EQ(p.lanes.size(), 3u);

  // Two lanes done: the rest is the third, from the pose it was at.
  rowpilot::pipeline::FieldProgress two = p;
  two.done = {0, 1};
  rowpilot::pipeline::write_progress(progress, two);
  const std::string rest = (dir / "rest.json").string();
  const Invocation r = rowpilot("plan --field " + kExampleField + " --vehicle " + kVehicle + " --resume " + progress + " --out " + rest);
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("resuming: 2 of 3 lanes done, planning the other 1"));
  const rowpilot::planner::Trajectory t = rowpilot::planner::load_trajectory(rest);
  for (const auto& s : t.samples) {
    if (s.kind == rowpilot::planner::SegmentKind::lane) {
      EXPECT_EQ(s.lane_id, 2);
    }
  }
  EXPECT_NEAR(t.samples.front().x_m, p.pose.x_m, 1e-9);

  rowpilot::pipeline::FieldProgress other = p;
  other.vehicle = "big_robot";
  rowpilot::pipeline::write_progress(progress, other);
  const Invocation wrong =
      rowpilot("plan --field " + kExampleField + " --vehicle " + kVehicle + " --resume " + progress + " --out " + rest);
  EXPECT_EQ(wrong.exit_code, 2) << wrong.out;
  EXPECT_THAT(wrong.out, HasSubstr(progress + ": the progress file is of vehicle 'big_robot', not 'paper_prototype'"));
  rowpilot::pipeline::FieldProgress all = p;
  all.done = {2, 0, 1};
  rowpilot::pipeline::write_progress(progress, all);
  const Invocation none = rowpilot("plan --field " + kExampleField + " --vehicle " + kVehicle + " --resume " + progress + " --out " + rest);
  EXPECT_EQ(none.exit_code, 2) << none.out;
  EXPECT_THAT(none.out, HasSubstr("every lane of the field is done"));
  const Invocation no_field =
      rowpilot("stream --port /dev/null --vehicle " + kVehicle + " --plan " + plan + " --closed-loop --resume " + progress);
  EXPECT_EQ(no_field.exit_code, 2);
  EXPECT_THAT(no_field.out, HasSubstr("--resume plans the rest of the field: give it with --field FILE"));
  std::filesystem::remove_all(dir);
}

TEST(CliStream, APlanBeyondTheSteeringRangeIsExitThreeNamingTheSample) {
  const auto plan = std::filesystem::temp_directory_path() / ("rowpilot_tight_" + std::to_string(::getpid()) + ".json");
  std::ofstream(plan) << rowpilot::planner::trajectory_to_json(short_plan(8.0));  // r = 0.125 m: no counter-phase reaches it
  const Invocation r = rowpilot("stream --port /dev/null --vehicle " + kVehicle + " --plan " + plan.string());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_THAT(r.out, HasSubstr(plan.string() + ": sample 20"));
  std::filesystem::remove(plan);
}

}  // namespace

namespace {

TEST(CliPlan, PlansTheExampleFieldAndWritesEveryOutput) {
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_plan_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "plan.json").string();
  const Invocation r =
      rowpilot("plan --field " + kExampleField + " --vehicle " + kVehicle + " --out " + out + " --csv " + (dir / "plan.csv").string() +
               " --geojson " + (dir / "plan.geojson").string() + " --svg " + (dir / "plan.svg").string() + " --explain --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("transition 1: start -> lane-"));
  EXPECT_THAT(r.out, HasSubstr("best free candidate"));
  EXPECT_THAT(r.out, HasSubstr("plan: 3 of 3 lanes"));
  const rowpilot::planner::Trajectory t = rowpilot::planner::load_trajectory(out);
  EXPECT_GT(t.samples.size(), 100u);
  EXPECT_EQ(t.vehicle, "paper_prototype");
  const nlohmann::json gj = nlohmann::json::parse(read_text(dir / "plan.geojson"));
  EXPECT_EQ(gj["type"], "FeatureCollection");
  EXPECT_EQ(gj["frame"], "local_enu");
  EXPECT_GT(gj["features"].size(), 3u);
  EXPECT_THAT(read_text(dir / "plan.svg"), HasSubstr("<svg"));
  EXPECT_EQ(read_text(dir / "plan.csv").rfind("t_s,s_m,x_m", 0), 0u);
  std::filesystem::remove_all(dir);
}

TEST(CliPlan, ExplainSaysWhereTheVineyardsAnchorsDecided) {
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_plan_anchors_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string field = std::string(ROWPILOT_SOURCE_DIR) + "/examples/fields/jojo_agrids.geojson";
  const Invocation r = rowpilot("plan --field " + field + " --vehicle " + kVehicle + " --out " + (dir / "p.json").string() +
                                " --explain --quiet --no-smooth");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // Candidates refused at a row end name the anchor and its row, and the
  // transition says the anchors decided its choice.
  EXPECT_THAT(r.out, testing::ContainsRegex("with anchor (post|wire) of row '[a-z0-9-]+' \\('[0-9a-f-]+anchor_"));
  EXPECT_THAT(r.out, testing::ContainsRegex("the anchors decided it: [0-9]+ candidates? would touch an anchor post or wire"));
  std::filesystem::remove_all(dir);
}

TEST(CliPlan, AWgs84FieldGivesWgs84GeoJson) {
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_plan_wgs_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string field = std::string(ROWPILOT_SOURCE_DIR) + "/examples/fields/jojos_vineyard.geojson";
  const Invocation r = rowpilot("plan --field " + field + " --vehicle " + kVehicle + " --out " + (dir / "p.json").string() + " --geojson " +
                                (dir / "p.geojson").string() + " --quiet --no-smooth");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("94 of 94 lanes"));
  const nlohmann::json gj = nlohmann::json::parse(read_text(dir / "p.geojson"));
  EXPECT_EQ(gj["frame"], "wgs84");
  const auto& c = gj["features"][0]["geometry"]["coordinates"][0];
  EXPECT_NEAR(c[0].get<double>(), -0.977, 0.01);  // lon, near Jojo's vineyard
  EXPECT_NEAR(c[1].get<double>(), 51.597, 0.01);
  std::filesystem::remove_all(dir);
}

// As the README runs them: crab shifts between lanes driven in opposite
// directions enter the next lane in reverse, so crab goes with --reverse
// anywhere, and without it says so.
TEST(CliPlan, EveryHeadlandModeOfTheReadmePlansTheExampleField) {
  const std::string plan = "plan --field " + kExampleField + " --vehicle " + kVehicle + " --start 5,5,0 --out /tmp/rowpilot_modes_" +
                           std::to_string(::getpid()) + ".json --quiet --no-smooth --headland-mode ";
  for (const std::string mode : {"auto", "uturn", "crab --reverse anywhere", "pivot"}) {
    const Invocation r = rowpilot(plan + mode);
    EXPECT_EQ(r.exit_code, 0) << mode << ": " << r.out;
    EXPECT_THAT(r.out, HasSubstr("plan: 3 of 3 lanes")) << mode;
  }
  const Invocation forwards = rowpilot(plan + "crab");
  EXPECT_EQ(forwards.exit_code, 3) << forwards.out;
  EXPECT_THAT(forwards.out, HasSubstr("which the reverse policy does not allow: --reverse anywhere"));
  std::filesystem::remove("/tmp/rowpilot_modes_" + std::to_string(::getpid()) + ".json");
}

// --reverse and --max-reverse-m over the profile's policy: the summary says
// how much was driven backwards and what was allowed; --explain counts what
// the policy ruled out; contradictions are exit 2.
TEST(CliPlan, TheReversePolicyFromTheCommandLine) {
  const std::string out = "/tmp/rowpilot_reverse_" + std::to_string(::getpid()) + ".json";
  const std::string base = "plan --field " + kExampleField + " --vehicle " + kVehicle + " --out " + out + " --quiet --no-smooth ";
  const Invocation never = rowpilot(base + "--reverse never --explain");
  EXPECT_EQ(never.exit_code, 0) << never.out;
  EXPECT_THAT(never.out, HasSubstr("reversing: 0.0 m in lanes, 0.0 m in transitions, longest stretch 0.0 m"));
  EXPECT_THAT(never.out, HasSubstr("allowed never"));
  EXPECT_THAT(never.out, testing::ContainsRegex("the reverse policy ruled out [0-9]+ candidate"));
  const Invocation three = rowpilot(base + "--max-reverse-m 3");
  EXPECT_EQ(three.exit_code, 0) << three.out;
  EXPECT_THAT(three.out, testing::ContainsRegex("reversing: 0\\.0 m in lanes, [0-9.]+ m in transitions, longest stretch [0-3]\\.[0-9] m"));
  EXPECT_THAT(three.out, HasSubstr("allowed in transitions, at most 3.0 m at a time"));
  EXPECT_THAT(three.out, HasSubstr("(--max-reverse-m)"));
  const Invocation any = rowpilot(base + "--reverse anywhere");
  EXPECT_EQ(any.exit_code, 0) << any.out;
  EXPECT_THAT(any.out, HasSubstr("allowed anywhere, 1.00 s per metre reversed (--reverse)"));
  EXPECT_THAT(rowpilot(base).out,
              HasSubstr("allowed in transitions, at most 3.0 m at a time, 1.00 s per metre reversed (the profile's driving section)"));
  EXPECT_EQ(rowpilot(base + "--reverse sometimes").exit_code, 2);
  EXPECT_EQ(rowpilot(base + "--max-reverse-m -1").exit_code, 2);
  const Invocation both = rowpilot(base + "--reverse never --max-reverse-m 2");
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_THAT(both.out, HasSubstr("--max-reverse-m goes with --reverse transitions"));
  std::filesystem::remove(out);
}

TEST(CliPlan, TheSameFieldAndSeedGiveTheSameFileWithEveryCoreBusy) {
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_same_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string field = (dir / "field.geojson").string();
  // Obstacles in a narrow headland: OMPL searches some transitions.
  ASSERT_EQ(rowpilot("map generate --rows 6 --spacing 2.5 --length 30 --headland 2.6 --obstacles 6 --seed 3 --out " + field).exit_code, 0);
  const std::string plan = "plan --field " + field + " --vehicle " + kVehicle + " --quiet --seed 7 --out ";
  const Invocation idle = rowpilot(plan + (dir / "idle.json").string());
  ASSERT_EQ(idle.exit_code, 0) << idle.out;
  EXPECT_THAT(idle.out, HasSubstr("ompl"));
  Invocation busy;
  {
    std::atomic<bool> stop{false};
    std::vector<std::thread> load;
    for (unsigned k = 0; k < std::max(2u, std::thread::hardware_concurrency()); ++k) {
      load.emplace_back([&stop] {
        volatile double x = 1.0;
        while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
      });
    }
    busy = rowpilot(plan + (dir / "busy.json").string());
    stop = true;
    for (std::thread& t : load) t.join();
  }
  ASSERT_EQ(busy.exit_code, 0) << busy.out;
  EXPECT_EQ(read_text(dir / "idle.json"), read_text(dir / "busy.json"));
  std::filesystem::remove_all(dir);
}

TEST(CliPlan, AnUnreachableLaneIsExitThreeAndAllowPartialPlansTheOthers) {
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_partial_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string field = (dir / "field.geojson").string();
  ASSERT_EQ(rowpilot("map generate --rows 4 --spacing 1.5 --length 30 --headland 5 --out " + field).exit_code, 0);
  // Two posts 10 m apart in the middle of the lane between rows 2 and 3
  // (y = 2.25), too wide to pass beside: the stretch between them is shut in.
  nlohmann::json j = nlohmann::json::parse(read_text(field));
  for (const double x : {10.0, 20.0}) {
    j["features"].push_back(
        {{"type", "Feature"},
         {"properties", {{"role", "obstacle"}, {"id", "post-" + std::to_string(static_cast<int>(x))}, {"radius_m", 0.45}}},
         {"geometry", {{"type", "Point"}, {"coordinates", {x, 2.25}}}}});
  }
  std::ofstream(field) << j.dump();
  // Lanes either way: the stretches the posts cut at one end are backed
  // out of (1.5 m spacing leaves no room to turn on the spot there).
  const std::string plan = "plan --field " + field + " --vehicle " + kVehicle + " --reverse anywhere --quiet --no-smooth --out ";
  const Invocation whole = rowpilot(plan + (dir / "whole.json").string());
  EXPECT_EQ(whole.exit_code, 3) << whole.out;
  EXPECT_THAT(whole.out, HasSubstr("cannot be reached"));
  EXPECT_THAT(whole.out, HasSubstr("between rows 'row-2' and 'row-3'"));
  EXPECT_FALSE(std::filesystem::exists(dir / "whole.json"));
  const Invocation partial = rowpilot(plan + (dir / "partial.json").string() + " --allow-partial");
  ASSERT_EQ(partial.exit_code, 0) << partial.out;
  EXPECT_THAT(partial.out, HasSubstr("skipped lane-"));
  const nlohmann::json t = nlohmann::json::parse(read_text(dir / "partial.json"));
  ASSERT_EQ(t["skipped_lanes"].size(), 1u);
  EXPECT_THAT(t["skipped_lanes"][0]["reason"].get<std::string>(), HasSubstr("no transition fits"));
  const rowpilot::planner::Trajectory back = rowpilot::planner::load_trajectory(dir / "partial.json");
  ASSERT_EQ(back.skipped_lanes.size(), 1u);
  std::filesystem::remove_all(dir);
}

TEST(CliPlan, BadOptionsAreExitTwoAndAnImpossibleHeadlandIsExitThree) {
  const std::string base = "plan --field " + kExampleField + " --vehicle " + kVehicle + " --out /tmp/rowpilot_never.json ";
  const Invocation pattern = rowpilot(base + "--pattern zigzag");
  EXPECT_EQ(pattern.exit_code, 2);
  EXPECT_THAT(pattern.out, HasSubstr("--pattern"));
  EXPECT_EQ(rowpilot(base + "--headland-mode fly").exit_code, 2);
  EXPECT_EQ(rowpilot(base + "--start 1,2").exit_code, 2);
  EXPECT_EQ(rowpilot(base + "--spacing nan").exit_code, 2);
  // The library checks the ranges (PlanOptions::validate); the CLI names its flags.
  for (const auto& [flags, message] : std::vector<std::pair<std::string, std::string>>{
           {"--lane-speed 0", "--lane-speed must be in (0, 20] m/s"},
           {"--transit-speed 21", "--transit-speed must be in (0, 20] m/s"},
           {"--lateral-accel -1", "--lateral-accel must be in (0, 20] m/s^2"},
           {"--spacing 6", "--spacing must be in (0, 5] m"},
           {"--ompl-budget 0", "--ompl-budget must be in [1, 100000000] collision checks"},
           {"--transit-budget 200000000", "--transit-budget must be in [0, 100000000] collision checks (0: no RRT*)"},
           {"--time-limit -1", "--time-limit must be in [0, 1000000] s (0: none)"},
           {"--grid-resolution 3", "--grid-resolution must be in (0, 2] m"}}) {
    const Invocation bad = rowpilot(base + flags + " --quiet");
    EXPECT_EQ(bad.exit_code, 2) << flags;
    EXPECT_THAT(bad.out, HasSubstr(message)) << flags;
    EXPECT_THAT(bad.out, testing::Not(HasSubstr("Options::"))) << flags;
  }
  // A start inside the obstacle post.
  const Invocation blocked = rowpilot(base + "--start 55,20,0 --quiet");
  EXPECT_EQ(blocked.exit_code, 3) << blocked.out;
  EXPECT_THAT(blocked.out, HasSubstr("obstacle 'post'"));
  EXPECT_FALSE(std::filesystem::exists("/tmp/rowpilot_never.json"));
  // A headland of 0.45 m around 4 rows: nothing turns there.
  const auto narrow = std::filesystem::temp_directory_path() / ("rowpilot_narrow_" + std::to_string(::getpid()) + ".geojson");
  ASSERT_EQ(rowpilot("map generate --rows 4 --spacing 1.5 --length 10 --headland 0.45 --out " + narrow.string()).exit_code, 0);
  const Invocation tight =
      rowpilot("plan --field " + narrow.string() + " --vehicle " + kVehicle + " --out /tmp/rowpilot_never.json --ompl-budget 5000 --quiet");
  EXPECT_EQ(tight.exit_code, 3) << tight.out;
  EXPECT_THAT(tight.out, HasSubstr("no transition fits"));
  EXPECT_THAT(tight.out, HasSubstr("too narrow"));
  std::filesystem::remove(narrow);
}

}  // namespace

namespace {

TEST(CliSmooth, SmoothsAPlanMadeWithoutSmoothing) {
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_smooth_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string field = std::string(ROWPILOT_SOURCE_DIR) + "/examples/fields/example_local.geojson";
  const std::string raw = (dir / "raw.json").string(), out = (dir / "smooth.json").string();
  const Invocation p = rowpilot("plan --field " + field + " --vehicle " + kVehicle + " --no-smooth --quiet --out " + raw);
  ASSERT_EQ(p.exit_code, 0) << p.out;
  EXPECT_THAT(p.out, testing::Not(HasSubstr("smoothing:")));
  const Invocation s = rowpilot("smooth --plan " + raw + " --field " + field + " --vehicle " + kVehicle + " --out " + out);
  ASSERT_EQ(s.exit_code, 0) << s.out;
  EXPECT_THAT(s.out, HasSubstr("runs smoothed"));
  EXPECT_THAT(s.out, HasSubstr("peak steering rate"));
  const rowpilot::planner::Trajectory a = rowpilot::planner::load_trajectory(raw), b = rowpilot::planner::load_trajectory(out);
  EXPECT_LT(b.duration_s(), a.duration_s());
  EXPECT_DOUBLE_EQ(a.samples.back().x_m, b.samples.back().x_m);
  const Invocation bad = rowpilot("smooth --plan " + field + " --field " + field + " --vehicle " + kVehicle + " --out " + out);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.out, HasSubstr("not a rowpilot trajectory"));
  const Invocation slow =
      rowpilot("smooth --plan " + raw + " --field " + field + " --vehicle " + kVehicle + " --out " + out + " --lane-speed 0");
  EXPECT_EQ(slow.exit_code, 2);
  EXPECT_THAT(slow.out, HasSubstr("--lane-speed must be in (0, 20] m/s"));
  std::filesystem::remove_all(dir);
}

}  // namespace

namespace {

TEST(CliTrack, TracksAPlanAndLogsEveryStep) {
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_track_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string field = std::string(ROWPILOT_SOURCE_DIR) + "/examples/fields/example_local.geojson";
  const std::string plan = (dir / "plan.json").string(), log = (dir / "run.csv").string();
  ASSERT_EQ(rowpilot("plan --field " + field + " --vehicle " + kVehicle + " --quiet --out " + plan).exit_code, 0);
  const Invocation t = rowpilot("track --plan " + plan + " --vehicle " + kVehicle + " --noise 0.02 --latency 50 --mu 0.6 --log " + log +
                                " --svg " + (dir / "run.svg").string());
  ASSERT_EQ(t.exit_code, 0) << t.out;
  EXPECT_THAT(t.out, HasSubstr("finished"));
  EXPECT_THAT(t.out, HasSubstr("lanes 3 of 3"));
  EXPECT_THAT(t.out, HasSubstr("(limit 90.0)"));
  const std::string csv = read_text(log);
  EXPECT_EQ(csv.rfind("t_s,x_m,y_m,heading_rad", 0), 0u);
  EXPECT_GT(count(csv, ",drive,"), 1000u);
  // The MPC drives it too, under RTK pose error.
  const Invocation mpc =
      rowpilot("track --plan " + plan + " --vehicle " + kVehicle + " --controller mpc --gain horizon_s=1.0 --pose-error rtk");
  EXPECT_EQ(mpc.exit_code, 0) << mpc.out;
  for (const std::string bad : {"--controller fly", "--mu 5", "--side-slope 40", "--pose-error foggy", "--body rubber", "--gain kp=1",
                                "--gain k_lateral_1pm=-1", "--gain k_lateral_1pm", "--gain k_lateral_1pm=x", "--fix-losses-per-hour 3"}) {
    const Invocation b = rowpilot("track --plan " + plan + " --vehicle " + kVehicle + " " + bad);
    EXPECT_EQ(b.exit_code, 2) << bad;
    EXPECT_THAT(b.out, HasSubstr("rowpilot: ")) << bad;
  }
  std::filesystem::remove_all(dir);
}

TEST(CliBench, RunsTheSuiteAndThePaperBench) {
  const auto dir = std::filesystem::temp_directory_path() / ("rowpilot_bench_cli_" + std::to_string(::getpid()));
  const Invocation b =
      rowpilot("bench --vehicle " + kVehicle + " --seeds 2 --controllers 4ws,pure-pursuit --out " + (dir / "r.json").string() +
               " --plots " + (dir / "plots").string() + " --ompl-logs " + (dir / "logs").string());
  ASSERT_EQ(b.exit_code, 0) << b.out;
  EXPECT_THAT(b.out, HasSubstr("S-curve weave"));
  EXPECT_THAT(b.out, HasSubstr("not driveable: pure-pursuit steers the front wheels only and cannot crab"));
  const nlohmann::json r = nlohmann::json::parse(read_text(dir / "r.json"));
  ASSERT_EQ(r["cells"].size(), 10u);
  std::size_t runs = 0;
  for (const auto& c : r["cells"]) {
    if (c.contains("runs")) {
      runs += c["runs"].size();
      EXPECT_LE(c["peak_steer_rate_deg_s"].get<double>(), 90.0 + 1e-6);
      EXPECT_LE(c["cross_track_p95_m"]["ci95"][0].get<double>(), c["cross_track_p95_m"]["median"].get<double>());
    }
  }
  EXPECT_EQ(runs, 2u * 8u);  // pure pursuit drives 3 of the 5
  for (const char* file : {"crab_shift.svg", "crab_shift_cross_track.svg", "crab_shift_steering.svg"}) {
    EXPECT_THAT(read_text(dir / "plots" / file), HasSubstr("<svg")) << file;
  }
  // A line per controller, broken at the stops: more than one path for each (and the axes, ticks and legend).
  const std::string chart = read_text(dir / "plots" / "crab_shift_cross_track.svg");
  std::size_t lines = 0;
  for (std::size_t at = chart.find("fill:none;stroke-width:1.4"); at != std::string::npos;
       at = chart.find("fill:none;stroke-width:1.4", at + 1))
    ++lines;
  EXPECT_GE(lines, 3u);
  EXPECT_THAT(read_text(dir / "logs" / "crab_shift.log"), HasSubstr("1 planners"));
  const Invocation list = rowpilot("controllers --format json");
  ASSERT_EQ(list.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(list.out)["controllers"].size(), rowpilot::tracker::controllers().size());
  const Invocation p = rowpilot("bench --vehicle " + kVehicle + " --suite paper --plots " + (dir / "paper").string());
  ASSERT_EQ(p.exit_code, 0) << p.out;
  EXPECT_THAT(p.out, HasSubstr("Table 2 exp"));
  for (const char* c : {"paper-case1", "paper-case2", "paper-case3"}) {
    // An SVG with at least a curve per wheel for each of exact, measured and eq. (4).
    const std::string svg = read_text(dir / "paper" / (std::string(c) + "_wheel_speeds.svg"));
    EXPECT_THAT(svg, HasSubstr("<svg")) << c;
    std::size_t paths = 0;
    for (std::size_t at = svg.find("<path"); at != std::string::npos; at = svg.find("<path", at + 1)) ++paths;
    EXPECT_GE(paths, 12u) << c;
  }
  for (const std::string bad : {"--suite nope", "--rate 0.5", "--conditions nightly", "--controllers 4ws,fly", "--gain k_stanley=-3",
                                "--conditions sweep --mu 0.4", "--seeds 0"}) {
    EXPECT_EQ(rowpilot("bench --vehicle " + kVehicle + " " + bad).exit_code, 2) << bad;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
