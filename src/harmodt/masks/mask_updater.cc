#include "harmodt/masks/mask_updater.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

#include "harmodt/masks/harmony.h"

namespace harmodt::masks {
namespace {

inline bool Bit(const uint64_t* row, int64_t j) { return (row[j >> 6] >> (j & 63)) & 1ull; }

using Scored = std::pair<double, int64_t>;  // (score, index): ordered lexicographically

// The k smallest (score(j), j) over j in [0, n) with want(j), sorted ascending. Partial selection
// with a bounded max-heap per fixed chunk (no n-sized temporaries), chunks merged at the end, so
// the answer does not depend on the thread count.
template <typename Want, typename Score>
std::vector<int64_t> SmallestK(int64_t n, int64_t k, Want want, Score score) {
  if (k <= 0 || n <= 0) return {};
  constexpr int64_t kChunk = 1 << 16;
  const int64_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<Scored>> heaps(chunks);
  at::parallel_for(0, chunks, 1, [&](int64_t cb, int64_t ce) {
    for (int64_t c = cb; c < ce; ++c) {
      std::priority_queue<Scored> heap;  // max-heap of the best k so far
      const int64_t e = std::min(n, (c + 1) * kChunk);
      for (int64_t j = c * kChunk; j < e; ++j) {
        if (!want(j)) continue;
        double s = score(j);
        if (std::isnan(s)) s = std::numeric_limits<double>::infinity();
        if (static_cast<int64_t>(heap.size()) < k) {
          heap.push({s, j});
        } else if (Scored{s, j} < heap.top()) {
          heap.pop();
          heap.push({s, j});
        }
      }
      auto& out = heaps[c];
      out.reserve(heap.size());
      while (!heap.empty()) out.push_back(heap.top()), heap.pop();
    }
  });
  std::vector<Scored> all;
  for (auto& h : heaps) all.insert(all.end(), h.begin(), h.end());
  const int64_t take = std::min<int64_t>(k, static_cast<int64_t>(all.size()));
  std::partial_sort(all.begin(), all.begin() + take, all.end());
  std::vector<int64_t> idx(take);
  for (int64_t i = 0; i < take; ++i) idx[i] = all[i].second;
  return idx;
}

}  // namespace

std::vector<int64_t> MaskUpdater::PruneSet(const uint64_t* row, int64_t n, const float* g_bar_i,
                                           const float* g_hat, const float* theta, double loss_i,
                                           int64_t alpha) const {
  const double lam = cfg_.lambda, w = cfg_.agreement_weight;
  const double inv_loss = loss_i > 0 ? 1.0 / loss_i : 0.0;
  auto active = [&](int64_t j) { return Bit(row, j); };
  if (cfg_.importance == Importance::kMagnitude) {
    // H = A + lambda |theta * M_i|
    return SmallestK(n, alpha, active, [&](int64_t j) {
      return w * static_cast<double>(g_bar_i[j]) * g_hat[j] + lam * std::fabs(static_cast<double>(theta[j]));
    });
  }
  // H = A + lambda (grad log L_i * M_i)^2, with grad log L = grad L / L.
  return SmallestK(n, alpha, active, [&](int64_t j) {
    const double f = static_cast<double>(g_bar_i[j]) * inv_loss;
    return w * static_cast<double>(g_bar_i[j]) * g_hat[j] + lam * f * f;
  });
}

std::vector<int64_t> MaskUpdater::RecoverSet(const uint64_t* row, int64_t n, const float* g_i,
                                             const float* g_hat, int64_t alpha) {
  return SmallestK(
      n, alpha, [&](int64_t j) { return !Bit(row, j); },
      [&](int64_t j) { return -static_cast<double>(g_i[j]) * g_hat[j]; });
}

MaskUpdateStats MaskUpdater::Step(TaskMasks& masks, const MaskUpdateInputs& in, int64_t alpha) const {
  const int N = masks.num_tasks();
  const int64_t n = masks.size();
  MaskUpdateStats stats;
  stats.alpha = alpha;
  stats.changed.assign(N, 0);
  if (alpha <= 0) return stats;
  const std::vector<float> g_hat = MeanGradient(in.g_bar, N, n);  // g_hat = 1/N sum_i g_bar_i
  std::vector<float> g_i(n);
  for (int i = 0; i < N; ++i) {
    const int64_t active = masks.ActiveCount(i);
    const int64_t k = std::min({alpha, active, n - active});
    if (k <= 0) continue;
    uint64_t* row = masks.row(i);
    const float* g_bar_i = in.g_bar + static_cast<int64_t>(i) * n;
    // Weights evaluation + masking: the k lowest harmony scores H among active entries.
    std::vector<int64_t> prune = PruneSet(row, n, g_bar_i, g_hat.data(), in.theta, in.loss[i], k);
    // Weights recovery: the k highest g_i * g_hat among entries inactive before this update.
    in.dense_grad(i, g_i);
    std::vector<int64_t> recover = RecoverSet(row, n, g_i.data(), g_hat.data(), k);
    for (int64_t j : prune) masks.Set(i, j, false);
    for (int64_t j : recover) masks.Set(i, j, true);
    stats.changed[i] = static_cast<int64_t>(prune.size());
  }
  return stats;
}

}  // namespace harmodt::masks
