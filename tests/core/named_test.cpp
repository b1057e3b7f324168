#include "rowpilot/core/named.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <string>

namespace rowpilot {
namespace {

enum class Colour { red, green, blue };
constexpr std::array<Named<Colour>, 3> kColours{{
    {"red", Colour::red, "warm"},
    {"green", Colour::green, ""},
    {"blue", Colour::blue, "cold"},
}};

TEST(Named, NamesAndValuesComeFromOneTable) {
  static_assert(value_of(kColours, "green") == Colour::green);
  static_assert(name_of(kColours, Colour::blue) == "blue");
  EXPECT_EQ(value_of(kColours, "Green"), std::nullopt) << "names are exact";
  EXPECT_EQ(value_of(kColours, ""), std::nullopt);
  EXPECT_EQ(name_of(kColours, static_cast<Colour>(7)), "?");
  EXPECT_EQ(names_of(kColours), (std::vector<std::string_view>{"red", "green", "blue"}));
  EXPECT_EQ(one_of({"a"}), "a");
  EXPECT_EQ(one_of({"a", "b"}), "a or b");
  EXPECT_EQ(described(kColours), "red (warm), green or blue (cold)");
  EXPECT_EQ(value_named(kColours, "red", "--colour"), Colour::red);
  EXPECT_THAT([] { (void)value_named(kColours, "pink", "--colour"); },
              testing::ThrowsMessage<Error>(testing::StrEq("--colour: 'pink' is not red, green or blue")));
  for (const auto& n : kColours) EXPECT_EQ(value_of(kColours, name_of(kColours, n.value)), n.value) << n.name;
}

}  // namespace
}  // namespace rowpilot
