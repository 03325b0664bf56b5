// The report's statistics: mean, population std, the two-way and pair bootstrap intervals, their
// p-values and round-off tolerance, the Holm adjustment and the Mantel test.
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
  const Interval ci = TwoWayBootstrap({{0.2, 0.2, 0.2}, {0.2, 0.2, 0.2}}, 500, 3);
  EXPECT_DOUBLE_EQ(ci.estimate, 0.2);
  EXPECT_NEAR(ci.lo, 0.2, 1e-12);
  EXPECT_NEAR(ci.hi, 0.2, 1e-12);
  EXPECT_TRUE(ci.Resolved());
}

TEST(Bootstrap, TwoTasksGiveTheEnumeratedPercentiles) {
  // One seed, tasks {0, 1}: a resample's mean is 0, 0.5 or 1 with probability 1/4, 1/2, 1/4, so the
  // 2.5% and 97.5% percentiles are 0 and 1, and about half of the resamples are 0.5.
  const Interval ci = TwoWayBootstrap({{0.0, 1.0}}, 20000, 11);
  EXPECT_DOUBLE_EQ(ci.estimate, 0.5);
  EXPECT_DOUBLE_EQ(ci.lo, 0.0);
  EXPECT_DOUBLE_EQ(ci.hi, 1.0);
  EXPECT_FALSE(ci.Resolved());
  // 40% interval: the 30% and 70% percentiles are 0.5 (P(mean <= 0) = 0.25, P(mean <= 0.5) = 0.75).
  const Interval narrow = TwoWayBootstrap({{0.0, 1.0}}, 20000, 11, 0.4);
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
  const Interval a = TwoWayBootstrap(clear), b = TwoWayBootstrap(noise);
  EXPECT_TRUE(a.Resolved());
  EXPECT_GT(a.lo, 0.2);
  EXPECT_FALSE(b.Resolved());
  EXPECT_LT(b.lo, 0.0);
  EXPECT_GT(b.hi, 0.0);
  // Deterministic in the seed.
  const Interval a2 = TwoWayBootstrap(clear);
  EXPECT_EQ(a.lo, a2.lo);
  EXPECT_EQ(a.hi, a2.hi);
}

TEST(Bootstrap, RefusesEmptyAndRaggedGrids) {
  EXPECT_THROW(TwoWayBootstrap({}), core::UsageError);
  EXPECT_THROW(TwoWayBootstrap({{1, 2}, {1}}), core::UsageError);
  EXPECT_THROW(PairBootstrap({}), core::UsageError);
  EXPECT_THROW(PairBootstrap({{1, 2}, {1}}), core::UsageError);
}

TEST(Bootstrap, TwoWayAndPairBootstrapsDifferWhereSeedsDiffer) {
  // Two seeds, each the same on both tasks: +1 and -1. The two-way bootstrap draws seeds, so a
  // resample's mean is +1, 0 or -1 with probability 1/4, 1/2, 1/4: its 80% interval is [-1, +1]. The
  // pair bootstrap draws 4 of the 4 cells, so the mean is (k - (4 - k)) / 4 with k ~ Binomial(4, 1/2):
  // -1, -0.5, 0, 0.5, 1 with probability 1, 4, 6, 4, 1 sixteenths, and its 80% interval is [-0.5, 0.5].
  const std::vector<std::vector<double>> diff = {{1.0, 1.0}, {-1.0, -1.0}};
  const Interval two = TwoWayBootstrap(diff, 20000, 5, 0.8), pair = PairBootstrap(diff, 20000, 5, 0.8);
  EXPECT_DOUBLE_EQ(two.estimate, 0.0);
  EXPECT_DOUBLE_EQ(pair.estimate, 0.0);
  EXPECT_DOUBLE_EQ(two.lo, -1.0);
  EXPECT_DOUBLE_EQ(two.hi, 1.0);
  EXPECT_DOUBLE_EQ(pair.lo, -0.5);
  EXPECT_DOUBLE_EQ(pair.hi, 0.5);
  // p: 2 min(P(mean <= 0), P(mean >= 0)) = 2 x 3/4, capped at 1; for the pair bootstrap 2 x 11/16.
  EXPECT_DOUBLE_EQ(two.p, 1.0);
  EXPECT_DOUBLE_EQ(pair.p, 1.0);
}

TEST(Bootstrap, PValueOfTwoTasksIsTheEnumeratedShare) {
  // One seed, tasks {0, 1}: P(mean <= 0) = 1/4 (both draws 0) and P(mean >= 0) = 1, so p = 2 x 1/4.
  const Interval ci = TwoWayBootstrap({{0.0, 1.0}}, 40000, 2);
  EXPECT_NEAR(ci.p, 0.5, 0.02);
  // A shift of +1 on both tasks: no resample reaches 0, p = 0.
  EXPECT_DOUBLE_EQ(TwoWayBootstrap({{1.0, 2.0}}, 1000, 2).p, 0.0);
}

TEST(Bootstrap, RoundOffIsNotResolved) {
  // Every difference is round-off: the interval excludes 0 only by 1e-18-sized amounts.
  const std::vector<std::vector<double>> tiny = {{1e-18, 3e-18}, {2e-18, 5e-18}};
  const Interval ci = TwoWayBootstrap(tiny, 2000, 1);
  EXPECT_GT(ci.lo, 0.0);  // the raw interval does exclude 0 ...
  EXPECT_DOUBLE_EQ(ci.tolerance, kRoundOff);
  EXPECT_FALSE(ci.Resolved());  // ... but not by more than round-off
  EXPECT_DOUBLE_EQ(ci.p, 1.0);  // every resample is 0 within the tolerance
  // The tolerance scales with the data: returns in the thousands.
  const Interval big = TwoWayBootstrap({{2000.0, -4000.0}}, 100, 1);
  EXPECT_DOUBLE_EQ(big.tolerance, 4000.0 * kRoundOff);
  // A real difference of 1e-6 on success rates is resolved.
  EXPECT_TRUE(TwoWayBootstrap({{1e-6, 1e-6}}, 100, 1).Resolved());
}

TEST(Holm, HandComputedAdjustment) {
  // m = 4, sorted 0.005, 0.01, 0.03, 0.04 -> 4 x 0.005 = 0.02; max(0.02, 3 x 0.01) = 0.03;
  // max(0.03, 2 x 0.03) = 0.06; max(0.06, 1 x 0.04) = 0.06. Back in the input order:
  const std::vector<double> adj = HolmAdjust({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(adj.size(), 4u);
  EXPECT_DOUBLE_EQ(adj[0], 0.03);
  EXPECT_DOUBLE_EQ(adj[1], 0.06);
  EXPECT_DOUBLE_EQ(adj[2], 0.06);
  EXPECT_DOUBLE_EQ(adj[3], 0.02);
  // Capped at 1, and monotone: 2 x 0.5 = 1, then max(1, 0.9) = 1.
  const std::vector<double> capped = HolmAdjust({0.9, 0.5});
  EXPECT_DOUBLE_EQ(capped[0], 1.0);
  EXPECT_DOUBLE_EQ(capped[1], 1.0);
  // One comparison: unchanged.
  EXPECT_DOUBLE_EQ(HolmAdjust({0.04})[0], 0.04);
  EXPECT_TRUE(HolmAdjust({}).empty());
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
