// The shared command-line parsers (core/text.h), the JSON-lines reader (core/jsonl.h) and the
// statistics (core/stats.h): hand-computed cases and the messages that name the flag.
#include "harmodt/core/text.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "harmodt/core/error.h"
#include "harmodt/core/jsonl.h"
#include "harmodt/core/stats.h"
#include "support/temp_dir.h"

namespace harmodt::core {
namespace {

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(Text, SplitListRefusesEmptyItems) {
  EXPECT_EQ(SplitList("a,b,c", "--x"), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(SplitList("one", "--x"), (std::vector<std::string>{"one"}));
  EXPECT_TRUE(SplitList("", "--x").empty());
  for (const char* bad : {"a,,b", "a,", ",a", ","}) {
    const std::string m = Message([&] { SplitList(bad, "--tasks"); });
    EXPECT_NE(m.find("--tasks"), std::string::npos) << bad;
    EXPECT_NE(m.find("empty item"), std::string::npos) << bad;
  }
}

TEST(Text, ParseSeedsAcceptsDistinctNonNegativeIntegers) {
  EXPECT_EQ(ParseSeeds("0,1,2"), (std::vector<uint64_t>{0, 1, 2}));
  EXPECT_EQ(ParseSeeds("9223372036854775807"), (std::vector<uint64_t>{9223372036854775807ull}));
  EXPECT_NE(Message([] { ParseSeeds("1,2,1"); }).find("seed 1 repeats"), std::string::npos);
  EXPECT_NE(Message([] { ParseSeeds("-1"); }).find("'-1' is not a non-negative integer"), std::string::npos);
  EXPECT_NE(Message([] { ParseSeeds("1.5", "--seed-list"); }).find("--seed-list"), std::string::npos);
  EXPECT_NE(Message([] { ParseSeeds("9223372036854775808"); }).find("is above"), std::string::npos);
  EXPECT_NE(Message([] { ParseSeeds(""); }).find("at least one seed"), std::string::npos);
}

TEST(Stats, MeanAndPopulationStd) {
  EXPECT_DOUBLE_EQ(Mean({1, 2, 3, 6}), 3.0);
  EXPECT_DOUBLE_EQ(Std({1, 2, 3, 6}), std::sqrt((4.0 + 1 + 0 + 9) / 4));  // divides by n
  EXPECT_DOUBLE_EQ(Std({5}), 0.0);
  EXPECT_TRUE(std::isnan(Mean({})));
  EXPECT_TRUE(std::isnan(Std({})));
}

TEST(Jsonl, SkipsLinesThatAreNotObjects) {
  const std::string p = harmodt::testing::FreshTempDir("m.jsonl");
  std::ofstream(p) << "{\"step\":1}\n\n[1,2]\n{\"step\":2,\"x\":0.5}\n{\"step\":3,\"x\":";  // torn last line
  std::vector<int> steps;
  ForEachJsonLine(p, [&](const nlohmann::json& j) { steps.push_back(j["step"].get<int>()); });
  EXPECT_EQ(steps, (std::vector<int>{1, 2}));
  int n = 0;
  ForEachJsonLine(p + ".missing", [&](const nlohmann::json&) { ++n; });
  EXPECT_EQ(n, 0);
}

TEST(Text, CountPutsTheNounInTheRightNumber) {
  EXPECT_EQ(Count(1, "head"), "1 head");
  EXPECT_EQ(Count(8, "head"), "8 heads");
  EXPECT_EQ(Count(0, "seed"), "0 seeds");
}

}  // namespace
}  // namespace harmodt::core
