#pragma once

#include <filesystem>
#include <fstream>
#include <string_view>

namespace rowpilot::cli {

// Writes `contents` to a temporary file beside `path`, flushes it to disk and
// renames it over `path`, so a reader never sees a half-written file and a
// failed run leaves the old file in place. Throws rowpilot::Error (bad_input)
// naming the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

// A file written incrementally (a log) that appears under its name only on
// commit(): until then the data goes to a temporary file beside it. Destroyed
// without commit(), the temporary file is removed. Errors are
// rowpilot::Error (bad_input) naming the path.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::filesystem::path path);
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  [[nodiscard]] std::ostream& stream() noexcept { return out_; }
  // Flushes, syncs and renames into place. Safe to call once.
  void commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace rowpilot::cli
