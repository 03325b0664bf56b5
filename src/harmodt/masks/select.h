// Partial selection for the mask update (Algorithm 2): the k entries with the smallest score among
// the entries of a packed mask row whose bit equals `want`, without n-sized temporaries. Scores are
// computed in blocks of 64 by vectorised loops (select.cc); a bounded max-heap per fixed chunk keeps
// the best k, chunks are merged at the end. Ordering is by (score, index), NaN scores count as
// +inf, so the result is deterministic and independent of the thread count.
#pragma once
#include <cstdint>
#include <vector>

namespace harmodt::masks {

// The score of entry j, by kind:
//   kHarmonyMagnitude: w * g_bar[j] * g_hat[j] + lambda * |theta[j]|  (eq. 11, HarmoDT-M)
//   kHarmonyFisher:    w * g_bar[j] * g_hat[j] + lambda * g_bar[j]^2   (eq. 11, HarmoDT-F; the paper
//                      form's 1 / L_i^2 of (g_bar / L_i)^2 is part of lambda)
//   kNegAgreement:     -g[j] * g_hat[j]   (smallest = largest g_i * g_hat, eq. 13)
//   kPrecomputed:      score[j]           (scores computed beforehand, e.g. the rank form)
// computed in double from the float inputs.
struct ScoreSpec {
  enum Kind { kHarmonyMagnitude, kHarmonyFisher, kNegAgreement, kPrecomputed } kind = kNegAgreement;
  const double* score = nullptr;  // kPrecomputed only: [n] scores
  const float* g = nullptr;       // g_bar_i (harmony kinds) or g_i (kNegAgreement)
  const float* g_hat = nullptr;   // mean masked gradient
  const float* theta = nullptr;   // kHarmonyMagnitude only
  double weight = 1, lambda = 0;
};

// Indices of the k smallest scores among j in [0, n) with bit j of `row` == want, sorted by
// (score, j) ascending; fewer when fewer entries qualify.
std::vector<int64_t> SmallestK(const uint64_t* row, bool want, int64_t n, int64_t k, const ScoreSpec& spec);

// Several selections over the same row in one pass over the data (e.g. a task's prune and recover
// sets): result[q] is SmallestK(row, sel[q].want, n, sel[q].k, sel[q].spec).
struct Selection {
  ScoreSpec spec;
  bool want = true;
  int64_t k = 0;
};
std::vector<std::vector<int64_t>> SmallestK(const uint64_t* row, int64_t n,
                                            const std::vector<Selection>& sel);

// g_hat[j] = (1/N) sum_i g[i * n + j], summed in double over i = 0..N-1 in order.
std::vector<float> MeanGradient(const float* g, int N, int64_t n);
// The sums behind MeanGradient, for tasks sharded across ranks: acc[j] += sum over the `rows` rows
// of g (in row order, in double). Partial sums of consecutive shards, added in shard order and
// finished by MeanOfSums(acc, N), give MeanGradient(g, N, n) when one shard holds every row.
void AddRowSums(const float* g, int rows, int64_t n, double* acc);
std::vector<float> MeanOfSums(const double* acc, int N, int64_t n);

}  // namespace harmodt::masks
