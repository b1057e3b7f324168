#pragma once

#include <filesystem>
#include <fstream>
#include <string_view>

#include "rowpilot/core/atomic_file.hpp"

namespace rowpilot::cli {

// write_file_atomically (rowpilot/core/atomic_file.hpp) for whole outputs.
using rowpilot::write_file_atomically;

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
