#include "rowpilot/core/error.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace rowpilot {
namespace {

using testing::StrEq;
using testing::ThrowsMessage;

TEST(Error, RespelledNamesEveryOptionKeyAsTheFrontEndDoes) {
  const Error e(ErrorKind::infeasible, "A.x too small; raise A.x or set B.limits.y (A.x)", {"A.x", "B.limits.y"});
  const Error cli = e.respelled([](std::string_view key) { return "--" + std::string(option_member(key)); });
  EXPECT_STREQ(cli.what(), "--x too small; raise --x or set --y (--x)");
  EXPECT_EQ(cli.kind(), ErrorKind::infeasible);
  EXPECT_EQ(cli.options(), e.options());
  // A key the front end does not know keeps the library's name.
  const Error kept = e.respelled([](std::string_view key) { return key == "A.x" ? std::string("x=") : std::string(); });
  EXPECT_STREQ(kept.what(), "x= too small; raise x= or set B.limits.y (x=)");
  // A spelling that contains its key does not loop.
  EXPECT_STREQ(e.respelled([](std::string_view key) { return "[" + std::string(key) + "]"; }).what(),
               "[A.x] too small; raise [A.x] or set [B.limits.y] ([A.x])");
  EXPECT_EQ(e.with_context("f.json").options(), e.options());
}

TEST(Error, OptionMemberIsTheLastPartOfTheKey) {
  EXPECT_EQ(option_member("PlanOptions::time_limit_s"), "time_limit_s");
  EXPECT_EQ(option_member("PlanOptions::limits.transit_speed_mps"), "transit_speed_mps");
  EXPECT_EQ(option_member("seed"), "seed");
}

TEST(Error, RequireOptionInStatesTheRangeAndRefusesNaN) {
  EXPECT_NO_THROW(require_option_in("k", 20.0, 0.0, 20.0, true, "m/s"));
  EXPECT_NO_THROW(require_option_in("k", 0.0, 0.0, 1e8, false, "checks"));
  EXPECT_THAT([] { require_option_in("k", 0.0, 0.0, 20.0, true, "m/s"); }, ThrowsMessage<Error>(StrEq("k must be in (0, 20] m/s")));
  EXPECT_THAT([] { require_option_in("k", -1.0, 0.0, 1e8, false, "checks", "0: none"); },
              ThrowsMessage<Error>(StrEq("k must be in [0, 100000000] checks (0: none)")));
  EXPECT_THAT([] { require_option_in("k", std::nan(""), 0.0, 0.5, false, ""); }, ThrowsMessage<Error>(StrEq("k must be in [0, 0.5]")));
  EXPECT_THAT([] { require_option_in("k", std::numeric_limits<double>::infinity(), 0.0, 1.0, false, "m"); },
              ThrowsMessage<Error>(StrEq("k must be in [0, 1] m")));
  try {
    require_option_in("PlanOptions::lane_speed_mps", 30.0, 0.0, 20.0, true, "m/s");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_EQ(e.options(), std::vector<std::string>{"PlanOptions::lane_speed_mps"});
  }
}

}  // namespace
}  // namespace rowpilot
