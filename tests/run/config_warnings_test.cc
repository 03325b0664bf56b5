// Settings that are valid but waste a run are named in warnings (the defaults of a short run); and
// train.precision's values and the settings it needs are refused by name.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "harmodt/core/error.h"
#include "harmodt/run/config.h"

namespace harmodt::run {
namespace {

TEST(ConfigWarnings, ShortRunWithPaperDefaultsIsWarnedAbout) {
  RunConfig c;  // train.steps 2000, train.warmup 10000, masks.interval 5000
  c.method = "harmodt-f";
  auto w = c.Warnings();
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NE(w[0].find("train.warmup 10000 is longer than train.steps 2000"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("2.00e-05"), std::string::npos) << w[0];  // lr 1e-4 * 2000 / 10000
  EXPECT_NE(w[1].find("masks.interval 5000"), std::string::npos) << w[1];
  c.method = "harmodt-r";  // fixed masks: no update to miss
  EXPECT_EQ(c.Warnings().size(), 1u);
  c.train.warmup = 200;
  c.masks.interval = 500;
  c.method = "harmodt-m";
  EXPECT_TRUE(c.Warnings().empty());
}

TEST(ConfigDefaults, WarmupAndMaskIntervalFollowTheStepsUnlessGiven) {
  RunConfig c;  // as `harmodt train` with no settings: 2000 steps
  c.FollowSteps();
  EXPECT_EQ(c.train.warmup, 200);
  EXPECT_EQ(c.masks.interval, 200);
  EXPECT_TRUE(c.Warnings().empty());  // the default HarmoDT-F run updates its masks

  RunConfig set;  // given values stay, as the studies' configs set them
  set.ApplyOverrides({"train.warmup=10000", "train.steps=500"});
  set.ApplyJson(nlohmann::json::parse(R"({"masks": {"interval": 5000}})"));
  set.FollowSteps();
  EXPECT_EQ(set.train.warmup, 10000);
  EXPECT_EQ(set.masks.interval, 5000);
  EXPECT_EQ(set.Warnings().size(), 2u);

  RunConfig one;
  one.train.steps = 5;
  one.FollowSteps();
  EXPECT_EQ(one.train.warmup, 0);
  EXPECT_EQ(one.masks.interval, 1);

  RunConfig resumed;  // a run trained with other values resumes with them
  resumed.train.warmup = 123, resumed.masks.interval = 45;
  RunConfig again;
  again.train.steps = 4000;
  again.FollowSteps(&resumed);
  EXPECT_EQ(again.train.warmup, 123);
  EXPECT_EQ(again.masks.interval, 45);
}

// What() of the UsageError Validate throws for these overrides ("" when valid).
std::string RefusalOf(const std::string& method, const std::vector<std::string>& sets) {
  RunConfig c;
  c.method = method;
  c.ApplyOverrides(sets);
  try {
    c.Validate();
  } catch (const core::UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigPrecision, Bf16NeedsTheFusedCpuBlocksAndAKnownValue) {
  EXPECT_EQ(RefusalOf("harmodt-f", {"train.precision=bf16"}), "");
  EXPECT_EQ(RefusalOf("prompt-dt", {"train.precision=fp32", "train.kernels=libtorch"}), "");
  EXPECT_NE(RefusalOf("harmodt-f", {"train.precision=fp16"}).find("train.precision 'fp16'"),
            std::string::npos);
  EXPECT_NE(RefusalOf("harmodt-f", {"train.precision=bf16", "train.kernels=libtorch"})
                .find("train.kernels = fused"),
            std::string::npos);
  EXPECT_NE(RefusalOf("harmodt-f", {"train.precision=bf16", "train.device=cuda"}).find("train.device = cpu"),
            std::string::npos);
  EXPECT_NE(RefusalOf("mtiql", {"train.precision=bf16"}).find("mtiql"), std::string::npos);
}

}  // namespace
}  // namespace harmodt::run
