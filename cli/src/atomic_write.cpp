#include "atomic_write.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "rowpilot/core/error.hpp"

namespace rowpilot::cli {

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::string tmpl = (dir / ("." + path.filename().string() + ".tmp.XXXXXX")).string();
  const auto fail = [&](const std::string& what) {
    throw Error(ErrorKind::bad_input, path.string() + ": cannot write output (" + what + ": " + std::strerror(errno) + ")");
  };
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) fail("creating a temporary file");
  std::size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      ::unlink(tmpl.c_str());
      fail("writing");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmpl.c_str());
    fail("flushing");
  }
  // mkstemp creates 0600; outputs are ordinary files.
  ::chmod(tmpl.c_str(), 0644);
  if (std::rename(tmpl.c_str(), path.c_str()) != 0) {
    ::unlink(tmpl.c_str());
    fail("renaming into place");
  }
}

}  // namespace rowpilot::cli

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
