// Settings that are valid but waste a run are named in warnings (the defaults of a short run).
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace harmodt::run
