// Pose input: UDP datagrams (text, NMEA) and their decoders.
#include "rowpilot/inputs/pose_input.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "support/loopback_udp.hpp"

namespace rowpilot::inputs {
namespace {

// Datagrams: the newest good pose wins, bad ones are counted and ignored,
// and a port already bound is a link error naming it.
TEST(PoseInput, TakesTheNewestGoodDatagramAndCountsBadOnes) {
  const int port = 40000 + static_cast<int>(::getpid() % 20000);
  UdpPoseInput in("127.0.0.1", port, std::make_unique<TextPoseDecoder>());
  EXPECT_FALSE(in.poll().has_value());
  const test::LoopbackUdp out(port);
  for (const char* d : {"1.0 2.0 0.5", "garbage", "1 2 nan", "3.0 4.0 -0.25\n", "1 2 3 4"}) ASSERT_TRUE(out.send(d));
  const auto p = in.poll();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->x_m, 3.0);
  EXPECT_EQ(p->y_m, 4.0);
  EXPECT_EQ(p->yaw_rad, -0.25);
  EXPECT_EQ(in.received(), 5u);
  EXPECT_EQ(in.rejected(), 3u);
  EXPECT_FALSE(in.poll().has_value());
  try {
    UdpPoseInput again("127.0.0.1", port, std::make_unique<TextPoseDecoder>());
    FAIL() << "bound twice";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::link);
    EXPECT_NE(std::string(e.what()).find(std::to_string(port)), std::string::npos);
  }
  EXPECT_THROW(UdpPoseInput("not-an-address", port + 1, std::make_unique<TextPoseDecoder>()), Error);
  EXPECT_FALSE(parse_pose_datagram("1 2 7").has_value());  // yaw beyond 2 pi
}

// NMEA: a sentence with its checksum.
std::string nmea(const std::string& body) {
  char cs[4];
  std::snprintf(cs, sizeof cs, "%02X", nmea_checksum(body));
  return "$" + body + "*" + cs + "\r\n";
}

// ddmm.mmmmmmm / dddmm.mmmmmmm of a signed angle.
std::string dm(double deg, int degree_digits) {
  const double a = std::abs(deg);
  const double d = std::floor(a);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%0*d%011.8f", degree_digits, static_cast<int>(d), (a - d) * 60.0);
  return buf;
}

// A receiver's GGA and HDT 12 m east and 5 m north of the plan's origin,
// heading 30 deg (clockwise from north): the pose (12, 5) with yaw 60 deg,
// to the millimetre; a bad checksum, a position without a fix, or one
// without a heading gives none.
TEST(PoseInput, EndpointsAndFormatsFromText) {
  const UdpEndpoint local = parse_udp_endpoint("5600");
  EXPECT_EQ(local.host, "127.0.0.1");
  EXPECT_EQ(local.port, 5600);
  const UdpEndpoint any = parse_udp_endpoint("0.0.0.0:5601");
  EXPECT_EQ(any.host, "0.0.0.0");
  EXPECT_EQ(any.port, 5601);
  EXPECT_TRUE(local.loopback());
  EXPECT_FALSE(any.loopback());
  EXPECT_TRUE(parse_udp_endpoint("127.3.2.1:9").loopback());
  EXPECT_FALSE(parse_udp_endpoint("192.168.1.20:9").loopback());
  EXPECT_FALSE(parse_udp_endpoint("localhost:9").loopback()) << "names are not resolved: only addresses";
  for (const char* bad : {"", "x", "56o0", "0", "65536", "host:", "-1"}) EXPECT_THROW((void)parse_udp_endpoint(bad), Error) << bad;
  EXPECT_EQ(parse_pose_format("text"), PoseFormat::text);
  EXPECT_EQ(parse_pose_format("nmea"), PoseFormat::nmea);
  EXPECT_FALSE(parse_pose_format("NMEA"));
  EXPECT_THROW((void)make_pose_decoder(PoseFormat::nmea, std::nullopt), Error);
  EXPECT_TRUE(make_pose_decoder(PoseFormat::nmea, maps::GeoOrigin{51.0, 7.0, 0.0}));
  EXPECT_TRUE(make_pose_decoder(PoseFormat::text, std::nullopt)->feed("1 2 0.5"));
}

TEST(PoseInput, NmeaGgaAndHdtBecomeAPoseInThePlansFrame) {
  const maps::GeoOrigin origin{-33.8688, 151.2093, 0.0};
  const maps::LocalProjection proj(origin);
  const maps::GeoOrigin at = proj.to_wgs84({12.0, 5.0});
  const std::string gga = "GNGGA,123519.00," + dm(at.lat_deg, 2) + "," + (at.lat_deg < 0 ? "S" : "N") + "," + dm(at.lon_deg, 3) + "," +
                          (at.lon_deg < 0 ? "W" : "E") + ",4,14,0.7,45.0,M,20.0,M,1.0,0001";
  NmeaPoseDecoder d(origin);
  EXPECT_FALSE(d.feed(nmea(gga)).has_value());  // no heading yet
  const auto p = d.feed(nmea("GNHDT,30.000,T") + nmea("GNVTG,30.0,T,,M,0.5,N,0.9,K,A") + nmea(gga));
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x_m, 12.0, 1e-3);
  EXPECT_NEAR(p->y_m, 5.0, 1e-3);
  EXPECT_NEAR(p->yaw_rad, deg_to_rad(60.0), 1e-9);
  EXPECT_EQ(d.last_fix_quality(), 4);
  EXPECT_EQ(d.rejected(), 0u);
  std::string bad = nmea("GNHDT,30.000,T");
  bad[bad.size() - 3] = bad[bad.size() - 3] == '0' ? '1' : '0';  // a checksum digit off
  EXPECT_FALSE(d.feed(bad + nmea(gga)).has_value());
  EXPECT_EQ(d.rejected(), 1u);
  std::string no_fix = gga;
  no_fix.replace(no_fix.find(",4,14,"), 6, ",0,14,");
  EXPECT_FALSE(d.feed(nmea("GNHDT,30.000,T") + nmea(no_fix)).has_value());
  EXPECT_EQ(d.rejected(), 2u);
  EXPECT_FALSE(d.feed("$GNGGA,garbage*00").has_value());
  EXPECT_EQ(d.rejected(), 3u);
  // A fix quality that is not a whole number from 1 to 9 (the pose fuzzer's find: 1e36 overflowed an int).
  for (const char* q : {",1e36,14,", ",10,14,", ",4.5,14,", ",-4,14,"}) {
    std::string odd = gga;
    odd.replace(odd.find(",4,14,"), 6, q);
    EXPECT_FALSE(d.feed(nmea("GNHDT,30.000,T") + nmea(odd)).has_value()) << q;
  }
  EXPECT_EQ(d.rejected(), 7u);
  EXPECT_EQ(d.last_fix_quality(), 4);
}

}  // namespace
}  // namespace rowpilot::inputs
