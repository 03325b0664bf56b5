// Statistics for the report: means, population standard deviations, bootstrap confidence intervals
// of a difference between two methods, the Holm adjustment and the Mantel test. Torch-free.
#pragma once
#include <cstdint>
#include <vector>

#include "harmodt/core/stats.h"

namespace harmodt::report {

using core::Mean;  // NaN when empty
using core::Std;   // population std (divides by n); NaN when empty

// A bootstrap estimate: the observed mean difference, its percentile confidence interval and the
// two-sided bootstrap p-value. Differences within `tolerance` of 0 are round-off, not a sign.
struct Interval {
  double estimate = 0, lo = 0, hi = 0;
  double level = 0.95;
  int resamples = 0;
  // 2 min(share of resampled means <= 0, share >= 0), capped at 1 (means within `tolerance` of 0
  // count on both sides): the smallest 1 - level at which the percentile interval reaches 0.
  double p = 1;
  double tolerance = 0;  // kRoundOff x the largest |difference| (at least kRoundOff)
  // The interval excludes zero by more than round-off.
  bool Resolved() const { return lo > tolerance || hi < -tolerance; }
};

// The relative size of round-off in a mean of differences: an interval end within kRoundOff x the
// largest |difference| of 0 (e.g. 3.6e-18 for success rates) is 0.
inline constexpr double kRoundOff = 1e-9;

// Two-way bootstrap over seeds and tasks. diff[s][t] is (method - baseline) on training seed s and
// task t, paired by seed index and task. Each resample draws S seeds and, independently, T tasks
// with replacement and averages diff over the S x T grid they span, so both the variation between
// training seeds and the variation between tasks widen the interval. The interval is the
// (1 - level) / 2 and (1 + level) / 2 percentiles of the resampled means. Deterministic in `seed`
// (splitmix64 draws, the same on every platform). UsageError for an empty or ragged grid.
Interval TwoWayBootstrap(const std::vector<std::vector<double>>& diff, int resamples = 10000,
                         uint64_t seed = 0, double level = 0.95);

// The (seed, task)-pair bootstrap: each resample draws S x T cells of diff with replacement, as if
// the pairs were independent. It ignores that the pairs of one seed share a training run, so its
// interval is narrower than the two-way one when seeds differ; the report shows it beside the
// two-way interval once, for comparison. Same conventions as TwoWayBootstrap.
Interval PairBootstrap(const std::vector<std::vector<double>>& diff, int resamples = 10000, uint64_t seed = 0,
                       double level = 0.95);

// Holm's step-down adjustment of m p-values (the family of one report's comparisons to its
// reference method): sorted ascending, p_(i) becomes max over j <= i of min(1, (m - j + 1) p_(j)).
// Returned in the input order. A comparison is Holm-resolved when its adjusted p is below 1 - level.
std::vector<double> HolmAdjust(const std::vector<double>& p);

// The Mantel test of two symmetric [n, n] matrices, e.g. the task masks' pairwise overlap and the
// distance between the tasks' goals: do close tasks share more of their masks?
struct Mantel {
  double r = 0;  // Pearson's correlation over the n (n - 1) / 2 pairs a < b (NaN: a constant matrix)
  double p = 1;  // two-sided permutation p-value
  int64_t permutations = 0;  // relabellings counted, the identity included
  bool exact = false;        // every one of the n! relabellings was counted
};

// r as above; p is the share of relabellings pi of the n tasks (the rows and columns of `y`
// permuted together) whose |r| is at least the observed |r|. Every relabelling is counted when
// n! <= permutations + 1 (exact); otherwise the identity and `permutations` random ones (Fisher-
// Yates on splitmix64 draws from `seed`, the same on every platform). UsageError when n < 3 or a
// matrix is not [n, n].
Mantel MantelTest(const std::vector<double>& x, const std::vector<double>& y, int n, int permutations = 9999,
                  uint64_t seed = 0);

}  // namespace harmodt::report
