#include "rowpilot/inputs/auth.hpp"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <sys/stat.h>

#include <array>
#include <cctype>
#include <charconv>
#include <chrono>
#include <fstream>
#include <sstream>

#include "rowpilot/core/error.hpp"

namespace rowpilot::inputs {

namespace {

constexpr std::size_t kMacHexDigits = 64;
constexpr std::size_t kMinKeyBytes = 32;
constexpr std::size_t kMaxKeyBytes = 64;

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// 2n hex digits -> n bytes, or nullopt.
std::optional<std::vector<std::uint8_t>> from_hex(std::string_view hex) {
  if (hex.size() % 2 != 0) return std::nullopt;
  std::vector<std::uint8_t> out;
  out.reserve(hex.size() / 2);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const int hi = hex_value(hex[i]);
    const int lo = hex_value(hex[i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    out.push_back(static_cast<std::uint8_t>(hi * 16 + lo));
  }
  return out;
}

std::array<std::uint8_t, 32> hmac_sha256(const InputKey& key, std::string_view message) {
  std::array<std::uint8_t, 32> mac{};
  unsigned int length = 0;
  const unsigned char* r = ::HMAC(EVP_sha256(), key.bytes.data(), static_cast<int>(key.bytes.size()),
                                  reinterpret_cast<const unsigned char*>(message.data()), message.size(), mac.data(), &length);
  if (r == nullptr || length != mac.size()) throw Error(ErrorKind::link, "input authentication: HMAC-SHA256 failed in libcrypto");
  return mac;
}

// What the MAC covers: the header without the MAC ("<tag> <counter>"), then the payload.
std::string mac_input(std::string_view tag_space, std::string_view counter, std::string_view payload) {
  std::string m;
  m.reserve(tag_space.size() + counter.size() + 1 + payload.size());
  m.append(tag_space).append(counter).append("\n").append(payload);
  return m;
}

}  // namespace

InputKey load_input_key(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw_bad_input(path + ": cannot read the key file");
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    throw_bad_input(path + ": the key file may be read or written by users other than its owner (chmod 600 it)");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  if (!in || !(text << in.rdbuf())) throw_bad_input(path + ": cannot read the key file");
  std::string hex = text.str();
  const auto space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!hex.empty() && space(hex.back())) hex.pop_back();
  std::size_t first = 0;
  while (first < hex.size() && space(hex[first])) ++first;
  const auto bytes = from_hex(std::string_view(hex).substr(first));
  if (!bytes || bytes->size() < kMinKeyBytes || bytes->size() > kMaxKeyBytes) {
    throw_bad_input(path + ": a key file holds the key as 64 to 128 hex digits (32 to 64 bytes; openssl rand -hex 32)");
  }
  return InputKey{*bytes};
}

std::string hmac_sha256_hex(const InputKey& key, std::string_view message) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  for (std::uint8_t b : hmac_sha256(key, message)) hex.append({kDigits[b >> 4], kDigits[b & 15]});
  return hex;
}

std::string seal_datagram(std::string_view tag, const InputKey& key, std::uint64_t counter_us, std::string_view payload) {
  const std::string head = std::string(tag) + " ";
  const std::string counter = std::to_string(counter_us);
  return head + counter + " " + hmac_sha256_hex(key, mac_input(head, counter, payload)) + "\n" + std::string(payload);
}

std::uint64_t unix_time_us() {
  const auto since = std::chrono::system_clock::now().time_since_epoch();
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(since).count());
}

DatagramAuthenticator::DatagramAuthenticator(std::string_view tag, InputKey key, AuthOptions options)
    : tag_(std::string(tag) + " "), key_(std::move(key)), options_(std::move(options)) {
  if (tag.size() != 4) throw_bad_input("input authentication: a channel's tag is 4 characters");
  if (key_.bytes.size() < kMinKeyBytes || key_.bytes.size() > kMaxKeyBytes)
    throw_bad_input("input authentication: the key must be 32 to 64 bytes");
  if (!options_.now_us) throw_bad_input("input authentication: needs a clock");
}

std::optional<std::string_view> DatagramAuthenticator::open(std::string_view datagram) {
  // tag " " counter " " mac "\n" payload
  const std::size_t newline = datagram.find('\n');
  const std::string_view header = datagram.substr(0, newline);
  const std::size_t space = header.rfind(' ');
  if (newline == std::string_view::npos || !header.starts_with(tag_) || space < tag_.size() || header.size() - space - 1 != kMacHexDigits) {
    ++malformed_;
    return std::nullopt;
  }
  const std::string_view counter_text = header.substr(tag_.size(), space - tag_.size());
  std::uint64_t counter = 0;
  const auto parsed = std::from_chars(counter_text.data(), counter_text.data() + counter_text.size(), counter);
  const auto given = from_hex(header.substr(space + 1));
  if (counter_text.empty() || parsed.ec != std::errc{} || parsed.ptr != counter_text.data() + counter_text.size() || !given) {
    ++malformed_;
    return std::nullopt;
  }
  const std::string_view payload = datagram.substr(newline + 1);
  const auto expected = hmac_sha256(key_, mac_input(tag_, counter_text, payload));
  if (CRYPTO_memcmp(expected.data(), given->data(), expected.size()) != 0) {
    ++forged_;
    return std::nullopt;
  }
  if (newest_ && counter <= *newest_) {
    ++replayed_;
    return std::nullopt;
  }
  const std::uint64_t now = options_.now_us();
  if ((counter > now ? counter - now : now - counter) > options_.window_us) {
    ++stale_;
    return std::nullopt;
  }
  newest_ = counter;
  return payload;
}

}  // namespace rowpilot::inputs
