#pragma once
// Files that are either wholly there or not at all: outputs, and the
// progress file a stream rewrites while the robot drives.

#include <filesystem>
#include <string_view>

namespace rowpilot {

// Writes `contents` to a temporary file beside `path`, flushes it to disk and
// renames it over `path`, so a reader never sees a half-written file and a
// failed run (or a killed process) leaves the old file in place. Throws
// rowpilot::Error (bad_input) naming the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace rowpilot
