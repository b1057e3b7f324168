// docs/tracker.md is the reference for the controllers and their gains: every
// controller of the registration table has its row, and every gain its row
// with its controller and its default.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rowpilot/tracker/controller.hpp"

namespace rowpilot::tracker {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(' ');
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(' ') - b + 1);
}

// The cells of each markdown table row ("| a | b |" -> {"a", "b"}).
std::vector<std::vector<std::string>> table_rows(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line.front() != '|') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) cells.push_back(trim(cell));
    rows.push_back(std::move(cells));
  }
  return rows;
}

// Every number in a cell such as "0.2, 0.2, 0.4".
std::vector<double> numbers(const std::string& cell) {
  std::vector<double> out;
  const char* p = cell.c_str();
  while (*p != '\0') {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end != p) {
      out.push_back(v);
      p = end;
    } else {
      ++p;
    }
  }
  return out;
}

bool documents(const std::vector<std::vector<std::string>>& rows, const GainSpec& gain, std::string_view controller) {
  const std::string tag = "`" + std::string(gain.name) + "`";
  for (const auto& row : rows) {
    if (row.size() < 5 || row[0].find(tag) == std::string::npos || row[3] != controller) continue;
    for (const double v : numbers(row[1]))
      if (v == gain.default_value) return true;
  }
  return false;
}

const std::string kDoc = std::string(ROWPILOT_SOURCE_DIR) + "/docs/tracker.md";

TEST(TrackerDocs, EveryControllerHasItsRow) {
  const auto rows = table_rows(kDoc);
  for (const ControllerInfo* c : controllers()) {
    const std::string tag = "`" + std::string(c->name) + "`";
    bool found = false;
    for (const auto& row : rows) found = found || (!row.empty() && row[0] == tag);
    EXPECT_TRUE(found) << c->name << " has no row in docs/tracker.md";
  }
}

TEST(TrackerDocs, EveryGainHasItsRowWithItsDefault) {
  const auto rows = table_rows(kDoc);
  for (const GainSpec& g : tracker_gain_specs()) EXPECT_TRUE(documents(rows, g, "all")) << g.name << " (all controllers)";
  for (const ControllerInfo* c : controllers())
    for (const GainSpec& g : c->gains) EXPECT_TRUE(documents(rows, g, c->name)) << g.name << " of " << c->name;
}

}  // namespace
}  // namespace rowpilot::tracker
