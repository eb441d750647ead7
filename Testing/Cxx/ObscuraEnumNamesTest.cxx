// SPDX-License-Identifier: BSD-3-Clause
// EnumNames: a name parses to its value and back, and any other text is one error line naming every value.
#include "obscuraEnumNames.h"
#include <gtest/gtest.h>

namespace
{
enum class Fruit
{
  Apple,
  Pear,
  Plum
};
} // namespace

namespace obscura
{
template <>
struct EnumNames<Fruit>
{
  static constexpr EnumName<Fruit> entries[] = { { Fruit::Apple, "apple" },
                                                 { Fruit::Pear, "pear" },
                                                 { Fruit::Plum, "plum" } };
};
} // namespace obscura

TEST(EnumNames, EveryNameParsesToItsValueAndBack)
{
  for (Fruit f : { Fruit::Apple, Fruit::Pear, Fruit::Plum })
    EXPECT_EQ(obscura::ParseEnum<Fruit>(obscura::NameOf(f), "basket.json", "fruit"), f);
  EXPECT_EQ(obscura::NamesOf<Fruit>(), (std::vector<std::string>{ "apple", "pear", "plum" }));
}

TEST(EnumNames, AnyOtherTextIsOneLineNamingEveryValue)
{
  for (const char * bad : { "", "Apple", "apple ", "fig" })
  {
    try
    {
      obscura::ParseEnum<Fruit>(bad, "basket.json", "fruit");
      ADD_FAILURE() << "'" << bad << "' parsed";
    }
    catch (const obscura::Error & e)
    {
      EXPECT_EQ(std::string(e.what()),
                std::string("basket.json: fruit must be apple, pear or plum, not '") + bad + "'");
    }
  }
}
