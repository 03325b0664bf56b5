// The mask-interval records in metrics.jsonl: every method logs the averaged harmony
// score on the same schedule; HarmoDT-F logs the parts of H, the agreement share and mask
// movement; HarmoDT-R's masks do not move; MTBC ignores the return-to-go.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "harmodt/data/synthetic.h"
#include "harmodt/train/trainer.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::train {
namespace {

run::RunConfig Tiny(const std::string& method) {
  run::RunConfig c = harmodt::testing::TinyRunConfig(method, 18);
  c.train.log_every = 100;
  c.masks.eta_max = 40;
  return c;
}

// The metrics.jsonl records that carry masks/harmony.
std::vector<nlohmann::json> MaskRecords(const std::string& dir) {
  std::ifstream in(dir + "/metrics.jsonl");
  std::vector<nlohmann::json> out;
  std::string line;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line);
    if (j.contains("masks/harmony")) out.push_back(j);
  }
  return out;
}

TEST(Diagnostics, EveryMethodLogsHarmonyOnTheMaskSchedule) {
  data::SyntheticConfig sc;
  sc.tasks = 3;
  auto ds = data::MakeSyntheticDataset(sc);
  for (const char* m : {"harmodt-f", "harmodt-r", "prompt-dt", "mtdt", "mtbc"}) {
    SCOPED_TRACE(m);
    const std::string dir = harmodt::testing::FreshTempDir(std::string("diag-") + m);
    Trainer t(Tiny(m), ds);
    t.Run(dir, false);
    const auto recs = MaskRecords(dir);
    ASSERT_EQ(recs.size(), 3u);  // steps 6, 12, 18
    for (size_t k = 0; k < recs.size(); ++k) {
      EXPECT_EQ(recs[k]["step"].get<int64_t>(), 6 * static_cast<int64_t>(k + 1));
      const double h = recs[k]["masks/harmony"].get<double>();
      EXPECT_GE(h, -1.0);
      EXPECT_LE(h, 1.0);
      EXPECT_EQ(recs[k]["masks/per_task"]["harmony"].size(), 3u);
    }
    const bool masked = std::string(m).rfind("harmodt", 0) == 0;
    EXPECT_EQ(recs[0].contains("masks/self_overlap"), masked);
    EXPECT_EQ(recs[0].contains("masks/agreement_share"), std::string(m) == "harmodt-f");
    EXPECT_FALSE(recs.back().contains("masks/a_part"));  // alpha_E = 0: nothing selected, nothing to log
  }
}

TEST(Diagnostics, LearnedMasksMoveAndRandomOnesDoNot) {
  data::SyntheticConfig sc;
  sc.tasks = 3;
  auto ds = data::MakeSyntheticDataset(sc);
  const std::string fdir = harmodt::testing::FreshTempDir("diag-move-f");
  Trainer f(Tiny("harmodt-f"), ds);
  f.Run(fdir, false);
  const auto fr = MaskRecords(fdir);
  // alpha at step 6 of 18 = ceil(40 * (1 - cos(2 pi / 3)) / 2) = 30; every task prunes and recovers 30.
  EXPECT_EQ(fr[0]["masks/alpha"].get<int64_t>(), 30);
  EXPECT_DOUBLE_EQ(fr[0]["masks/changed_since_init"].get<double>(), 60.0);
  EXPECT_LT(fr[0]["masks/self_overlap"].get<double>(), 1.0);
  const double share = fr[0]["masks/agreement_share"].get<double>();
  EXPECT_GE(share, 0.0);
  EXPECT_LE(share, 1.0);
  EXPECT_GT(fr[0]["masks/a_part"].get<double>(), 0.0);
  EXPECT_GT(fr[0]["masks/i_part"].get<double>(), 0.0);
  // The random expectation at the ERK counts is close to the measured overlap of the ERK draws.
  const std::string rdir = harmodt::testing::FreshTempDir("diag-move-r");
  Trainer r(Tiny("harmodt-r"), ds);
  r.Run(rdir, false);
  for (const auto& rec : MaskRecords(rdir)) {
    EXPECT_DOUBLE_EQ(rec["masks/changed_since_init"].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(rec["masks/self_overlap"].get<double>(), 1.0);
    EXPECT_NEAR(rec["masks/pairwise_overlap"].get<double>(), rec["masks/random_overlap"].get<double>(), 0.05);
  }
}

// The periodic evaluation at a mask-update step comes before that step's update, so it measures the
// masks the weights were trained with; and the evaluation does not change what is trained.
TEST(Diagnostics, AnEvaluationSeesTheMasksBeforeItsStepsUpdate) {
  data::SyntheticConfig sc;
  sc.tasks = 3;
  auto ds = data::MakeSyntheticDataset(sc);
  run::RunConfig c = Tiny("harmodt-f");
  c.train.eval_every = 6;  // steps 6, 12, 18: each a mask-update step
  Trainer t(c, ds);
  const std::vector<uint64_t> erk = t.task_masks().bits();
  std::map<int64_t, std::vector<uint64_t>> seen;
  t.SetEvalHook([&](const run::Snapshot& s) {
    seen[s.step] = s.masks->bits();
    return 0.0;
  });
  t.Run(harmodt::testing::FreshTempDir("eval-order"), false);
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_TRUE(seen.at(6) == erk) << "step 6's evaluation saw the ERK masks, not step 6's update";
  EXPECT_FALSE(seen.at(12) == erk) << "step 12's evaluation saw step 6's update (alpha 30)";
  EXPECT_TRUE(seen.at(18) == t.task_masks().bits()) << "alpha_E = 0: the last update changes nothing";
  Trainer u(c, ds);  // the same run without an evaluation
  u.Run(harmodt::testing::FreshTempDir("no-eval"), false);
  EXPECT_TRUE(u.task_masks().bits() == t.task_masks().bits());
  const auto tp = t.model()->AllParams(), up = u.model()->AllParams();
  ASSERT_EQ(tp.size(), up.size());
  for (size_t i = 0; i < tp.size(); ++i) EXPECT_TRUE(torch::equal(tp[i].tensor, up[i].tensor)) << tp[i].name;
}

TEST(Diagnostics, MtbcIgnoresTheReturnToGo) {
  data::SyntheticConfig sc;
  sc.tasks = 2;
  auto ds = data::MakeSyntheticDataset(sc);
  for (const char* m : {"mtbc", "mtdt"}) {
    Trainer t(Tiny(m), ds);
    EXPECT_EQ(t.config().model.return_conditioning, std::string(m) == "mtdt");
    EXPECT_EQ(t.config().model.prompt_length, 0);
    EXPECT_GT(t.config().model.task_embed_dim, 0);
    // Same batch, two different return-to-go inputs: MTBC's actions do not change, MTDT's do.
    data::Batch b;
    std::mt19937_64 rng(3);
    data::SegmentSampler s(ds, t.config().sampler, t.config().model.context, 0);
    s.Sample(0, 2, rng, &b);
    auto mk = [&](float scale) {
      model::TensorBatch tb;
      const int64_t B = b.B, K = b.K;
      tb.states = torch::from_blob(b.states.data(), {B, K, b.S}).clone();
      tb.actions = torch::from_blob(b.actions.data(), {B, K, b.A}).clone();
      tb.rtg = torch::from_blob(b.rtg.data(), {B, K, 1}).clone() * scale + scale;
      tb.mask = torch::from_blob(b.mask.data(), {B, K}).clone();
      tb.timesteps = torch::from_blob(b.timesteps.data(), {B, K}, torch::kLong).clone();
      tb.task_ids = torch::from_blob(b.task_ids.data(), {B}, torch::kLong).clone();
      return tb;
    };
    t.model()->eval();
    torch::NoGradGuard ng;
    const auto a1 = t.model()->Forward(mk(1.0f)), a2 = t.model()->Forward(mk(7.0f));
    EXPECT_EQ(torch::equal(a1, a2), std::string(m) == "mtbc") << m;
  }
}

}  // namespace
}  // namespace harmodt::train
