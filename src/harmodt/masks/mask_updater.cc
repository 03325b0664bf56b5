#include "harmodt/masks/mask_updater.h"

#include <algorithm>

#include "harmodt/masks/harmony.h"
#include "harmodt/masks/select.h"

namespace harmodt::masks {

ScoreSpec MaskUpdater::HarmonyScoreSpec(const float* g_bar_i, const float* g_hat, const float* theta,
                                        double loss_i) const {
  // H = w A + lambda I over active entries, A = g_bar_i * g_hat, I = |theta * M_i| (HarmoDT-M) or
  // (grad log L_i * M_i)^2 = (g_bar_i / L_i)^2 (HarmoDT-F).
  ScoreSpec h;
  h.kind =
      cfg_.importance == Importance::kMagnitude ? ScoreSpec::kHarmonyMagnitude : ScoreSpec::kHarmonyFisher;
  h.g = g_bar_i, h.g_hat = g_hat, h.theta = theta;
  h.weight = cfg_.agreement_weight, h.lambda = cfg_.lambda, h.inv_loss = loss_i > 0 ? 1.0 / loss_i : 0.0;
  return h;
}

ScoreSpec MaskUpdater::RecoveryScoreSpec(const float* g_i, const float* g_hat) {
  // The largest g_i * g_hat = the smallest -g_i * g_hat.
  ScoreSpec a;
  a.kind = ScoreSpec::kNegAgreement;
  a.g = g_i, a.g_hat = g_hat;
  return a;
}

std::vector<int64_t> MaskUpdater::PruneSet(const uint64_t* row, int64_t n, const float* g_bar_i,
                                           const float* g_hat, const float* theta, double loss_i,
                                           int64_t alpha) const {
  return SmallestK(row, /*want=*/true, n, alpha, HarmonyScoreSpec(g_bar_i, g_hat, theta, loss_i));
}

std::vector<int64_t> MaskUpdater::RecoverSet(const uint64_t* row, int64_t n, const float* g_i,
                                             const float* g_hat, int64_t alpha) {
  return SmallestK(row, /*want=*/false, n, alpha, RecoveryScoreSpec(g_i, g_hat));
}

MaskUpdateStats MaskUpdater::Step(TaskMasks& masks, const MaskUpdateInputs& in, int64_t alpha) const {
  const int N = masks.num_tasks();
  const int64_t n = masks.size();
  MaskUpdateStats stats;
  stats.alpha = alpha;
  stats.changed.assign(N, 0);
  if (alpha <= 0) return stats;
  const std::vector<float> g_hat = MeanGradient(in.g_bar, N, n);  // g_hat = 1/N sum_i g_bar_i
  for (int i = 0; i < N; ++i) {
    const int64_t active = masks.ActiveCount(i);
    const int64_t k = std::min({alpha, active, n - active});
    if (k <= 0) continue;
    uint64_t* row = masks.row(i);
    const float* g_bar_i = in.g_bar + static_cast<int64_t>(i) * n;
    const float* g_i = in.dense_grad(i);
    // One pass over the task's data for both sets, chosen from the mask before this update:
    //   weights evaluation + masking: the k lowest harmony scores H among active entries (eq. 12);
    //   weights recovery: the k highest g_i * g_hat among inactive entries (eq. 13).
    const auto sets =
        SmallestK(row, n,
                  {Selection{HarmonyScoreSpec(g_bar_i, g_hat.data(), in.theta, in.loss[i]), true, k},
                   Selection{RecoveryScoreSpec(g_i, g_hat.data()), false, k}});
    for (int64_t j : sets[0]) masks.Set(i, j, false);
    for (int64_t j : sets[1]) masks.Set(i, j, true);
    stats.changed[i] = static_cast<int64_t>(sets[0].size());
  }
  return stats;
}

}  // namespace harmodt::masks
