#include "harmodt/masks/select.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

#include "harmodt/masks/bits.h"

namespace harmodt::masks {
namespace {

using Scored = std::pair<double, int64_t>;  // (score, index): ordered lexicographically
constexpr double kInf = std::numeric_limits<double>::infinity();

// Scores of entries [j, j + cnt) into out; entries whose bit != want, and NaN scores, get +inf.
// Returns the block's smallest score. Compiled with -ffp-contract=off: the same doubles as the
// scalar formula on every CPU.
inline double BlockMin(const double* out, int cnt) {
  double lane[8] = {kInf, kInf, kInf, kInf, kInf, kInf, kInf, kInf};
  int b = 0;
  for (; b + 8 <= cnt; b += 8)
    for (int l = 0; l < 8; ++l) lane[l] = out[b + l] < lane[l] ? out[b + l] : lane[l];
  for (; b < cnt; ++b) lane[0] = out[b] < lane[0] ? out[b] : lane[0];
  double m = kInf;
  for (double v : lane) m = v < m ? v : m;
  return m;
}

HARMODT_CLONES double ScoreBlock(const ScoreSpec& sp, int64_t j, const int32_t* on, int cnt, double* out) {
  if (sp.kind == ScoreSpec::kPrecomputed) {
    const double* sc = sp.score + j;
    for (int i = 0; i < cnt; ++i) out[i] = (on[i] != 0) & (sc[i] == sc[i]) ? sc[i] : kInf;
    return BlockMin(out, cnt);
  }
  const float* g = sp.g + j;
  const float* gh = sp.g_hat + j;
  switch (sp.kind) {
    case ScoreSpec::kHarmonyMagnitude: {
      const float* th = sp.theta + j;
      for (int i = 0; i < cnt; ++i) {
        const double s =
            sp.weight * static_cast<double>(g[i]) * gh[i] + sp.lambda * std::fabs(static_cast<double>(th[i]));
        out[i] = (on[i] != 0) & (s == s) ? s : kInf;  // branch-free select
      }
      break;
    }
    case ScoreSpec::kHarmonyFisher:
      for (int i = 0; i < cnt; ++i) {
        const double f = g[i];
        const double s = sp.weight * f * gh[i] + sp.lambda * f * f;
        out[i] = (on[i] != 0) & (s == s) ? s : kInf;  // branch-free select
      }
      break;
    case ScoreSpec::kNegAgreement:
      for (int i = 0; i < cnt; ++i) {
        const double s = -static_cast<double>(g[i]) * gh[i];
        out[i] = (on[i] != 0) & (s == s) ? s : kInf;  // branch-free select
      }
      break;
    case ScoreSpec::kPrecomputed:
      break;  // handled above
  }
  return BlockMin(out, cnt);
}

}  // namespace

std::vector<std::vector<int64_t>> SmallestK(const uint64_t* row, int64_t n,
                                            const std::vector<Selection>& sel) {
  const size_t S = sel.size();
  std::vector<std::vector<int64_t>> result(S);
  if (n <= 0 || S == 0) return result;
  constexpr int64_t kChunk = 1 << 16;  // a multiple of 64
  const int64_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<Scored>> heaps(chunks * S);  // [chunk, selection]
  at::parallel_for(0, chunks, 1, [&](int64_t cb, int64_t ce) {
    double s[64];
    alignas(64) int32_t on[64], off[64];               // lane masks of set and of clear bits
    std::vector<std::priority_queue<Scored>> heap(S);  // max-heaps of the best k so far
    for (int64_t c = cb; c < ce; ++c) {
      const int64_t e = std::min(n, (c + 1) * kChunk);
      for (int64_t j = c * kChunk; j < e; j += 64) {
        const int cnt = static_cast<int>(std::min<int64_t>(64, e - j));
        const uint64_t bits = Window(row, j, cnt);  // only the low cnt bits are read
        ExpandBits(bits, on);
        ExpandBits(~bits, off);
        for (size_t q = 0; q < S; ++q) {  // the block's data stay in cache across selections
          const int64_t k = sel[q].k;
          auto& h = heap[q];
          if (k <= 0) continue;
          const double lo = ScoreBlock(sel[q].spec, j, sel[q].want ? on : off, cnt, s);
          // Once the heap is full, a block whose smallest score does not beat the k-th best is skipped.
          if (static_cast<int64_t>(h.size()) == k && !(lo < h.top().first)) continue;
          for (int i = 0; i < cnt; ++i) {
            if (static_cast<int64_t>(h.size()) < k) {
              // Filling up: every qualifying entry (a NaN score enters as +inf).
              if ((((bits >> i) & 1ull) != 0) == sel[q].want) h.push({s[i], j + i});
            } else if (s[i] < h.top().first) {  // strictly smaller: later indices lose ties
              h.pop();
              h.push({s[i], j + i});
            }
          }
        }
      }
      for (size_t q = 0; q < S; ++q) {
        auto& out = heaps[c * S + q];
        out.reserve(heap[q].size());
        while (!heap[q].empty()) out.push_back(heap[q].top()), heap[q].pop();
      }
    }
  });
  for (size_t q = 0; q < S; ++q) {
    std::vector<Scored> all;
    for (int64_t c = 0; c < chunks; ++c)
      all.insert(all.end(), heaps[c * S + q].begin(), heaps[c * S + q].end());
    const int64_t take = std::min<int64_t>(std::max<int64_t>(sel[q].k, 0), static_cast<int64_t>(all.size()));
    std::partial_sort(all.begin(), all.begin() + take, all.end());
    result[q].resize(take);
    for (int64_t i = 0; i < take; ++i) result[q][i] = all[i].second;
  }
  return result;
}

std::vector<int64_t> SmallestK(const uint64_t* row, bool want, int64_t n, int64_t k, const ScoreSpec& spec) {
  return std::move(SmallestK(row, n, {Selection{spec, want, k}})[0]);
}

void AddRowSums(const float* g, int rows, int64_t n, double* acc) {
  constexpr int64_t kBlock = 1024;  // per block: rows read sequentially, sums kept in double
  at::parallel_for(0, (n + kBlock - 1) / kBlock, 1, [&](int64_t bb, int64_t be) {
    for (int64_t blk = bb; blk < be; ++blk) {
      const int64_t j0 = blk * kBlock, cnt = std::min(kBlock, n - j0);
      double* a = acc + j0;
      for (int i = 0; i < rows; ++i) {
        const float* gi = g + static_cast<int64_t>(i) * n + j0;
        for (int64_t jj = 0; jj < cnt; ++jj) a[jj] += gi[jj];
      }
    }
  });
}

std::vector<float> MeanOfSums(const double* acc, int N, int64_t n) {
  std::vector<float> out(n);
  for (int64_t j = 0; j < n; ++j) out[j] = static_cast<float>(acc[j] / N);
  return out;
}

std::vector<float> MeanGradient(const float* g, int N, int64_t n) {
  std::vector<double> acc(n, 0.0);
  AddRowSums(g, N, n, acc.data());
  return MeanOfSums(acc.data(), N, n);
}

}  // namespace harmodt::masks
