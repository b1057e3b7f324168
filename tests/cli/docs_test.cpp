// Every name of every table of choices (core/named.hpp) is where a user
// looks for it: in the CLI's --help (which is built from the table), in
// docs/cli.md's usage lines and tables, and in docs/planner.md's family
// table. A value added to a table and not to the documents fails here.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "rowpilot/core/named.hpp"
#include "rowpilot/inputs/pose_input.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/transition.hpp"
#include "rowpilot/vehicle_model/profile.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot {
namespace {

using testing::HasSubstr;

std::string read_doc(const std::string& relative) {
  std::ifstream in(std::string(ROWPILOT_SOURCE_DIR) + "/" + relative);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string help_of(const std::string& command) {
  std::string out;
  FILE* p = ::popen((std::string(ROWPILOT_BIN) + " " + command + " --help 2>&1").c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  ::pclose(p);
  return out;
}

// "a|b|c", as the usage lines write a choice.
template <class Table>
std::string piped(const Table& table) {
  std::string out;
  for (const auto& n : table) out += (out.empty() ? "" : "|") + std::string(n.name);
  return out;
}

// CLI11 wraps --help at its own width: compare with the white space folded.
std::string folded(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == ' ' || c == '\n') {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

TEST(ChoicesDocs, EveryNameIsInTheUsageLinesAndTheHelp) {
  const std::string cli = read_doc("docs/cli.md");
  EXPECT_THAT(cli, HasSubstr("[--lanes " + piped(maps::kLanePlacements) + "]"));
  EXPECT_THAT(cli, HasSubstr("[--headland-mode " + piped(planner::kHeadlandModes) + "]"));
  EXPECT_THAT(cli, HasSubstr("[--reverse " + piped(kReverseUses) + "]"));
  EXPECT_THAT(cli, HasSubstr("[--pose-format " + piped(inputs::kPoseFormats) + "]"));
  for (const auto& m : kSteeringModes) EXPECT_THAT(cli, HasSubstr("| `" + std::string(m.name) + "` |")) << "eds --mode " << m.name;
  const std::string planner = read_doc("docs/planner.md");
  for (const auto& f : planner::kTransitionFamilies) EXPECT_THAT(planner, HasSubstr("| `" + std::string(f.name) + "` |")) << f.name;
  const std::string python = read_doc("docs/python.md");
  for (const auto& n : maps::kLanePlacements) EXPECT_THAT(python, HasSubstr("`" + std::string(n.name) + "`"));

  const std::string plan = folded(help_of("plan"));
  EXPECT_THAT(plan, HasSubstr(folded(described(planner::kHeadlandModes))));
  EXPECT_THAT(plan, HasSubstr(folded(described(maps::kLanePlacements))));
  EXPECT_THAT(plan, HasSubstr(folded(described(kReverseUses))));
  EXPECT_THAT(folded(help_of("eds")), HasSubstr(folded(described(kSteeringModes))));
  EXPECT_THAT(folded(help_of("stream")), HasSubstr(folded(described(inputs::kPoseFormats))));
}

}  // namespace
}  // namespace rowpilot
