#include "harmodt/masks/soft_update.h"

#include <algorithm>
#include <cmath>

#include "harmodt/core/error.h"
#include "harmodt/masks/bits.h"

namespace harmodt::masks {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Q1 - kappa IQR (lower) or Q3 + kappa IQR (upper) of `v`; `spread` false when IQR = 0 or v is empty.
double Fence(std::vector<double> v, double kappa, bool lower, bool* spread) {
  const double q1 = Quantile(v, 0.25), q3 = Quantile(v, 0.75);
  const double iqr = q3 - q1;
  *spread = !v.empty() && iqr > 0;
  return lower ? q1 - kappa * iqr : q3 + kappa * iqr;
}

}  // namespace

double Quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const double h = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(h));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lo), v.end());
  const double x_lo = v[lo];
  if (lo + 1 >= v.size()) return x_lo;
  // The next order statistic is the smallest of the elements after lo.
  const double x_hi = *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(lo) + 1, v.end());
  return x_lo + (h - static_cast<double>(lo)) * (x_hi - x_lo);
}

double SoftFence(int64_t t, int64_t E, double kappa_min, double kappa_max, double peak) {
  const double T = static_cast<double>(E), x = static_cast<double>(t), p = peak * T;
  const double span = kappa_max - kappa_min;
  if (x <= p) return kappa_min + span * 0.5 * (1.0 + std::cos(kPi * x / p));
  return kappa_min + span * 0.5 * (1.0 - std::cos(kPi * (x - p) / (T - p)));
}

std::vector<double> SoftMaskUpdater::SupportScores(const uint64_t* row, int64_t n, const float* g_bar_i,
                                                   const float* g_hat, const float* theta,
                                                   double loss_i) const {
  const MaskUpdater base(cfg_.score);
  std::vector<double> h;
  if (cfg_.score.form == ScoreForm::kRank) {
    std::vector<double> all;
    base.RankScores(row, n, g_bar_i, g_hat, theta, &all);
    for (int64_t j = 0; j < n; ++j)
      if (TestBit(row, j)) h.push_back(all[j]);
    return h;
  }
  const ScoreCoefficients c = base.Coefficients(base.Moments(row, n, g_bar_i, g_hat, theta), loss_i);
  const bool magnitude = cfg_.score.importance == Importance::kMagnitude;
  for (int64_t j = 0; j < n; ++j) {
    if (!TestBit(row, j)) continue;
    const double g = g_bar_i[j];
    const double i = magnitude ? std::fabs(static_cast<double>(theta[j])) : g * g;
    h.push_back(c.a * g * static_cast<double>(g_hat[j]) + c.b * i);
  }
  return h;
}

SoftTaskStats SoftMaskUpdater::UpdateTask(uint64_t* row, float* values, int64_t n, const float* g_bar_i,
                                          const float* g_hat, const float* theta, double loss_i,
                                          const float* g_i, double kappa) const {
  SoftTaskStats st;
  // Everything is chosen from the mask before the update: the support, its scores and Fisher mean.
  std::vector<int64_t> support, outside;
  for (int64_t j = 0; j < n; ++j) (TestBit(row, j) ? support : outside).push_back(j);
  const std::vector<double> h = SupportScores(row, n, g_bar_i, g_hat, theta, loss_i);
  double fisher_sum = 0;
  for (int64_t j : support) fisher_sum += static_cast<double>(g_bar_i[j]) * g_bar_i[j];
  const double fisher_mean = support.empty() ? 0.0 : fisher_sum / static_cast<double>(support.size());
  bool spread = false;
  st.fence = Fence(h, kappa, /*lower=*/true, &spread);
  std::vector<int64_t> recover;
  if (g_i && !outside.empty()) {
    std::vector<double> r(outside.size());
    for (size_t k = 0; k < outside.size(); ++k)
      r[k] = static_cast<double>(g_i[outside[k]]) * static_cast<double>(g_hat[outside[k]]);
    bool r_spread = false;
    st.recover_fence = Fence(r, kappa, /*lower=*/false, &r_spread);
    if (r_spread)
      for (size_t k = 0; k < outside.size(); ++k)
        if (r[k] > st.recover_fence) recover.push_back(static_cast<int64_t>(k));
    // The highest first (ties: the lower index), as eq. 13's ArgTopK.
    std::sort(recover.begin(), recover.end(),
              [&](int64_t x, int64_t y) { return r[x] > r[y] || (r[x] == r[y] && x < y); });
    for (int64_t& k : recover) k = outside[k];
  }
  for (size_t k = 0; k < support.size(); ++k) {
    const int64_t j = support[k];
    if (!(spread && h[k] < st.fence)) continue;  // not conflicting now: the entry keeps its value
    ++st.conflicting;
    const double f = static_cast<double>(g_bar_i[j]) * g_bar_i[j];
    // No gradient anywhere on the support (fisher_mean = 0): no importance to weigh by, keep the entry.
    const double s = fisher_mean > 0 ? f / (f + fisher_mean) : 1.0;
    if (s < cfg_.floor) {
      values[j] = 0.0f;
      SetBit(row, j, false);
      ++st.removed;
    } else {
      values[j] = static_cast<float>(s);
    }
  }
  // As many entries return as left the support, at most (HarmoDT's prune = recover rule, with the task's
  // own count instead of alpha_t), so the support keeps its density and the effective density falls
  // where the task conflicts. The upper fence alone, on heavy-tailed products of gradients, took back
  // about a third of the outside entries per update (docs/masks.md).
  if (static_cast<int64_t>(recover.size()) > st.removed) recover.resize(static_cast<size_t>(st.removed));
  for (int64_t j : recover) {
    values[j] = 1.0f;
    SetBit(row, j, true);
  }
  st.recovered = static_cast<int64_t>(recover.size());
  double sum = 0;
  for (int64_t j = 0; j < n; ++j) {
    if (!TestBit(row, j)) continue;
    sum += values[j];
    st.soft += values[j] < 1.0f ? 1 : 0;
  }
  st.density = n > 0 ? sum / static_cast<double>(n) : 1.0;
  return st;
}

SoftUpdateStats SoftMaskUpdater::Step(TaskMasks& masks, const MaskUpdateInputs& in, double kappa) const {
  HARMODT_REQUIRE(masks.soft(), "SoftMaskUpdater::Step: the task masks are not soft");
  const int N = masks.num_tasks();
  const int64_t n = masks.size();
  SoftUpdateStats stats;
  stats.kappa = kappa;
  stats.task.assign(N, SoftTaskStats{});
  const int rows = in.rows < 0 ? N : in.rows;
  std::vector<float> own_g_hat;
  if (!in.g_hat) own_g_hat = MeanGradient(in.g_bar, N, n);
  const float* g_hat = in.g_hat ? in.g_hat : own_g_hat.data();
  for (int r = 0; r < rows; ++r) {
    const int i = in.first_task + r;
    const float* g_bar_i = in.g_bar + static_cast<int64_t>(r) * n;
    const float* g_i = in.dense_grad ? in.dense_grad(i) : nullptr;
    stats.task[i] =
        UpdateTask(masks.row(i), masks.values(i), n, g_bar_i, g_hat, in.theta, in.loss[r], g_i, kappa);
  }
  return stats;
}

}  // namespace harmodt::masks
