// Algorithm 2 on hand-computed toy cases: prune picks the lowest H among active entries,
// recover the highest g_i * g_hat among previously inactive ones; the alpha_t schedule; harmony.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "harmodt/masks/harmony.h"
#include "harmodt/masks/mask_updater.h"
#include "harmodt/masks/schedule.h"

namespace harmodt::masks {
namespace {

TaskMasks Toy(const std::vector<std::vector<int>>& on) {
  const int64_t n = static_cast<int64_t>(on[0].size());
  TaskMasks m(static_cast<int>(on.size()), {LayerInfo{"w", {n}, 0, n}});
  for (size_t t = 0; t < on.size(); ++t)
    for (int64_t j = 0; j < n; ++j) m.Set(static_cast<int>(t), j, on[t][j]);
  return m;
}

TEST(Schedule, AlphaMatchesFormula) {
  const int64_t E = 1000000;
  EXPECT_EQ(AlphaT(0, E, 0, 100), 0);        // ceil(eta_min)
  EXPECT_EQ(AlphaT(E / 4, E, 0, 100), 50);   // cos(pi/2) = 0 -> (eta_max + eta_min) / 2
  EXPECT_EQ(AlphaT(E / 2, E, 0, 100), 100);  // cos(pi) = -1 -> eta_max
  EXPECT_EQ(AlphaT(E, E, 0, 100), 0);
  EXPECT_EQ(AlphaT(E / 4, E, 10, 100), 55);
  // t = E/8: 100 - 50 (1 + cos(pi/4)) = 14.64... -> 15
  EXPECT_EQ(AlphaT(E / 8, E, 0, 100), 15);
}

TEST(MaskUpdate, HandComputedMagnitudeCase) {
  // Two tasks, 6 entries. Task 0 active {0,1,2,3}, task 1 active {2,3,4,5}.
  TaskMasks m = Toy({{1, 1, 1, 1, 0, 0}, {0, 0, 1, 1, 1, 1}});
  const float g_bar[2][6] = {{1.0f, -2.0f, 0.5f, 0.1f, 0, 0}, {0, 0, 0.5f, -1.0f, 2.0f, 0.2f}};
  // g_hat = mean = {0.5, -1, 0.5, -0.45, 1, 0.1}
  const float theta[6] = {0.1f, 0.2f, 0.05f, 0.3f, 0.01f, 0.02f};
  const double loss[2] = {1.0, 1.0};
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kMagnitude;
  cfg.lambda = 1.0;
  // Task 0 H on active entries = g_bar * g_hat + |theta|:
  //   j0: 0.5 + 0.1 = 0.6; j1: 2 + 0.2 = 2.2; j2: 0.25 + 0.05 = 0.3; j3: -0.045 + 0.3 = 0.255
  //   -> prune 1 = {3}.
  // Task 1: j2: 0.25 + 0.05 = 0.3; j3: 0.45 + 0.3 = 0.75; j4: 2 + 0.01 = 2.01; j5: 0.02 + 0.02 = 0.04
  //   -> prune 1 = {5}.
  MaskUpdater up(cfg);
  auto p0 = up.PruneSet(m.row(0), 6, g_bar[0], std::vector<float>{0.5f, -1, 0.5f, -0.45f, 1, 0.1f}.data(),
                        theta, 1.0, 2);
  EXPECT_EQ(p0, (std::vector<int64_t>{3, 2}));
  // Dense gradients for recovery: task 0 g = {.., .., .., .., 3, -1}: g * g_hat on inactive {4,5} = {3, -0.1}
  // -> recover 4. Task 1 g = {-1, 2, ...}: g * g_hat on inactive {0,1} = {-0.5, -2} -> recover 0 (largest).
  const float dense[2][6] = {{9, 9, 9, 9, 3, -1}, {-1, 2, 9, 9, 9, 9}};
  MaskUpdateInputs in;
  in.theta = theta;
  in.g_bar = &g_bar[0][0];
  in.loss = loss;
  in.dense_grad = [&](int i) { return dense[i]; };
  auto st = up.Step(m, in, 1);
  EXPECT_EQ(st.changed, (std::vector<int64_t>{1, 1}));
  const int want0[6] = {1, 1, 1, 0, 1, 0}, want1[6] = {1, 0, 1, 1, 1, 0};
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(m.Get(0, j), want0[j]) << "task 0 entry " << j;
    EXPECT_EQ(m.Get(1, j), want1[j]) << "task 1 entry " << j;
  }
}

TEST(MaskUpdate, FisherImportanceUsesGradOfLogLoss) {
  // I_F = (g_bar / L)^2. With lambda = 1, L = 0.5 and agreement weight 0 the prune set is the
  // smallest |g_bar| among active entries.
  TaskMasks m = Toy({{1, 1, 1, 0}});
  const float g_bar[4] = {0.3f, -0.1f, 0.2f, 0.0f};
  const float theta[4] = {5, 5, 5, 5};
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kFisher;
  cfg.lambda = 1.0;
  cfg.agreement_weight = 0.0;
  const float ghat[4] = {1, 1, 1, 1};
  auto p = MaskUpdater(cfg).PruneSet(m.row(0), 4, g_bar, ghat, theta, 0.5, 2);
  EXPECT_EQ(p, (std::vector<int64_t>{1, 2}));
  // Magnitude importance would ignore g_bar entirely here (all |theta| equal -> ties by index).
  cfg.importance = Importance::kMagnitude;
  p = MaskUpdater(cfg).PruneSet(m.row(0), 4, g_bar, ghat, theta, 0.5, 2);
  EXPECT_EQ(p, (std::vector<int64_t>{0, 1}));
}

TEST(MaskUpdate, RecoverNeverPicksEntriesPrunedInTheSameUpdate) {
  // Entry 0 is active and has the lowest H; its g * g_hat is the largest of all. It must not come back.
  TaskMasks m = Toy({{1, 1, 0, 0}});
  const float g_bar[4] = {-5, 1, 0, 0};
  const float theta[4] = {0, 100, 1, 1};  // H = g^2 + |theta|: j0 = 25, j1 = 101 -> prune j0
  const double loss[1] = {1};
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kMagnitude;
  cfg.lambda = 1.0;
  MaskUpdateInputs in;
  in.theta = theta;
  in.g_bar = g_bar;
  in.loss = loss;
  static const float dense[4] = {-100, 0, 1, 2};  // g*g_hat = {500, 0, 0, 0}
  in.dense_grad = [](int) { return dense; };
  MaskUpdater(cfg).Step(m, in, 1);
  EXPECT_FALSE(m.Get(0, 0));
  EXPECT_TRUE(m.Get(0, 1));
  // Among inactive {2,3}: g*g_hat = 1*0 and 2*0 tie at 0 -> lower index 2.
  EXPECT_TRUE(m.Get(0, 2));
  EXPECT_FALSE(m.Get(0, 3));
}

TEST(MaskUpdate, StepPrunesThePruneSetInEveryScoreForm) {
  // Two tasks, eight entries, two pruned and two recovered per task. Under the Fisher importance
  // the four forms prune four different pairs of task 0, under the magnitude importance of task 1
  // (lambda 1, gamma 10), so a Step whose H drifted from PruneSet's would prune other entries.
  const std::vector<std::vector<int>> on = {{1, 1, 1, 1, 1, 1, 0, 0}, {0, 0, 1, 1, 1, 1, 1, 1}};
  const float g_bar[2][8] = {{0.5f, 0.3f, -0.8f, -0.9f, 0.6f, 0.5f, 0, 0},
                             {0, 0, 1.0f, 0.4f, -0.7f, -0.3f, -0.4f, 0.2f}};
  const float theta[8] = {0.8f, 0.4f, 0.2f, 0.9f, 0.6f, 0.9f, 0.1f, 0.5f};
  const float dense[2][8] = {{1, 1, 1, 1, 1, 1, 0.3f, -0.2f}, {0.7f, -0.1f, 1, 1, 1, 1, 1, 1}};
  const double loss[2] = {0.5, 2.0};
  const std::vector<float> g_hat = MeanGradient(&g_bar[0][0], 2, 8);
  MaskUpdateInputs in;
  in.theta = theta;
  in.g_bar = &g_bar[0][0];
  in.loss = loss;
  in.dense_grad = [&](int i) { return dense[i]; };
  for (Importance importance : {Importance::kFisher, Importance::kMagnitude}) {
    for (bool diagnostics : {true, false}) {
      std::set<std::vector<int64_t>> forms_prune;  // the distinct prune sets of the discriminating task
      const int task = importance == Importance::kFisher ? 0 : 1;
      for (ScoreForm form :
           {ScoreForm::kPaper, ScoreForm::kNormalized, ScoreForm::kReference, ScoreForm::kRank}) {
        MaskUpdateConfig cfg;
        cfg.importance = importance;
        cfg.form = form;
        cfg.lambda = 1;
        cfg.gamma = 10;
        cfg.diagnostics = diagnostics;
        const MaskUpdater up(cfg);
        const TaskMasks before = Toy(on);
        TaskMasks m = before;
        EXPECT_EQ(up.Step(m, in, 2).changed, (std::vector<int64_t>{2, 2}));
        for (int t = 0; t < 2; ++t) {
          std::vector<int64_t> pruned, recovered;
          for (int64_t j = 0; j < 8; ++j) {
            if (before.Get(t, j) && !m.Get(t, j)) pruned.push_back(j);
            if (!before.Get(t, j) && m.Get(t, j)) recovered.push_back(j);
          }
          std::vector<int64_t> prune =
              up.PruneSet(before.row(t), 8, g_bar[t], g_hat.data(), theta, loss[t], 2);
          std::vector<int64_t> recover = MaskUpdater::RecoverSet(before.row(t), 8, dense[t], g_hat.data(), 2);
          std::sort(prune.begin(), prune.end());
          std::sort(recover.begin(), recover.end());
          if (t == task) forms_prune.insert(prune);
          EXPECT_EQ(pruned, prune) << ScoreFormName(form) << " task " << t << " diagnostics " << diagnostics;
          EXPECT_EQ(recovered, recover) << ScoreFormName(form) << " task " << t;
        }
      }
      EXPECT_EQ(forms_prune.size(), 4u) << "the case must tell the forms apart";
    }
  }
}

TEST(MaskUpdate, DensityConstantOverManyUpdates) {
  const int N = 4;
  const int64_t n = 3000;
  TaskMasks m(N, {LayerInfo{"a", {30, 50}, 0, 1500}, LayerInfo{"b", {1500}, 1500, 1500}});
  m.InitErk(0.4, 3);
  std::vector<int64_t> before;
  for (int t = 0; t < N; ++t) before.push_back(m.ActiveCount(t));
  std::mt19937 rng(1);
  std::normal_distribution<float> nd;
  std::vector<float> g_bar(N * n), theta(n);
  std::vector<double> loss(N, 0.7);
  MaskUpdater up(MaskUpdateConfig{});
  for (int it = 0; it < 30; ++it) {
    for (int t = 0; t < N; ++t)
      for (int64_t j = 0; j < n; ++j) g_bar[t * n + j] = m.Get(t, j) ? nd(rng) : 0.0f;
    for (auto& x : theta) x = nd(rng);
    MaskUpdateInputs in;
    in.theta = theta.data();
    in.g_bar = g_bar.data();
    in.loss = loss.data();
    std::vector<float> dense(n);
    in.dense_grad = [&](int) {
      for (auto& x : dense) x = nd(rng);
      return dense.data();
    };
    auto st = up.Step(m, in, 100);
    for (int t = 0; t < N; ++t) {
      EXPECT_EQ(m.ActiveCount(t), before[t]);
      EXPECT_EQ(st.changed[t], 100);
    }
  }
}

TEST(Harmony, MatchesHandComputation) {
  // g_1 = {1, -1, 0, 2}, g_2 = {1, 1, 3, -4}; g_hat = {1, 0, 1.5, -1}.
  // Task 1 terms: j0 +1, j1 undefined (g_hat 0), j2 undefined (g 0), j3 sign(2 * -1) = -1 -> 0 / 2.
  // Task 2 terms: j0 +1, j1 undefined, j2 +1, j3 +1 -> 3 / 3.
  // Averaged over defined terms: (0 + 3) / 5 = 0.6.
  const float g[8] = {1, -1, 0, 2, 1, 1, 3, -4};
  auto r = HarmonyScore(g, 2, 4);
  EXPECT_NEAR(r.per_task[0], 0.0, 1e-12);
  EXPECT_NEAR(r.per_task[1], 1.0, 1e-12);
  EXPECT_NEAR(r.averaged, 0.6, 1e-12);
  EXPECT_NEAR(r.defined_fraction, 5.0 / 8.0, 1e-12);
  // Identical gradients agree perfectly; opposite ones (with a third to break g_hat = 0) conflict.
  const float same[6] = {1, -2, 3, 1, -2, 3};
  EXPECT_NEAR(HarmonyScore(same, 2, 3).averaged, 1.0, 1e-12);
}

}  // namespace
}  // namespace harmodt::masks
