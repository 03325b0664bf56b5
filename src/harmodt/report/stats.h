// Statistics for the report: means, population standard deviations and the paired bootstrap
// confidence interval of a difference between two methods (issue 11). Torch-free.
#pragma once
#include <cstdint>
#include <vector>

#include "harmodt/core/stats.h"

namespace harmodt::report {

using core::Mean;  // NaN when empty
using core::Std;   // population std (divides by n); NaN when empty

// A bootstrap estimate: the observed mean difference and its percentile confidence interval.
struct Interval {
  double estimate = 0, lo = 0, hi = 0;
  double level = 0.95;
  int resamples = 0;
  // The interval excludes zero.
  bool Resolved() const { return lo > 0 || hi < 0; }
};

// Paired bootstrap over seeds and tasks. diff[s][t] is (method - baseline) on training seed s and
// task t, paired by seed index and task. Each resample draws S seeds and T tasks with replacement
// (two-level: both sources of variation) and averages diff over the drawn grid; the interval is the
// (1 - level) / 2 and (1 + level) / 2 percentiles of the resampled means. Deterministic in `seed`
// (splitmix64 draws, the same on every platform). UsageError for an empty or ragged grid.
Interval PairedBootstrap(const std::vector<std::vector<double>>& diff, int resamples = 10000,
                         uint64_t seed = 0, double level = 0.95);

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
