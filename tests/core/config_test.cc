// Tests of the generic config machinery: overrides, JSON round trip, and errors naming the key.
#include "harmodt/core/config.h"

#include <gtest/gtest.h>

namespace harmodt::core {
namespace {

struct DemoConfig {
  int layers = 3;
  double lr = 1e-4;
  bool flag = false;
  std::string name = "x";
  std::vector<int> ids = {1, 2};
  template <class V>
  void Visit(V& v) {
    v("layers", layers, "number of layers");
    v("lr", lr, "learning rate");
    v("flag", flag, "a flag");
    v("name", name, "a name");
    v("ids", ids, "a list");
  }
};

TEST(Config, SetParsesEachType) {
  DemoConfig c;
  EXPECT_TRUE(GroupSet("demo", c, "layers", "6"));
  EXPECT_TRUE(GroupSet("demo", c, "lr", "3e-4"));
  EXPECT_TRUE(GroupSet("demo", c, "flag", "true"));
  EXPECT_TRUE(GroupSet("demo", c, "name", "paper"));
  EXPECT_TRUE(GroupSet("demo", c, "ids", "2,7,15"));
  EXPECT_FALSE(GroupSet("demo", c, "nope", "1"));
  EXPECT_EQ(c.layers, 6);
  EXPECT_DOUBLE_EQ(c.lr, 3e-4);
  EXPECT_TRUE(c.flag);
  EXPECT_EQ(c.name, "paper");
  EXPECT_EQ(c.ids, (std::vector<int>{2, 7, 15}));
  EXPECT_TRUE(GroupSet("demo", c, "ids", ""));  // an empty list
  EXPECT_TRUE(c.ids.empty());
}

TEST(Config, ListRefusesEmptyItemsNamingTheKey) {  // as every other list (core::SplitList)
  DemoConfig c;
  for (const char* bad : {"2,,7", ",2", "2,"}) {
    try {
      GroupSet("demo", c, "ids", bad);
      FAIL() << bad;
    } catch (const UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("demo.ids"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("empty item"), std::string::npos) << e.what();
    }
  }
}

TEST(Config, IntegerAcceptsScientificButNotFractions) {
  DemoConfig c;
  GroupSet("demo", c, "layers", "1e3");
  EXPECT_EQ(c.layers, 1000);
  EXPECT_THROW(GroupSet("demo", c, "layers", "1.5"), UsageError);
  EXPECT_THROW(GroupSet("demo", c, "layers", "abc"), UsageError);
}

TEST(Config, BadValueNamesTheKey) {
  DemoConfig c;
  try {
    GroupSet("demo", c, "lr", "fast");
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("demo.lr"), std::string::npos) << e.what();
  }
}

TEST(Config, JsonRoundTripAndUnknownKey) {
  DemoConfig a;
  a.layers = 9;
  a.name = "q";
  auto j = GroupToJson(a);
  DemoConfig b;
  GroupFromJson("demo", j, b);
  EXPECT_EQ(b.layers, 9);
  EXPECT_EQ(b.name, "q");
  j["typo"] = 1;
  try {
    GroupFromJson("demo", j, b);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("demo.typo"), std::string::npos);
  }
}

TEST(Config, ParseOverride) {
  auto o = ParseOverride("model.preset=small");
  EXPECT_EQ(o.group, "model");
  EXPECT_EQ(o.name, "preset");
  EXPECT_EQ(o.value, "small");
  EXPECT_THROW(ParseOverride("preset=small"), UsageError);
  EXPECT_THROW(ParseOverride("model.preset"), UsageError);
}

}  // namespace
}  // namespace harmodt::core
