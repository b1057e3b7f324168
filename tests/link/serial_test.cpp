// The termios serial port over a real pseudo-terminal.

#include "rowpilot/link/serial_port.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <vector>

#include "rowpilot/core/error.hpp"
#include "rowpilot/link/protocol/messages.hpp"

namespace rowpilot::link {
namespace {

using namespace protocol;

TEST(SerialPort, CarriesFramesBothWaysOverAPty) {
  PseudoTerminal pty = PseudoTerminal::open();
  SerialPort port = SerialPort::open(pty.slave_path(), 115200);
  // Host -> "firmware".
  std::uint8_t w[kMaxEncoded];
  const std::size_t n = encode(to_frame(Heartbeat{42}, 3), w, sizeof w);
  port.write(w, n);
  std::vector<std::uint8_t> got(n);
  std::size_t have = 0;
  for (int tries = 0; tries < 100 && have < n; ++tries) {
    const ssize_t r = ::read(pty.master_fd(), got.data() + have, n - have);
    if (r > 0) have += static_cast<std::size_t>(r);
  }
  ASSERT_EQ(have, n);
  EXPECT_EQ(got, std::vector<std::uint8_t>(w, w + n));  // raw mode: bytes pass unchanged, 0x00 included
  // "Firmware" -> host.
  ASSERT_EQ(::write(pty.master_fd(), w, n), static_cast<ssize_t>(n));
  Decoder d;
  bool frame = false;
  std::uint8_t buf[64];
  for (int tries = 0; tries < 50 && !frame; ++tries) {
    const std::size_t r = port.read(buf, sizeof buf, 100);
    for (std::size_t i = 0; i < r; ++i) frame = frame || d.feed(buf[i]) == DecodeStatus::frame;
  }
  EXPECT_TRUE(frame);
}

TEST(SerialPort, ReadTimesOutAndAVanishedDeviceIsALinkError) {
  PseudoTerminal pty = PseudoTerminal::open();
  SerialPort port = SerialPort::open(pty.slave_path());
  std::uint8_t buf[16];
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(port.read(buf, sizeof buf, 50), 0u);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(40));
  pty.close_master();
  try {
    for (int i = 0; i < 10; ++i) (void)port.read(buf, sizeof buf, 100);
    FAIL() << "no error after the device vanished";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::link);
    EXPECT_THAT(e.what(), testing::HasSubstr(pty.slave_path()));
  }
}

TEST(SerialPort, OpeningErrorsNameTheDevice) {
  try {
    (void)SerialPort::open("/dev/nonexistent-rowpilot-port");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::link);
    EXPECT_THAT(e.what(), testing::HasSubstr("/dev/nonexistent-rowpilot-port: cannot open the port"));
  }
  PseudoTerminal pty = PseudoTerminal::open();
  try {
    (void)SerialPort::open(pty.slave_path(), 12345);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
  }
  // A file that is not a terminal.
  try {
    (void)SerialPort::open("/dev/null");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("/dev/null: not a terminal"));
  }
}

}  // namespace
}  // namespace rowpilot::link
