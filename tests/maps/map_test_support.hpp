#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "rowpilot/core/error.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "support/test_data.hpp"

namespace rowpilot::test {

inline std::filesystem::path temp_file(const std::string& name, const std::string& contents) {
  const auto dir = std::filesystem::temp_directory_path() / "rowpilot_map_tests";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

// The message of the rowpilot::Error that f throws, or "" (and a failure) if it does not.
template <typename F>
std::string error_of(F&& f, ErrorKind expected = ErrorKind::bad_input) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(static_cast<int>(e.kind()), static_cast<int>(expected)) << e.what();
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a rowpilot::Error: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error thrown";
  return "";
}

}  // namespace rowpilot::test
