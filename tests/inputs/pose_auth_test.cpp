// Authenticated pose datagrams and the pose gate: only datagrams sealed with
// the key, newer than the last and near the receiver's clock reach the pose
// decoder, and only poses the odometry's motion can explain reach the tracker.

#include "rowpilot/inputs/pose_auth.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"

namespace rowpilot::inputs {
namespace {

InputKey test_key() {
  InputKey k;
  for (int i = 0; i < 32; ++i) k.bytes.push_back(static_cast<std::uint8_t>(i));
  return k;
}

constexpr std::uint64_t kNowUs = 1'766'059'200'000'000;  // 2025-12-18 12:00:00 UTC, the vector's counter

// Through OpenSSL as RFC 4231 says (test case 2), and the datagram vector of
// docs/formats.md, computed there with Python's hmac module.
TEST(PoseAuth, HmacSha256AndTheDocumentedVector) {
  InputKey jefe{{'J', 'e', 'f', 'e'}};
  EXPECT_EQ(hmac_sha256_hex(jefe, "what do ya want for nothing?"), "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  EXPECT_EQ(seal_pose_datagram(test_key(), kNowUs, "12.503 -3.250 1.5708"),
            "RPA1 1766059200000000 f29e8b1f3d6d7772fab12cac539aaa7c3885bac9e4d135d7cd9cc827f6a1fa4a\n12.503 -3.250 1.5708");
}

struct Clocked {
  std::uint64_t now = kNowUs;
  AuthenticatedPoseDecoder decoder{test_key(), std::make_unique<TextPoseDecoder>(), AuthOptions{1'000'000, [this] { return now; }}};
};

TEST(PoseAuth, OnlySealedNewAndCurrentDatagramsArePoses) {
  Clocked c;
  AuthenticatedPoseDecoder& d = c.decoder;
  const std::string good = seal_pose_datagram(test_key(), kNowUs, "1 2 0.5");
  const auto p = d.feed(good);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->x_m, 1.0);
  EXPECT_EQ(p->y_m, 2.0);
  EXPECT_EQ(p->yaw_rad, 0.5);

  EXPECT_FALSE(d.feed(good)) << "the same datagram again is a replay";
  EXPECT_EQ(d.replayed(), 1u);
  EXPECT_FALSE(d.feed(seal_pose_datagram(test_key(), kNowUs - 1, "3 4 0"))) << "older than the newest accepted";
  EXPECT_EQ(d.replayed(), 2u);

  std::string changed = seal_pose_datagram(test_key(), kNowUs + 10, "1 2 0.5");
  changed.back() = '6';  // yaw 0.6: the MAC no longer matches
  EXPECT_FALSE(d.feed(changed));
  InputKey other = test_key();
  other.bytes[0] ^= 1;
  EXPECT_FALSE(d.feed(seal_pose_datagram(other, kNowUs + 20, "1 2 0.5"))) << "sealed with another key";
  EXPECT_EQ(d.forged(), 2u);

  EXPECT_FALSE(d.feed(seal_pose_datagram(test_key(), kNowUs + 1'000'001, "1 2 0.5"))) << "from the future";
  c.now = kNowUs + 5'000'000;
  EXPECT_FALSE(d.feed(seal_pose_datagram(test_key(), kNowUs + 30, "1 2 0.5"))) << "an old capture, newer than the last";
  EXPECT_EQ(d.stale(), 2u);

  for (const char* bad : {"1 2 0.5", "RPA1 1 abc\n1 2 0.5",
                          "RPA2 1766059205000000 "
                          "f29e8b1f3d6d7772fab12cac539aaa7c3885bac9e4d135d7cd9cc827f6a1fa4a\n1 2 0",
                          "RPA1 -5 f29e8b1f3d6d7772fab12cac539aaa7c3885bac9e4d135d7cd9cc827f6a1fa4a\n1 2 0",
                          "RPA1 17660592 zz9e8b1f3d6d7772fab12cac539aaa7c3885bac9e4d135d7cd9cc827f6a1fa4a\n1 2 0", ""}) {
    EXPECT_FALSE(d.feed(bad)) << bad;
  }
  EXPECT_EQ(d.malformed(), 6u);

  // Authentic but not a pose: the format rejects it, and the counter is used up.
  EXPECT_FALSE(d.feed(seal_pose_datagram(test_key(), kNowUs + 5'000'000, "not a pose")));
  EXPECT_FALSE(d.feed(seal_pose_datagram(test_key(), kNowUs + 5'000'000, "1 2 0")));
  const auto late = d.feed(seal_pose_datagram(test_key(), kNowUs + 5'000'001, "7 8 -1"));
  ASSERT_TRUE(late.has_value());
  EXPECT_EQ(late->x_m, 7.0);
  EXPECT_EQ(d.rejected(), 2u + 2u + 2u + 6u + 1u + 1u);
}

class KeyFile : public ::testing::Test {
 protected:
  std::string write(const std::string& text, ::mode_t mode) {
    const std::string path =
        (std::filesystem::temp_directory_path() / ("rowpilot_pose_key_" + std::to_string(::getpid()) + "_" + std::to_string(files_.size())))
            .string();
    std::ofstream(path) << text;
    ::chmod(path.c_str(), mode);
    files_.push_back(path);
    return path;
  }
  void TearDown() override {
    for (const auto& f : files_) std::filesystem::remove(f);
  }
  std::vector<std::string> files_;
};

TEST_F(KeyFile, HexDigitsReadableByTheOwnerOnly) {
  const std::string hex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
  EXPECT_EQ(load_input_key(write(hex + "\n", 0600)).bytes, test_key().bytes);
  EXPECT_EQ(load_input_key(write("  " + hex + hex + "\r\n", 0400)).bytes.size(), 64u);
  const auto refused = [](const std::string& path, const std::string& why) {
    try {
      (void)load_input_key(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  refused(write(hex, 0644), "chmod 600");
  refused(write(hex, 0620), "chmod 600");
  refused(write(hex.substr(2), 0600), "64 to 128 hex digits");     // 31 bytes
  refused(write(hex + hex + "00", 0600), "64 to 128 hex digits");  // 65 bytes
  refused(write("x" + hex.substr(1), 0600), "64 to 128 hex digits");
  refused(write(hex.substr(0, 32) + " " + hex.substr(32), 0600), "64 to 128 hex digits");
  refused("/nonexistent/pose.key", "cannot read");
}

TEST(PoseGate, AJumpIsWhatTheMotionSinceCannotExplain) {
  const Pose2 odo{10.0, 5.0, 0.0};
  EXPECT_FALSE(pose_jump({10.2, 5.1, 0.05}, odo, 0.0, 0.0));
  const auto far = pose_jump({10.5, 5.0, 0.0}, odo, 0.0, 0.0);
  ASSERT_TRUE(far.has_value());
  EXPECT_EQ(*far, "0.50 m from the odometry's pose, 0.30 m allowed");
  EXPECT_FALSE(pose_jump({10.5, 5.0, 0.0}, odo, 2.5, 0.0)) << "after 2.5 m the odometry may be 0.55 m off";
  EXPECT_TRUE(pose_jump({10.0, 5.0, deg_to_rad(15.0)}, odo, 0.0, 0.0));
  EXPECT_FALSE(pose_jump({10.0, 5.0, deg_to_rad(15.0)}, odo, 0.0, kPi / 2.0)) << "a quarter turn in place lets 16 deg of drift through";
  EXPECT_FALSE(pose_jump({10.0, 5.0, kPi - 0.01}, {10.0, 5.0, -kPi + 0.01}, 0.0, 0.0)) << "across +-pi is 1 deg";
  EXPECT_TRUE(pose_jump({std::nan(""), 5.0, 0.0}, odo, 0.0, 0.0)) << "no number is never near";
}

}  // namespace
}  // namespace rowpilot::inputs
