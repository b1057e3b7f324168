#pragma once
// rowpilot wire protocol, version 2 (docs/protocol.md): the frames between the
// host and the Arduino Mega firmware. Freestanding C++: no heap, no
// exceptions, nothing beyond <cstdint> and <cstddef>, so the same header
// compiles for the host and for avr-gcc.
//
// Frame (before framing), little-endian:
//   0  version  u8   = kVersion
//   1  type     u8   FrameType
//   2  seq      u16  sender's sequence number, +1 per frame, wraps
//   4  length   u8   payload bytes N (<= kMaxPayload)
//   5  payload  N bytes
//   5+N crc     u16  CRC-16/CCITT-FALSE of bytes 0 .. 4+N
// On the line each frame is COBS-encoded and followed by one 0x00 byte, so a
// receiver resynchronises at the next 0x00 after any garbage.

#if defined(__AVR__)
// avr-libc has the C headers only (no C++ library); give the fixed-width
// types their std:: names for this header's sake.
#include <stddef.h>
#include <stdint.h>
namespace std {
using ::int16_t;
using ::int32_t;
using ::size_t;
using ::uint16_t;
using ::uint32_t;
using ::uint8_t;
}  // namespace std
#else
#include <cstddef>
#include <cstdint>
#endif

// Nested the C++11 way: avr-gcc 5 has no C++17 nested namespace definitions.
namespace rowpilot {
namespace link {
namespace protocol {

constexpr std::uint8_t kVersion = 2;
constexpr std::size_t kHeaderSize = 5;
constexpr std::size_t kCrcSize = 2;
constexpr std::size_t kMaxPayload = 42;  // the largest payload, CONFIG's
constexpr std::size_t kMaxFrame = kHeaderSize + kMaxPayload + kCrcSize;
// COBS adds one byte per 254 and the delimiter follows.
constexpr std::size_t kMaxEncoded = kMaxFrame + kMaxFrame / 254 + 2;

enum class FrameType : std::uint8_t {
  setpoint = 0x01,
  telemetry = 0x02,
  heartbeat = 0x03,
  stop = 0x04,
  config = 0x05,
  ack = 0x06,
  nack = 0x07,
  error = 0x08,
};

// Payload sizes per type, fixed by the protocol version.
constexpr std::size_t payload_size(FrameType t) {
  switch (t) {
    case FrameType::setpoint:
      return 19;
    case FrameType::telemetry:
      return 27;
    case FrameType::heartbeat:
      return 4;
    case FrameType::stop:
      return 1;
    case FrameType::config:
      return 42;
    case FrameType::ack:
      return 3;
    case FrameType::nack:
      return 4;
    case FrameType::error:
      return 3;
  }
  return 0xFF;
}

constexpr bool known_type(std::uint8_t t) { return t >= 0x01 && t <= 0x08; }

// --- CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no xorout.
// Check value: crc16("123456789") = 0x29B1. Hamming distance 4 for frames of
// this size: every 1-, 2- and 3-bit error is detected.
constexpr std::uint16_t crc16(const std::uint8_t* data, std::size_t n) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (static_cast<std::uint16_t>(data[i]) << 8));
    for (int b = 0; b < 8; ++b) {
      crc = (crc & 0x8000) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021) : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

// --- COBS (Cheshire and Baker, 1999). Returns the encoded length, or 0 if it
// does not fit in `capacity`. The output contains no 0x00.
constexpr std::size_t cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t capacity) {
  std::size_t code_at = 0, o = 1;
  std::uint8_t code = 1;
  if (capacity == 0) return 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
    } else {
      if (o >= capacity) return 0;
      out[o++] = in[i];
      ++code;
      if (code == 0xFF) {
        out[code_at] = code;
        code_at = o++;
        code = 1;
      }
    }
    if (o > capacity) return 0;
  }
  if (code_at >= capacity) return 0;
  out[code_at] = code;
  return o;
}

// Decodes one COBS block (without its delimiter). Returns the decoded length,
// or 0 for a malformed block (a 0x00 inside, a code running past the end) or
// one that does not fit.
constexpr std::size_t cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t capacity) {
  std::size_t i = 0, o = 0;
  while (i < n) {
    const std::uint8_t code = in[i++];
    if (code == 0) return 0;
    for (std::uint8_t k = 1; k < code; ++k) {
      if (i >= n || in[i] == 0 || o >= capacity) return 0;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < n) {
      if (o >= capacity) return 0;
      out[o++] = 0;
    }
  }
  return o;
}

// --- Little-endian fields.
constexpr void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
constexpr void put_i16(std::uint8_t* p, std::int16_t v) { put_u16(p, static_cast<std::uint16_t>(v)); }
constexpr void put_u32(std::uint8_t* p, std::uint32_t v) {
  put_u16(p, static_cast<std::uint16_t>(v & 0xFFFF));
  put_u16(p + 2, static_cast<std::uint16_t>(v >> 16));
}
constexpr std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
constexpr std::int16_t get_i16(const std::uint8_t* p) { return static_cast<std::int16_t>(get_u16(p)); }
constexpr std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(get_u16(p)) | (static_cast<std::uint32_t>(get_u16(p + 2)) << 16);
}

// A decoded frame.
struct Frame {
  FrameType type = FrameType::heartbeat;
  std::uint16_t seq = 0;
  std::uint8_t length = 0;
  std::uint8_t payload[kMaxPayload] = {};
};

// Builds the wire bytes (COBS + 0x00) of a frame. Returns their count, or 0 if
// the payload length is not the type's or the output is too small.
constexpr std::size_t encode(const Frame& f, std::uint8_t* out, std::size_t capacity) {
  if (f.length != payload_size(f.type) || f.length > kMaxPayload) return 0;
  std::uint8_t raw[kMaxFrame] = {};
  raw[0] = kVersion;
  raw[1] = static_cast<std::uint8_t>(f.type);
  put_u16(raw + 2, f.seq);
  raw[4] = f.length;
  for (std::size_t i = 0; i < f.length; ++i) raw[kHeaderSize + i] = f.payload[i];
  const std::size_t body = kHeaderSize + f.length;
  put_u16(raw + body, crc16(raw, body));
  if (capacity < 1) return 0;
  const std::size_t n = cobs_encode(raw, body + kCrcSize, out, capacity - 1);
  if (n == 0) return 0;
  out[n] = 0x00;
  return n + 1;
}

enum class DecodeStatus : std::uint8_t {
  incomplete,  // no delimiter yet
  frame,       // a valid frame is in frame()
  empty,       // two delimiters in a row (harmless; senders may pad with 0x00)
  oversized,   // more than kMaxEncoded bytes before a delimiter: dropped
  bad_cobs,    // malformed COBS block
  bad_length,  // too short, or the length field disagrees with the frame
  bad_version,
  unknown_type,
  bad_crc,
};

// Byte-at-a-time receiver with a fixed buffer: feed every received byte; each
// call returns what that byte completed. Never reads or writes out of bounds;
// after any error it resynchronises at the next 0x00.
class Decoder {
 public:
  constexpr DecodeStatus feed(std::uint8_t byte) {
    if (byte != 0x00) {
      if (count_ < kMaxEncoded)
        buffer_[count_] = byte;
      else
        overflow_ = true;
      if (count_ < kMaxEncoded) ++count_;
      return DecodeStatus::incomplete;
    }
    const std::size_t n = count_;
    const bool overflow = overflow_;
    count_ = 0;
    overflow_ = false;
    if (overflow) return DecodeStatus::oversized;
    if (n == 0) return DecodeStatus::empty;
    std::uint8_t raw[kMaxEncoded] = {};
    const std::size_t m = cobs_decode(buffer_, n, raw, sizeof raw);
    if (m == 0) return DecodeStatus::bad_cobs;
    if (m < kHeaderSize + kCrcSize) return DecodeStatus::bad_length;
    if (raw[0] != kVersion) return DecodeStatus::bad_version;
    if (!known_type(raw[1])) return DecodeStatus::unknown_type;
    const std::size_t length = raw[4];
    const auto type = static_cast<FrameType>(raw[1]);
    if (length > kMaxPayload || length != payload_size(type) || m != kHeaderSize + length + kCrcSize) {
      return DecodeStatus::bad_length;
    }
    if (crc16(raw, kHeaderSize + length) != get_u16(raw + kHeaderSize + length)) return DecodeStatus::bad_crc;
    frame_.type = type;
    frame_.seq = get_u16(raw + 2);
    frame_.length = static_cast<std::uint8_t>(length);
    for (std::size_t i = 0; i < length; ++i) frame_.payload[i] = raw[kHeaderSize + i];
    return DecodeStatus::frame;
  }

  [[nodiscard]] constexpr const Frame& frame() const { return frame_; }

 private:
  std::uint8_t buffer_[kMaxEncoded] = {};
  std::size_t count_ = 0;
  bool overflow_ = false;
  Frame frame_{};
};

}  // namespace protocol
}  // namespace link
}  // namespace rowpilot
