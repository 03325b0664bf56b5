#include "harmodt/masks/mask_updater.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "harmodt/core/error.h"
#include "harmodt/masks/bits.h"
#include "harmodt/masks/harmony.h"
#include "harmodt/masks/select.h"

namespace harmodt::masks {

ScoreForm ParseScoreForm(const std::string& text, const std::string& key) {
  if (text == "paper") return ScoreForm::kPaper;
  if (text == "reference") return ScoreForm::kReference;
  if (text == "normalized") return ScoreForm::kNormalized;
  if (text == "rank") return ScoreForm::kRank;
  core::FailUsage("{}={}: expected paper, reference, normalized or rank", key, text);
}

std::string ScoreFormName(ScoreForm f) {
  switch (f) {
    case ScoreForm::kPaper:
      return "paper";
    case ScoreForm::kReference:
      return "reference";
    case ScoreForm::kNormalized:
      return "normalized";
    case ScoreForm::kRank:
      return "rank";
  }
  return "?";
}

ScoreMoments MaskUpdater::Moments(const uint64_t* row, int64_t n, const float* g_bar_i, const float* g_hat,
                                  const float* theta) const {
  // Fixed chunks summed in chunk order: the same doubles whatever the thread count.
  constexpr int64_t kChunk = 1 << 16;  // a multiple of 64
  const int64_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<ScoreMoments> part(chunks);
  const bool magnitude = cfg_.importance == Importance::kMagnitude;
  at::parallel_for(0, chunks, 1, [&](int64_t cb, int64_t ce) {
    for (int64_t c = cb; c < ce; ++c) {
      ScoreMoments m;
      const int64_t e = std::min(n, (c + 1) * kChunk);
      for (int64_t j = c * kChunk; j < e; ++j) {
        if (!TestBit(row, j)) continue;
        const double g = g_bar_i[j];
        const double a = g * static_cast<double>(g_hat[j]);
        const double i = magnitude ? std::fabs(static_cast<double>(theta[j])) : g * g;
        ++m.count;
        m.sum_a += a, m.sum_a2 += a * a, m.sum_abs_a += std::fabs(a);
        m.sum_i += i, m.sum_i2 += i * i;
      }
      part[c] = m;
    }
  });
  ScoreMoments out;
  for (const auto& m : part) {
    out.count += m.count;
    out.sum_a += m.sum_a, out.sum_a2 += m.sum_a2, out.sum_abs_a += m.sum_abs_a;
    out.sum_i += m.sum_i, out.sum_i2 += m.sum_i2;
  }
  return out;
}

ScoreCoefficients MaskUpdater::Coefficients(const ScoreMoments& mom, double loss_i) const {
  ScoreCoefficients c;
  const bool fisher = cfg_.importance == Importance::kFisher;
  switch (cfg_.form) {
    case ScoreForm::kPaper:  // H = w A + lambda I, I = |theta| or (g_bar / L)^2
      c.a = cfg_.agreement_weight;
      c.b = fisher ? (loss_i > 0 ? cfg_.lambda / (loss_i * loss_i) : 0.0) : cfg_.lambda;
      break;
    case ScoreForm::kReference:  // H = gamma A + I_raw (the authors' code: gamma A + g_bar^2)
      c.a = cfg_.gamma;
      c.b = 1.0;
      break;
    case ScoreForm::kRank:  // H is precomputed from ranks (RankScores); the parts reported are raw
      c.a = 1.0;
      c.b = cfg_.lambda;
      break;
    case ScoreForm::kNormalized: {  // H = (A - mean A) / sd A + lambda (I - mean I) / sd I
      const double k = mom.count > 0 ? static_cast<double>(mom.count) : 1.0;
      const double va = std::max(0.0, mom.sum_a2 / k - (mom.sum_a / k) * (mom.sum_a / k));
      const double vi = std::max(0.0, mom.sum_i2 / k - (mom.sum_i / k) * (mom.sum_i / k));
      c.a = va > 0 ? 1.0 / std::sqrt(va) : 0.0;  // a constant term does not change the ranking
      c.b = vi > 0 ? cfg_.lambda / std::sqrt(vi) : 0.0;
      break;
    }
  }
  return c;
}

ScoreSpec MaskUpdater::HarmonyScoreSpec(const float* g_bar_i, const float* g_hat, const float* theta,
                                        const ScoreCoefficients& c) const {
  ScoreSpec h;
  h.kind =
      cfg_.importance == Importance::kMagnitude ? ScoreSpec::kHarmonyMagnitude : ScoreSpec::kHarmonyFisher;
  h.g = g_bar_i, h.g_hat = g_hat, h.theta = theta;
  h.weight = c.a, h.lambda = c.b;
  return h;
}

void MaskUpdater::RankScores(const uint64_t* row, int64_t n, const float* g_bar_i, const float* g_hat,
                             const float* theta, std::vector<double>* out) const {
  std::vector<int64_t> idx;
  for (int64_t j = 0; j < n; ++j)
    if (TestBit(row, j)) idx.push_back(j);
  const size_t m = idx.size();
  const bool magnitude = cfg_.importance == Importance::kMagnitude;
  std::vector<double> a(m), im(m);
  for (size_t k = 0; k < m; ++k) {
    const double g = g_bar_i[idx[k]];
    a[k] = g * static_cast<double>(g_hat[idx[k]]);
    im[k] = magnitude ? std::fabs(static_cast<double>(theta[idx[k]])) : g * g;
  }
  // Rank in [0, m - 1] divided by m; tied values share the mean of their ranks.
  auto ranks = [m](const std::vector<double>& v) {
    std::vector<size_t> order(m);
    for (size_t k = 0; k < m; ++k) order[k] = k;
    std::sort(order.begin(), order.end(),
              [&](size_t x, size_t y) { return v[x] < v[y] || (v[x] == v[y] && x < y); });
    std::vector<double> r(m);
    for (size_t s = 0; s < m;) {
      size_t e = s + 1;
      while (e < m && v[order[e]] == v[order[s]]) ++e;
      const double mean = 0.5 * static_cast<double>(s + e - 1) / static_cast<double>(m);
      for (size_t q = s; q < e; ++q) r[order[q]] = mean;
      s = e;
    }
    return r;
  };
  const std::vector<double> ra = ranks(a), ri = ranks(im);
  out->assign(n, std::numeric_limits<double>::infinity());
  for (size_t k = 0; k < m; ++k) (*out)[idx[k]] = ra[k] + cfg_.lambda * ri[k];
}

ScoreSpec MaskUpdater::RecoveryScoreSpec(const float* g_i, const float* g_hat) {
  // The largest g_i * g_hat = the smallest -g_i * g_hat.
  ScoreSpec a;
  a.kind = ScoreSpec::kNegAgreement;
  a.g = g_i, a.g_hat = g_hat;
  return a;
}

TaskSelection MaskUpdater::SelectTask(const uint64_t* row, int64_t n, const float* g_bar_i,
                                      const float* g_hat, const float* theta, double loss_i, const float* g_i,
                                      int64_t k, std::vector<double>* rank) const {
  TaskSelection out;
  if (cfg_.diagnostics || cfg_.form == ScoreForm::kNormalized)
    out.mom = Moments(row, n, g_bar_i, g_hat, theta);
  out.coef = Coefficients(out.mom, loss_i);
  // One pass over the task's data for every set, chosen from the mask before this update:
  //   weights evaluation + masking: the k lowest harmony scores H among active entries (eq. 12);
  //   weights recovery: the k highest g_i * g_hat among inactive entries (eq. 13);
  //   (diagnostics) the k lowest importance terms alone, i.e. H with A left out.
  ScoreSpec h = HarmonyScoreSpec(g_bar_i, g_hat, theta, out.coef);
  std::vector<double> own_rank;
  if (cfg_.form == ScoreForm::kRank) {
    std::vector<double>* scores = rank ? rank : &own_rank;
    RankScores(row, n, g_bar_i, g_hat, theta, scores);
    h.kind = ScoreSpec::kPrecomputed, h.score = scores->data();
  }
  std::vector<Selection> sel = {Selection{h, true, k}};
  if (g_i) sel.push_back(Selection{RecoveryScoreSpec(g_i, g_hat), false, k});
  if (cfg_.diagnostics)
    sel.push_back(Selection{HarmonyScoreSpec(g_bar_i, g_hat, theta, {0.0, 1.0}), true, k});
  auto sets = SmallestK(row, n, sel);
  size_t q = 0;
  out.prune = std::move(sets[q++]);
  if (g_i) out.recover = std::move(sets[q++]);
  if (cfg_.diagnostics) out.by_importance = std::move(sets[q++]);
  return out;
}

std::vector<int64_t> MaskUpdater::PruneSet(const uint64_t* row, int64_t n, const float* g_bar_i,
                                           const float* g_hat, const float* theta, double loss_i,
                                           int64_t alpha) const {
  return SelectTask(row, n, g_bar_i, g_hat, theta, loss_i, /*g_i=*/nullptr, alpha).prune;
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
  if (cfg_.diagnostics) stats.diag.assign(N, TaskUpdateDiagnostics{});
  if (alpha <= 0) return stats;
  const int rows = in.rows < 0 ? N : in.rows;
  std::vector<float> own_g_hat;
  if (!in.g_hat) own_g_hat = MeanGradient(in.g_bar, N, n);  // g_hat = 1/N sum_i g_bar_i
  const float* g_hat = in.g_hat ? in.g_hat : own_g_hat.data();
  std::vector<double> rank;  // the rank form's scores, reused across tasks
  for (int r = 0; r < rows; ++r) {
    const int i = in.first_task + r;
    const int64_t active = masks.ActiveCount(i);
    const int64_t k = std::min({alpha, active, n - active});
    if (k <= 0) continue;
    uint64_t* row = masks.row(i);
    const float* g_bar_i = in.g_bar + static_cast<int64_t>(r) * n;
    const float* g_i = in.dense_grad(i);
    const TaskSelection sel = SelectTask(row, n, g_bar_i, g_hat, in.theta, in.loss[r], g_i, k, &rank);
    if (cfg_.diagnostics) {
      auto& d = stats.diag[i];
      const double cnt = sel.mom.count > 0 ? static_cast<double>(sel.mom.count) : 1.0;
      d.a_part = std::fabs(sel.coef.a) * sel.mom.sum_abs_a / cnt;
      d.i_part = sel.coef.b * sel.mom.sum_i / cnt;
      const std::unordered_set<int64_t> by_importance(sel.by_importance.begin(), sel.by_importance.end());
      int64_t differ = 0;
      for (int64_t j : sel.prune) differ += by_importance.count(j) ? 0 : 1;
      d.agreement_share = sel.prune.empty() ? 0.0 : static_cast<double>(differ) / sel.prune.size();
    }
    for (int64_t j : sel.prune) masks.Set(i, j, false);
    for (int64_t j : sel.recover) masks.Set(i, j, true);
    stats.changed[i] = static_cast<int64_t>(sel.prune.size());
  }
  return stats;
}

}  // namespace harmodt::masks
