// Harmony metrics (paper Definitions 3.1 and 3.2). For task gradients g_i (masked gradients
// g_bar_i under masked training, dense ones otherwise) and g_hat = mean_i g_i, the averaged harmony
// score is the mean over tasks i and weights j of g_ij g_hat_j / (|g_ij| |g_hat_j|), i.e. of the
// sign agreement, in [-1, 1]. Terms where g_ij or g_hat_j is exactly zero are 0/0 and are left out
// of both the sum and the count (under masks this skips the entries outside M_i).
#pragma once
#include <cstdint>
#include <vector>

#include "harmodt/masks/select.h"  // MeanGradient

namespace harmodt::masks {

struct HarmonyResult {
  double averaged = 0;           // Definition 3.2 over all tasks
  std::vector<double> per_task;  // the same average for each task
  double defined_fraction = 0;   // share of (i, j) terms that were defined
};

// g: [N, n] row-major task gradients.
HarmonyResult HarmonyScore(const float* g, int N, int64_t n);

// The same in two parts, for tasks sharded across ranks: the sign agreement counts of `rows` task
// rows g against g_hat (agree[r] = sum over defined terms of +1 / -1, defined[r] = their count),
// then the result from every task's counts, added over the shards.
void HarmonyCounts(const float* g, int rows, int64_t n, const float* g_hat, int64_t* agree, int64_t* defined);
HarmonyResult HarmonyFromCounts(const int64_t* agree, const int64_t* defined, int N, int64_t n);

}  // namespace harmodt::masks
