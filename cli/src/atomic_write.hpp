#pragma once

#include <filesystem>
#include <string_view>

namespace rowpilot::cli {

// Writes `contents` to a temporary file beside `path`, flushes it to disk and
// renames it over `path`, so a reader never sees a half-written file and a
// failed run leaves the old file in place. Throws rowpilot::Error (bad_input)
// naming the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace rowpilot::cli
