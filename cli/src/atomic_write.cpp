#include "atomic_write.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "rowpilot/core/error.hpp"

namespace rowpilot::cli {

AtomicFileWriter::AtomicFileWriter(std::filesystem::path path) : path_(std::move(path)) {
  const std::filesystem::path dir = path_.has_parent_path() ? path_.parent_path() : std::filesystem::path(".");
  tmp_ = dir / ("." + path_.filename().string() + ".tmp." + std::to_string(::getpid()));
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) {
    throw Error(ErrorKind::bad_input,
                path_.string() + ": cannot write output (creating " + tmp_.string() + ": " + std::strerror(errno) + ")");
  }
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void AtomicFileWriter::commit() {
  if (committed_) return;
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  const int fd = ::open(tmp_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    (void)::fsync(fd);
    ::close(fd);
  }
  if (!ok || std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
    throw Error(ErrorKind::bad_input, path_.string() + ": cannot write output (" + std::strerror(errno) + ")");
  }
  committed_ = true;
}

}  // namespace rowpilot::cli
