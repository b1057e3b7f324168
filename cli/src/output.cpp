#include "output.hpp"

#include <iostream>

#include "atomic_write.hpp"

namespace rowpilot::cli {

void emit(const std::string& out_path, std::string_view text) {
  if (out_path.empty()) {
    std::cout << text << std::flush;
  } else {
    write_file_atomically(out_path, text);
  }
}

std::string pad(std::string_view text, std::size_t width) {
  std::string out;
  if (text.size() < width) out.assign(width - text.size(), ' ');
  out.append(text);
  return out;
}

}  // namespace rowpilot::cli
