// Obstacle datagrams: every documented line form parses to its report and
// back, a datagram with one bad line is no reports at all, the documented
// test vector opens under the key, forged, replayed and stale datagrams
// are counted and dropped apart from the poses' counter, and the UDP input
// hands over every report of every datagram in order.

#include "rowpilot/inputs/obstacle_input.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>

#include "rowpilot/inputs/pose_auth.hpp"
#include "support/loopback_udp.hpp"

namespace rowpilot::inputs {
namespace {

using testing::HasSubstr;

InputKey test_key() {
  InputKey k;
  for (int i = 0; i < 32; ++i) k.bytes.push_back(static_cast<std::uint8_t>(i));
  return k;
}

constexpr std::uint64_t kNowUs = 1'766'059'200'000'000;
constexpr std::string_view kVectorPayload = "disc dog 12.5 3.25 0.4 life=5\nclear post-3";

TEST(ObstacleInput, EveryLineFormParsesAndWritesBack) {
  const ObstacleDatagram d = parse_obstacle_datagram(
      "disc dog 12.5 3.25 0.4 life=5\r\n"
      "polygon trailer 0 0 4 0 4 2.5 0 2.5 height=1.8 life=600\n"
      "\n"
      "  disc stone 1 -2 0.1 height=0.05  \n"
      "clear post-3\n"
      "clear *");
  ASSERT_FALSE(d.error) << *d.error;
  ASSERT_EQ(d.reports.size(), 5u);
  const maps::ObstacleReport& dog = d.reports[0];
  EXPECT_EQ(dog.id, "dog");
  ASSERT_TRUE(dog.centre);
  EXPECT_EQ(dog.centre->x, 12.5);
  EXPECT_EQ(dog.radius_m, 0.4);
  EXPECT_EQ(dog.lifetime_s, 5.0);
  EXPECT_EQ(d.reports[1].vertices.size(), 4u);
  EXPECT_EQ(d.reports[1].height_m, 1.8);
  EXPECT_EQ(d.reports[1].lifetime_s, 600.0);
  EXPECT_EQ(d.reports[2].height_m, 0.05);
  EXPECT_EQ(d.reports[3].action, maps::ObstacleAction::clear);
  EXPECT_EQ(d.reports[3].id, "post-3");
  EXPECT_EQ(d.reports[4].action, maps::ObstacleAction::clear_all);
  // Written back, each line parses to the same report.
  for (const maps::ObstacleReport& r : d.reports) {
    const ObstacleDatagram again = parse_obstacle_datagram(obstacle_line(r));
    ASSERT_EQ(again.reports.size(), 1u) << obstacle_line(r);
    EXPECT_EQ(maps::describe(again.reports[0]), maps::describe(r));
  }
  EXPECT_EQ(obstacle_line(dog), "disc dog 12.5 3.25 0.4 life=5");
  // Non-finite numbers parse: the obstacle set refuses them by name.
  const ObstacleDatagram nan = parse_obstacle_datagram("disc x nan 1 0.2");
  ASSERT_EQ(nan.reports.size(), 1u);
  EXPECT_THAT(maps::why_invalid(nan.reports[0]).value_or(""), HasSubstr("not finite"));
}

TEST(ObstacleInput, ADatagramWithABadLineIsNoReports) {
  for (const auto& [text, why] : std::vector<std::pair<std::string, std::string>>{
           {"disc dog 1 2", "line 1: 'disc' needs <id> <x_m> <y_m> <radius_m>"},
           {"disc dog 1 2 0.3\nbox b 1 2", "line 2: 'box' is not disc, polygon or clear"},
           {"polygon p 0 0 1 0 1", "'polygon' needs <id> and 3 or more vertices"},
           {"polygon p 0 0 1 0", "'polygon' needs"},
           {"disc dog 1 two 0.3", "'two' is not a number"},
           {"disc dog 1 2 0.3 life=soon", "'life=soon' is not life=<s> or height=<m> with a number"},
           {"disc dog 1 2 0.3 speed=2", "'speed=' is not life= or height=, or is given twice"},
           {"disc dog 1 2 0.3 life=1 life=2", "given twice"},
           {"clear", "'clear' needs one <id>, or *"},
           {"disc", "'disc' needs an <id>"},
           {"", "no report in it"},
           {std::string(3000, ' '), "longer than 2048 bytes"},
       }) {
    const ObstacleDatagram d = parse_obstacle_datagram(text);
    EXPECT_TRUE(d.reports.empty()) << text;
    ASSERT_TRUE(d.error) << text;
    EXPECT_THAT(*d.error, HasSubstr(why));
  }
}

TEST(ObstacleInput, TheDocumentedVectorOpensAndBadDatagramsAreCountedApartFromThePoses) {
  const std::string sealed = seal_datagram(kObstacleTag, test_key(), kNowUs, kVectorPayload);
  EXPECT_EQ(sealed,
            "RPO1 1766059200000000 328c1c01198eba9a1901a9562ead3747e77c104c8ce15b4fd5663a0a92cf88c8\n" + std::string(kVectorPayload));
  std::uint64_t now = kNowUs;
  ObstacleDecoder d(test_key(), AuthOptions{1'000'000, [&] { return now; }});
  EXPECT_EQ(d.feed(sealed).size(), 2u);
  EXPECT_TRUE(d.feed(sealed).empty()) << "a replay";
  // A pose datagram with the same key and a newer counter is not an obstacle datagram.
  EXPECT_TRUE(d.feed(seal_pose_datagram(test_key(), kNowUs + 10, kVectorPayload)).empty());
  InputKey other = test_key();
  other.bytes[5] ^= 1;
  EXPECT_TRUE(d.feed(seal_datagram(kObstacleTag, other, kNowUs + 20, kVectorPayload)).empty()) << "forged";
  now = kNowUs + 10'000'000;
  EXPECT_TRUE(d.feed(seal_datagram(kObstacleTag, test_key(), kNowUs + 30, kVectorPayload)).empty()) << "stale";
  EXPECT_TRUE(d.feed(seal_datagram(kObstacleTag, test_key(), now, "disc x 1")).empty()) << "authentic, not reports";
  EXPECT_EQ(d.feed(seal_datagram(kObstacleTag, test_key(), now + 1, "clear *")).size(), 1u);
  const DatagramAuthenticator& a = *d.authenticator();
  EXPECT_EQ(a.replayed(), 1u);
  EXPECT_EQ(a.malformed(), 1u);
  EXPECT_EQ(a.forged(), 1u);
  EXPECT_EQ(a.stale(), 1u);
  EXPECT_EQ(d.unparsed(), 1u);
  EXPECT_EQ(d.rejected(), 5u);
  EXPECT_THAT(d.last_error(), HasSubstr("'disc' needs"));
  // Without a key a sealed datagram is not reports ("RPO1" is not a verb).
  ObstacleDecoder plain;
  EXPECT_TRUE(plain.feed(sealed).empty());
  EXPECT_EQ(plain.rejected(), 1u);
}

TEST(ObstacleInput, TheUdpInputHandsOverEveryReportInOrder) {
  const int port = 40000 + static_cast<int>((::getpid() + 7919) % 20000);
  UdpObstacleInput in("127.0.0.1", port, ObstacleDecoder());
  EXPECT_TRUE(in.poll().empty());
  const test::LoopbackUdp out(port);
  for (const char* d : {"disc a 1 1 0.2\ndisc b 2 2 0.2", "nonsense", "clear a"}) ASSERT_TRUE(out.send(d));
  const auto got = in.poll();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].id, "a");
  EXPECT_EQ(got[1].id, "b");
  EXPECT_EQ(got[2].action, maps::ObstacleAction::clear);
  EXPECT_EQ(in.received(), 3u);
  EXPECT_EQ(in.decoder().rejected(), 1u);
}

}  // namespace
}  // namespace rowpilot::inputs
