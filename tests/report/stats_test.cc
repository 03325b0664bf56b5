// The report's statistics: mean, population std, and the paired bootstrap interval.
#include "harmodt/report/stats.h"

#include <gtest/gtest.h>

#include <cmath>

#include "harmodt/core/error.h"

namespace harmodt::report {
namespace {

TEST(Stats, MeanAndPopulationStd) {
  EXPECT_DOUBLE_EQ(Mean({1, 2, 3, 6}), 3.0);
  EXPECT_DOUBLE_EQ(Std({1, 2, 3, 6}), std::sqrt((4 + 1 + 0 + 9) / 4.0));
  EXPECT_TRUE(std::isnan(Mean({})));
}

TEST(Bootstrap, ConstantDifferenceHasAPointInterval) {
  const Interval ci = PairedBootstrap({{0.2, 0.2, 0.2}, {0.2, 0.2, 0.2}}, 500, 3);
  EXPECT_DOUBLE_EQ(ci.estimate, 0.2);
  EXPECT_NEAR(ci.lo, 0.2, 1e-12);
  EXPECT_NEAR(ci.hi, 0.2, 1e-12);
  EXPECT_TRUE(ci.Resolved());
}

TEST(Bootstrap, TwoTasksGiveTheEnumeratedPercentiles) {
  // One seed, tasks {0, 1}: a resample's mean is 0, 0.5 or 1 with probability 1/4, 1/2, 1/4, so the
  // 2.5% and 97.5% percentiles are 0 and 1, and about half of the resamples are 0.5.
  const Interval ci = PairedBootstrap({{0.0, 1.0}}, 20000, 11);
  EXPECT_DOUBLE_EQ(ci.estimate, 0.5);
  EXPECT_DOUBLE_EQ(ci.lo, 0.0);
  EXPECT_DOUBLE_EQ(ci.hi, 1.0);
  EXPECT_FALSE(ci.Resolved());
  // 40% interval: the 30% and 70% percentiles are 0.5 (P(mean <= 0) = 0.25, P(mean <= 0.5) = 0.75).
  const Interval narrow = PairedBootstrap({{0.0, 1.0}}, 20000, 11, 0.4);
  EXPECT_DOUBLE_EQ(narrow.lo, 0.5);
  EXPECT_DOUBLE_EQ(narrow.hi, 0.5);
}

TEST(Bootstrap, ResolvesAClearEffectAndNotNoise) {
  // 3 seeds x 10 tasks: a shift of +0.3 with small noise is resolved; zero-mean noise is not.
  std::vector<std::vector<double>> clear(3, std::vector<double>(10)), noise = clear;
  for (int s = 0; s < 3; ++s)
    for (int t = 0; t < 10; ++t) {
      const double e = ((s * 7 + t * 3) % 5 - 2) * 0.05;  // in [-0.1, 0.1]
      clear[s][t] = 0.3 + e;
      noise[s][t] = (t % 2 ? 1 : -1) * 0.4 + e;
    }
  const Interval a = PairedBootstrap(clear), b = PairedBootstrap(noise);
  EXPECT_TRUE(a.Resolved());
  EXPECT_GT(a.lo, 0.2);
  EXPECT_FALSE(b.Resolved());
  EXPECT_LT(b.lo, 0.0);
  EXPECT_GT(b.hi, 0.0);
  // Deterministic in the seed.
  const Interval a2 = PairedBootstrap(clear);
  EXPECT_EQ(a.lo, a2.lo);
  EXPECT_EQ(a.hi, a2.hi);
}

TEST(Bootstrap, RefusesEmptyAndRaggedGrids) {
  EXPECT_THROW(PairedBootstrap({}), core::UsageError);
  EXPECT_THROW(PairedBootstrap({{1, 2}, {1}}), core::UsageError);
}

}  // namespace
}  // namespace harmodt::report
