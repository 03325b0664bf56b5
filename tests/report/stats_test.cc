// The report's statistics: mean, population std, the paired bootstrap interval and the Mantel test.
#include "harmodt/report/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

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

// Symmetric [n, n] matrix with m[a][b] = f(a, b) for a < b.
std::vector<double> Sym(int n, const std::function<double(int, int)>& f) {
  std::vector<double> m(size_t(n) * n, 0.0);
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) m[size_t(a) * n + b] = m[size_t(b) * n + a] = f(a, b);
  return m;
}

TEST(Mantel, ThreeTasksEnumerateTheSixRelabellings) {
  // Pairs (0,1), (0,2), (1,2): x = 1, 2, 3 and y = 1, 2, 4. By hand: xc = (-1, 0, 1), yc = (-4, -1, 5) / 3,
  // r = 3 / (sqrt(2) sqrt(42) / 3) = 9 / sqrt(84). The 6 relabellings permute the 3 pairs every way:
  // |r| = 9, 6, 3 (each twice) / sqrt(84), so 2 of 6 reach the observed |r|.
  const std::vector<double> x = Sym(3, [](int a, int b) { return a + b; });
  const double yv[3][3] = {{0, 1, 2}, {1, 0, 4}, {2, 4, 0}};
  const std::vector<double> y = Sym(3, [&](int a, int b) { return yv[a][b]; });
  const Mantel m = MantelTest(x, y, 3);
  EXPECT_NEAR(m.r, 9 / std::sqrt(84.0), 1e-12);
  EXPECT_TRUE(m.exact);
  EXPECT_EQ(m.permutations, 6);
  EXPECT_DOUBLE_EQ(m.p, 2.0 / 6.0);
}

TEST(Mantel, FourTasksOnALineOnlyTheTwoIsometriesReachMinusOne) {
  // Overlap falls with the distance |a - b| of 4 tasks on a line: r = -1. Of the 24 relabellings only
  // the identity and the reversal keep every distance, so p = 2 / 24.
  const std::vector<double> dist = Sym(4, [](int a, int b) { return std::abs(a - b); });
  const std::vector<double> overlap = Sym(4, [](int a, int b) { return 0.9 - 0.1 * std::abs(a - b); });
  const Mantel m = MantelTest(overlap, dist, 4);
  EXPECT_NEAR(m.r, -1.0, 1e-12);
  EXPECT_EQ(m.permutations, 24);
  EXPECT_DOUBLE_EQ(m.p, 2.0 / 24.0);
}

TEST(Mantel, SampledRelabellingsFindAClearRelationAndAreDeterministic) {
  // 12 tasks (12! relabellings): 999 random ones plus the identity. A clear relation gives the smallest
  // possible p, 1 / 1000; a matrix constant over the pairs has no r.
  const int n = 12;
  const std::vector<double> dist = Sym(n, [](int a, int b) { return std::abs(a - b); });
  const std::vector<double> overlap =
      Sym(n, [](int a, int b) { return 0.7 - 0.01 * std::abs(a - b) + 0.002 * ((a * 5 + b * 3) % 4); });
  const Mantel m = MantelTest(overlap, dist, n, 999, 5);
  EXPECT_FALSE(m.exact);
  EXPECT_EQ(m.permutations, 1000);
  EXPECT_LT(m.r, -0.9);
  EXPECT_DOUBLE_EQ(m.p, 1.0 / 1000.0);
  EXPECT_EQ(MantelTest(overlap, dist, n, 999, 5).p, m.p);
  const Mantel flat = MantelTest(Sym(n, [](int, int) { return 0.5; }), dist, n, 99);
  EXPECT_TRUE(std::isnan(flat.r));
  EXPECT_EQ(flat.p, 1.0);
  // Only the pair (0, 1) is marked: a relabelling's |r| depends only on the distance d of the pair that
  // it moves there. The mean distance over the 66 pairs is 286 / 66 = 4.33 and the observed pair has
  // d = 1, so |r| is reached when |d - 4.33| >= 3.33: d = 1 (11 pairs) or d >= 8 (4 + 3 + 2 + 1), and
  // the exact p is 21 / 66; 9999 sampled relabellings estimate it within a few thousandths.
  const std::vector<double> one = Sym(n, [](int a, int b) { return a == 0 && b == 1 ? 1.0 : 0.0; });
  const Mantel weak = MantelTest(one, dist, n, 9999, 7);
  EXPECT_LT(weak.r, 0);
  EXPECT_NEAR(weak.p, 21.0 / 66.0, 0.02);
}

TEST(Mantel, RefusesTooFewTasksAndWrongSizes) {
  EXPECT_THROW(MantelTest({0, 1, 1, 0}, {0, 1, 1, 0}, 2), core::UsageError);
  EXPECT_THROW(MantelTest(std::vector<double>(9), std::vector<double>(8), 3), core::UsageError);
}

}  // namespace
}  // namespace harmodt::report
