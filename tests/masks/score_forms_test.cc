// The pruning-score forms of masks.score (paper, reference, normalized) on hand-computed cases, and
// the mask-update diagnostics (parts of H, agreement share) on constructed ones.
#include <gtest/gtest.h>

#include <cmath>

#include "harmodt/core/error.h"
#include "harmodt/masks/mask_updater.h"

namespace harmodt::masks {
namespace {

TaskMasks OneTask(const std::vector<int>& on) {
  const int64_t n = static_cast<int64_t>(on.size());
  TaskMasks m(1, {LayerInfo{"w", {n}, 0, n}});
  for (int64_t j = 0; j < n; ++j) m.Set(0, j, on[j]);
  return m;
}

// Five active entries. A = g * g_hat = {-0.5, 0.2, 0.0, 0.3, -0.1}; g^2 = {0.25, 0.04, 0.01, 0.09, 0.01}.
const float kG[5] = {0.5f, 0.2f, -0.1f, 0.3f, 0.1f};
const float kGhat[5] = {-1.0f, 1.0f, 0.0f, 1.0f, -1.0f};
const float kTheta[5] = {0.4f, 0.1f, 2.0f, 0.05f, 0.3f};

TEST(ScoreForm, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(ParseScoreForm("paper"), ScoreForm::kPaper);
  EXPECT_EQ(ParseScoreForm("reference"), ScoreForm::kReference);
  EXPECT_EQ(ParseScoreForm("normalized"), ScoreForm::kNormalized);
  EXPECT_THROW(ParseScoreForm("ranks"), core::UsageError);
  EXPECT_EQ(ScoreFormName(ScoreForm::kNormalized), "normalized");
}

TEST(ScoreForm, PaperFisherDividesByTheLoss) {
  // H = A + lambda (g / L)^2 with lambda = 1, L = 0.5: (g / L)^2 = 4 g^2 = {1, 0.16, 0.04, 0.36, 0.04}.
  // H = {0.5, 0.36, 0.04, 0.66, -0.06} -> the two smallest: j4 (-0.06), j2 (0.04).
  TaskMasks m = OneTask({1, 1, 1, 1, 1});
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kFisher;
  cfg.lambda = 1.0;
  EXPECT_EQ(MaskUpdater(cfg).PruneSet(m.row(0), 5, kG, kGhat, kTheta, 0.5, 2), (std::vector<int64_t>{4, 2}));
  const ScoreCoefficients c = MaskUpdater(cfg).Coefficients({}, 0.5);
  EXPECT_DOUBLE_EQ(c.a, 1.0);
  EXPECT_DOUBLE_EQ(c.b, 4.0);
}

TEST(ScoreForm, ReferenceIsGammaAPlusSquaredGradient) {
  // H = gamma A + g^2 with gamma = 10 (the loss does not enter):
  //   {-5 + 0.25, 2 + 0.04, 0 + 0.01, 3 + 0.09, -1 + 0.01} = {-4.75, 2.04, 0.01, 3.09, -0.99}
  //   -> j0, j4, then j2.
  TaskMasks m = OneTask({1, 1, 1, 1, 1});
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kFisher;
  cfg.form = ScoreForm::kReference;
  cfg.gamma = 10;
  cfg.lambda = 123;  // unused by this form
  EXPECT_EQ(MaskUpdater(cfg).PruneSet(m.row(0), 5, kG, kGhat, kTheta, 0.5, 3),
            (std::vector<int64_t>{0, 4, 2}));
  // The paper form at the same inputs (lambda 10, L = 1) ranks by A + 10 g^2 =
  //   {2.0, 0.6, 0.1, 1.2, 0.0} -> j4, j2: a different prune set.
  cfg.form = ScoreForm::kPaper;
  cfg.lambda = 10;
  EXPECT_EQ(MaskUpdater(cfg).PruneSet(m.row(0), 5, kG, kGhat, kTheta, 1.0, 2), (std::vector<int64_t>{4, 2}));
}

TEST(ScoreForm, NormalizedZScoresBothTermsOverActiveEntries) {
  // Magnitude importance, active entries {0, 1, 3, 4} (j2 inactive):
  //   A = {-0.5, 0.2, 0.3, -0.1}: mean -0.025, var = (0.225625 + 0.050625 + 0.105625 + 0.005625) / 4
  //     = 0.096875, sd = 0.311247...
  //   I = |theta| = {0.4, 0.1, 0.05, 0.3}: mean 0.2125, var = (0.03515625 + 0.01265625 + 0.02640625 +
  //     0.00765625) / 4 = 0.02046875, sd = 0.143069...
  //   H = A / sd_A + lambda I / sd_I with lambda = 1:
  //     j0: -1.6064 + 2.7958 = 1.1894; j1: 0.6426 + 0.6990 = 1.3416;
  //     j3: 0.9639 + 0.3495 = 1.3134;  j4: -0.3213 + 2.0969 = 1.7756
  //   -> smallest two: j0, j3.
  TaskMasks m = OneTask({1, 1, 0, 1, 1});
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kMagnitude;
  cfg.form = ScoreForm::kNormalized;
  cfg.lambda = 1;
  MaskUpdater up(cfg);
  const ScoreMoments mom = up.Moments(m.row(0), 5, kG, kGhat, kTheta);
  EXPECT_EQ(mom.count, 4);
  const ScoreCoefficients c = up.Coefficients(mom, 0.5);
  EXPECT_NEAR(c.a, 1.0 / std::sqrt(0.096875), 1e-6);
  EXPECT_NEAR(c.b, 1.0 / std::sqrt(0.02046875), 1e-6);
  EXPECT_EQ(up.PruneSet(m.row(0), 5, kG, kGhat, kTheta, 0.5, 2), (std::vector<int64_t>{0, 3}));
  // Scaling every gradient by 1000 (A by 1e6) changes nothing in this form; it does in the paper form.
  float g_big[5], ghat_big[5];
  for (int j = 0; j < 5; ++j) g_big[j] = kG[j] * 1000, ghat_big[j] = kGhat[j] * 1000;
  EXPECT_EQ(up.PruneSet(m.row(0), 5, g_big, ghat_big, kTheta, 0.5, 2), (std::vector<int64_t>{0, 3}));
  cfg.form = ScoreForm::kPaper;
  // Paper form, lambda 1: A + |theta| = {-0.1, 0.3, 0.35, 0.2} -> j0, j4 at this scale ...
  EXPECT_EQ(MaskUpdater(cfg).PruneSet(m.row(0), 5, kG, kGhat, kTheta, 0.5, 2), (std::vector<int64_t>{0, 4}));
  // ... and pure agreement order (j0, j4 stays but by A alone) at the large scale: A decides.
  EXPECT_EQ(MaskUpdater(cfg).PruneSet(m.row(0), 5, g_big, ghat_big, kTheta, 0.5, 3),
            (std::vector<int64_t>{0, 4, 1}));
}

TEST(ScoreForm, RankBalancesTheTermsByRank) {
  // Magnitude importance, active {0, 1, 3, 4}: A = {-0.5, 0.2, 0.3, -0.1}, |theta| = {0.4, 0.1, 0.05, 0.3}.
  // rank(A) / 4: j0 0, j4 0.25, j1 0.5, j3 0.75; rank(I) / 4: j3 0, j1 0.25, j4 0.5, j0 0.75.
  // lambda = 2: H = j0 1.5, j1 1.0, j3 0.75, j4 1.25 -> prune j3, j1.
  TaskMasks m = OneTask({1, 1, 0, 1, 1});
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kMagnitude;
  cfg.form = ScoreForm::kRank;
  cfg.lambda = 2;
  MaskUpdater up(cfg);
  std::vector<double> h;
  up.RankScores(m.row(0), 5, kG, kGhat, kTheta, &h);
  ASSERT_EQ(h.size(), 5u);
  EXPECT_DOUBLE_EQ(h[0], 1.5);
  EXPECT_DOUBLE_EQ(h[1], 1.0);
  EXPECT_TRUE(std::isinf(h[2]));  // inactive
  EXPECT_DOUBLE_EQ(h[3], 0.75);
  EXPECT_DOUBLE_EQ(h[4], 1.25);
  EXPECT_EQ(up.PruneSet(m.row(0), 5, kG, kGhat, kTheta, 0.5, 2), (std::vector<int64_t>{3, 1}));
  EXPECT_EQ(ParseScoreForm("rank"), ScoreForm::kRank);
  // Through Step (alpha 1): j3 is pruned, the only inactive entry j2 recovered.
  const float dense[5] = {0, 0, 1, 0, 0};
  const double loss[1] = {0.5};
  MaskUpdateInputs in;
  in.theta = kTheta;
  in.g_bar = kG;
  in.loss = loss;
  in.dense_grad = [&](int) { return dense; };
  const auto st = up.Step(m, in, 1);
  EXPECT_EQ(st.changed, (std::vector<int64_t>{1}));
  EXPECT_FALSE(m.Get(0, 3));
  EXPECT_TRUE(m.Get(0, 2));
  // Tied values share their mean rank: I = {1, 1, 1} gets rank 1/3 each ((0 + 1 + 2) / 3 / 3).
  TaskMasks t = OneTask({1, 1, 1});
  const float g[3] = {1, 2, 3}, gh[3] = {1, 1, 1}, th[3] = {1, 1, 1};
  cfg.lambda = 1;
  MaskUpdater(cfg).RankScores(t.row(0), 3, g, gh, th, &h);
  EXPECT_DOUBLE_EQ(h[0], 0.0 + 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(h[2], 2.0 / 3.0 + 1.0 / 3.0);
}

TEST(ScoreForm, ConstantTermGetsZeroWeight) {
  // Every active A equal: sd(A) = 0, so only the importance ranks (no division by zero).
  TaskMasks m = OneTask({1, 1, 1});
  const float g[3] = {1, 1, 1}, ghat[3] = {2, 2, 2}, theta[3] = {0.3f, 0.1f, 0.2f};
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kMagnitude;
  cfg.form = ScoreForm::kNormalized;
  MaskUpdater up(cfg);
  const ScoreCoefficients c = up.Coefficients(up.Moments(m.row(0), 3, g, ghat, theta), 1.0);
  EXPECT_EQ(c.a, 0.0);
  EXPECT_GT(c.b, 0.0);
  EXPECT_EQ(up.PruneSet(m.row(0), 3, g, ghat, theta, 1.0, 1), (std::vector<int64_t>{1}));
}

MaskUpdateInputs Inputs(const float* g, const float* theta, const double* loss, const float* dense) {
  MaskUpdateInputs in;
  in.theta = theta;
  in.g_bar = g;
  in.loss = loss;
  in.dense_grad = [dense](int) { return dense; };
  return in;
}

TEST(Diagnostics, PartsOfHAndAgreementShareOnAKnownCase) {
  // One task: g_hat = g_bar, so A = g^2 >= 0. Magnitude importance with lambda = 1.
  // Active {0, 1, 2, 3}; A = {0.01, 0.04, 0.09, 0.16}, |theta| = {0.5, 0.1, 0.3, 0.2}.
  //   a_part = mean |A| = 0.075; i_part = mean lambda |theta| = 0.275 (ratio A : I = 3 : 11).
  //   H = A + |theta| = {0.51, 0.14, 0.39, 0.36} -> prune 2 = {1, 3}; |theta| alone -> {1, 3}: share 0.
  TaskMasks m = OneTask({1, 1, 1, 1, 0, 0});
  const float g[6] = {0.1f, 0.2f, 0.3f, 0.4f, 0, 0};
  const float theta[6] = {0.5f, 0.1f, 0.3f, 0.2f, 1, 1};
  const float dense[6] = {0, 0, 0, 0, 1, 2};
  const double loss[1] = {1};
  MaskUpdateConfig cfg;
  cfg.importance = Importance::kMagnitude;
  cfg.lambda = 1;
  auto st = MaskUpdater(cfg).Step(m, Inputs(g, theta, loss, dense), 2);
  ASSERT_EQ(st.diag.size(), 1u);
  EXPECT_NEAR(st.diag[0].a_part, 0.075, 1e-7);
  EXPECT_NEAR(st.diag[0].i_part, 0.275, 1e-7);
  EXPECT_DOUBLE_EQ(st.diag[0].agreement_share, 0.0);
  // With the agreement weighted 100x: H = {1.5, 4.1, 9.3, 16.2} -> {0, 1}; |theta| alone -> {1, 3}:
  // one of the two pruned entries (j0) is there because of A -> share 0.5; a_part = 7.5.
  TaskMasks m2 = OneTask({1, 1, 1, 1, 0, 0});
  cfg.agreement_weight = 100;
  st = MaskUpdater(cfg).Step(m2, Inputs(g, theta, loss, dense), 2);
  EXPECT_NEAR(st.diag[0].a_part, 7.5, 1e-5);
  EXPECT_DOUBLE_EQ(st.diag[0].agreement_share, 0.5);
  EXPECT_FALSE(m2.Get(0, 0));
  EXPECT_FALSE(m2.Get(0, 1));
}

TEST(Diagnostics, OffMeansNoExtraWorkAndTheSameMasks) {
  TaskMasks a = OneTask({1, 1, 1, 1, 0, 0}), b = a;
  const float g[6] = {0.1f, -0.2f, 0.3f, 0.4f, 0, 0};
  const float theta[6] = {0.5f, 0.1f, 0.3f, 0.2f, 1, 1};
  const float dense[6] = {0, 0, 0, 0, 1, 2};
  const double loss[1] = {0.3};
  MaskUpdateConfig on, off;
  off.diagnostics = false;
  auto s1 = MaskUpdater(on).Step(a, Inputs(g, theta, loss, dense), 2);
  auto s2 = MaskUpdater(off).Step(b, Inputs(g, theta, loss, dense), 2);
  EXPECT_EQ(a.bits(), b.bits());
  EXPECT_EQ(s1.changed, s2.changed);
  EXPECT_TRUE(s2.diag.empty());
}

}  // namespace
}  // namespace harmodt::masks
