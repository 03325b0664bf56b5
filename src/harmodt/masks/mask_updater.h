// The mask update of HarmoDT (paper Algorithm 2, Section 4.1), on flat vectors (no torch):
//   g_bar_i = grad L_i(theta * M_i) * M_i            (masked gradient, eq. 4)
//   g_i     = grad L_i(theta)                        (dense gradient, for recovery)
//   g_hat   = mean_i g_bar_i
//   A_i     = g_bar_i * g_hat                        (agreement score, Definition 4.1)
//   I_i     = |theta * M_i|  (HarmoDT-M)  or  (grad log L_i(theta * M_i) * M_i)^2 = (g_bar_i / L_i)^2
//   (HarmoDT-F) H_i     = A_i + lambda I_i where M_i = 1, +inf where M_i = 0 (eq. 11) M_i    -=
//   ArgBtmK_alpha(H_i)                    (weights masking, eq. 12) M_i    += ArgTopK_alpha(g_i * g_hat) over
//   entries inactive before this update (weights recovery, eq. 13)
// "Inactive before this update" follows the text ("recover previously masked parameters"): an entry
// pruned in this update cannot come back in the same update. Prune and recover counts are equal
// (min(alpha, active, inactive)), so every task's density stays exactly constant. Ties break on the
// lower index, so the result is deterministic.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "harmodt/masks/select.h"
#include "harmodt/masks/task_masks.h"

namespace harmodt::masks {

enum class Importance { kMagnitude, kFisher };

struct MaskUpdateConfig {
  Importance importance = Importance::kFisher;
  double lambda = 10.0;           // balance factor of eq. 11
  double agreement_weight = 1.0;  // weight on A (the paper uses 1; the reference code effectively 10)
};

struct MaskUpdateInputs {
  const float* theta = nullptr;  // [n] current parameters of the masked set (flat)
  const float* g_bar = nullptr;  // [N, n] masked gradients (zero outside M_i)
  const double* loss = nullptr;  // [N] task losses L_i(theta * M_i), for the Fisher importance
  // The dense gradient g_i = grad L_i(theta) of task i: n floats, valid until the next call.
  std::function<const float*(int task)> dense_grad;
};

struct MaskUpdateStats {
  int64_t alpha = 0;
  std::vector<int64_t> changed;  // entries pruned (= recovered) per task
};

class MaskUpdater {
 public:
  explicit MaskUpdater(MaskUpdateConfig cfg) : cfg_(cfg) {}
  // One mask update with alpha_t = `alpha` (Algorithm 2) on all tasks of `masks`.
  MaskUpdateStats Step(TaskMasks& masks, const MaskUpdateInputs& in, int64_t alpha) const;

  // The alpha entries with the smallest H among active entries of `row` (sorted by (H, index)).
  std::vector<int64_t> PruneSet(const uint64_t* row, int64_t n, const float* g_bar_i, const float* g_hat,
                                const float* theta, double loss_i, int64_t alpha) const;
  // The alpha entries with the largest g_i * g_hat among inactive entries of `row`.
  static std::vector<int64_t> RecoverSet(const uint64_t* row, int64_t n, const float* g_i, const float* g_hat,
                                         int64_t alpha);

  // The harmony score H_i = w A_i + lambda I_i (eq. 11) and the recovery score -g_i * g_hat (eq. 13)
  // as selection scores (smallest first).
  ScoreSpec HarmonyScoreSpec(const float* g_bar_i, const float* g_hat, const float* theta,
                             double loss_i) const;
  static ScoreSpec RecoveryScoreSpec(const float* g_i, const float* g_hat);

 private:
  MaskUpdateConfig cfg_;
};

}  // namespace harmodt::masks
