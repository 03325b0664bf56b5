// The mask update of HarmoDT (paper Algorithm 2, Section 4.1), on flat vectors (no torch).
//
// clang-format off
//   g_bar_i = grad L_i(theta * M_i) * M_i               masked gradient (eq. 4)
//   g_i     = grad L_i(theta)                           dense gradient, for recovery
//   g_hat   = 1/N sum_i g_bar_i                         harmony gradient
//   A_i     = g_bar_i * g_hat                           agreement score (Definition 4.1)
//   I_i     = |theta * M_i|                             importance, HarmoDT-M
//           = (grad log L_i(theta * M_i) * M_i)^2       importance, HarmoDT-F: (g_bar_i / L_i)^2
//   H_i     = A_i + lambda I_i  where M_i = 1,          harmony score (eq. 11)
//             +inf              where M_i = 0
//   M_i    -= ArgBtmK_alpha(H_i)                        weights masking (eq. 12)
//   M_i    += ArgTopK_alpha(g_i * g_hat)                weights recovery (eq. 13), over entries
//                                                       inactive before this update
// clang-format on
//
// Score forms (masks.score): `paper` is eq. 11 above (A weighted by agreement_weight, 1 in the
// paper). `reference` is the authors' code: gamma A + I_ref with I_ref = g_bar_i^2 (F) or |theta|
// (M), no division by L. `normalized` z-scores A and I over the task's active entries before
// combining, H = A / sd(A) + lambda I / sd(I) (the shifts by the means do not change the ranking),
// so lambda balances the two terms whatever the gradient scale. Every form but `rank` is
// H = a A + b I_raw with I_raw = |theta| (M) or g_bar_i^2 (F) and per-task coefficients (a, b)
// (ScoreCoefficients). `rank` ranks A and I_raw among the task's active entries (ties share their
// mean rank) and prunes the lowest H = rank(A) / m + lambda rank(I) / m (m active entries): unlike the
// z-score, it balances the two terms in the tails, where the prune set lives.
//
// "Inactive before this update" follows the text ("recover previously masked parameters"): an entry
// pruned in this update cannot come back in the same update. Prune and recover counts are equal
// (min(alpha, active, inactive)), so every task's density stays exactly constant. Ties break on the
// lower index, so the result is deterministic.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "harmodt/masks/select.h"
#include "harmodt/masks/task_masks.h"

namespace harmodt::masks {

enum class Importance { kMagnitude, kFisher };
enum class ScoreForm { kPaper, kReference, kNormalized, kRank };
// "paper" | "reference" | "normalized" | "rank"; UsageError naming `key` otherwise.
ScoreForm ParseScoreForm(const std::string& text, const std::string& key = "masks.score");
std::string ScoreFormName(ScoreForm f);

struct MaskUpdateConfig {
  Importance importance = Importance::kFisher;
  ScoreForm form = ScoreForm::kPaper;
  double lambda = 10.0;           // balance factor of eq. 11 (paper and normalized forms)
  double agreement_weight = 1.0;  // weight on A in the paper form (the paper uses 1)
  double gamma = 10.0;            // weight on A in the reference form
  bool diagnostics = true;        // also measure the parts of H and the agreement share
};

struct MaskUpdateInputs {
  const float* theta = nullptr;  // [n] current parameters of the masked set (flat)
  // Masked gradients (zero outside M_i), one row per updated task: tasks [first_task, first_task +
  // rows), all N by default. A rank updates its shard of the tasks (docs/distributed.md).
  const float* g_bar = nullptr;
  int first_task = 0, rows = -1;  // rows < 0: every task
  // g_hat = 1/N sum_i g_bar_i over all N tasks; null: computed from g_bar (which then holds them all).
  const float* g_hat = nullptr;
  const double* loss = nullptr;  // [rows] task losses L_i(theta * M_i), for the Fisher importance
  // The dense gradient g_i = grad L_i(theta) of task i: n floats, valid until the next call.
  std::function<const float*(int task)> dense_grad;
};

// H = a * A + b * I_raw for one task (I_raw = |theta| for M, g_bar_i^2 for F).
struct ScoreCoefficients {
  double a = 1, b = 0;
};

// Moments of A and I_raw over a task's active entries (sums in double, fixed-order reduction).
struct ScoreMoments {
  int64_t count = 0;
  double sum_a = 0, sum_a2 = 0, sum_abs_a = 0;
  double sum_i = 0, sum_i2 = 0;
};

// Diagnostics of one task's update: the parts of H, the agreement share and the selection sizes.
struct TaskUpdateDiagnostics {
  double a_part = 0;  // mean |a * A| over the active entries before the update
  double i_part = 0;  // mean b * I_raw over the same entries
  // Share of this update's pruned entries that would not have been pruned by the importance term
  // alone (A left out): 0 = the agreement changes nothing, 1 = it decides every pruned entry.
  double agreement_share = 0;
};

// One task's selections in an update, chosen from its mask before the update, each sorted by
// (score, index).
struct TaskSelection {
  std::vector<int64_t> prune;          // the k lowest H among active entries (eq. 12)
  std::vector<int64_t> recover;        // the k highest g_i * g_hat among inactive entries (eq. 13)
  std::vector<int64_t> by_importance;  // the k lowest importance terms alone, H with A left out
                                       // (diagnostics only)
  ScoreMoments mom;                    // over the active entries (diagnostics or the normalized form)
  ScoreCoefficients coef;              // of H
};

struct MaskUpdateStats {
  int64_t alpha = 0;
  std::vector<int64_t> changed;             // entries pruned (= recovered) per task
  std::vector<TaskUpdateDiagnostics> diag;  // per task when cfg.diagnostics (else empty)
};

class MaskUpdater {
 public:
  explicit MaskUpdater(MaskUpdateConfig cfg) : cfg_(cfg) {}
  // One mask update with alpha_t = `alpha` (Algorithm 2) on the tasks of `in` (all tasks of `masks`
  // by default); the rows of other tasks stay as they are, and their stats are zero.
  MaskUpdateStats Step(TaskMasks& masks, const MaskUpdateInputs& in, int64_t alpha) const;

  // The selections of one task's update in one pass over its data (what Step applies): the prune
  // set, the recover set when g_i is given, and with cfg.diagnostics the importance-only set, k
  // entries each at most. `rank` (may be null) holds the rank form's scores, so that a caller can
  // reuse the buffer across tasks.
  TaskSelection SelectTask(const uint64_t* row, int64_t n, const float* g_bar_i, const float* g_hat,
                           const float* theta, double loss_i, const float* g_i, int64_t k,
                           std::vector<double>* rank = nullptr) const;

  // The alpha entries with the smallest H among active entries of `row` (sorted by (H, index)):
  // SelectTask's prune set.
  std::vector<int64_t> PruneSet(const uint64_t* row, int64_t n, const float* g_bar_i, const float* g_hat,
                                const float* theta, double loss_i, int64_t alpha) const;
  // The alpha entries with the largest g_i * g_hat among inactive entries of `row`.
  static std::vector<int64_t> RecoverSet(const uint64_t* row, int64_t n, const float* g_i, const float* g_hat,
                                         int64_t alpha);

  // Moments of A = g_bar_i * g_hat and I_raw over the active entries of `row`.
  ScoreMoments Moments(const uint64_t* row, int64_t n, const float* g_bar_i, const float* g_hat,
                       const float* theta) const;
  // The coefficients (a, b) of H for this task under the configured form.
  ScoreCoefficients Coefficients(const ScoreMoments& mom, double loss_i) const;

  // The harmony score H_i = a A_i + b I_raw (eq. 11 in the configured form) and the recovery score
  // -g_i * g_hat (eq. 13) as selection scores (smallest first).
  ScoreSpec HarmonyScoreSpec(const float* g_bar_i, const float* g_hat, const float* theta,
                             const ScoreCoefficients& c) const;
  // The rank form's H over all n entries (+inf where inactive) into `out` (resized to n).
  void RankScores(const uint64_t* row, int64_t n, const float* g_bar_i, const float* g_hat,
                  const float* theta, std::vector<double>* out) const;
  static ScoreSpec RecoveryScoreSpec(const float* g_i, const float* g_hat);

 private:
  MaskUpdateConfig cfg_;
};

}  // namespace harmodt::masks
