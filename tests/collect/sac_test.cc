// Tests of the SAC learner: replay ring, save/load, config checks, and that it actually learns a
// tiny control task (a broken update rule fails this).
#include "harmodt/collect/sac.h"

#include <gtest/gtest.h>

#include <chrono>

#include "harmodt/collect/collector.h"
#include "harmodt/collect/replay_buffer.h"
#include "harmodt/core/error.h"
#include "harmodt/core/torch_setup.h"
#include "point_env.h"

namespace harmodt::collect {
namespace {

TEST(ReplayBuffer, RingWrapsAndSamplesOnlyStoredRows) {
  ReplayBuffer buf(/*capacity=*/5, /*obs_dim=*/1, /*act_dim=*/1, torch::kCPU, /*seed=*/3);
  std::vector<float> o = {1, 2, 3, 4}, a = {1, 2, 3, 4}, r = {1, 2, 3, 4}, n = {1, 2, 3, 4}, d = {0, 1, 0, 0};
  buf.Add(3, o.data(), a.data(), r.data(), n.data(), d.data());
  EXPECT_EQ(buf.Size(), 3);
  auto b = buf.Sample(64);
  EXPECT_LE(b.obs.max().item<float>(), 3.0f);
  // Row with value 2 was terminated: not_done must be 0 exactly there.
  auto is2 = b.obs.eq(2.0f);
  EXPECT_TRUE(torch::equal(b.not_done.masked_select(is2), torch::zeros_like(b.not_done.masked_select(is2))));
  EXPECT_TRUE(torch::equal(b.obs, b.rewards));                   // rows stay aligned across fields
  buf.Add(4, o.data(), a.data(), r.data(), n.data(), d.data());  // wraps: rows now 3,4,3,1,2
  EXPECT_EQ(buf.Size(), 5);
  auto c = buf.Sample(256);
  EXPECT_TRUE(torch::equal(c.obs, c.next_obs));
  EXPECT_GE(c.obs.min().item<float>(), 1.0f);
}

TEST(SacConfig, ValidateNamesTheKey) {
  SacConfig c;
  c.gamma = 1.5;
  try {
    c.Validate();
    FAIL() << "expected UsageError";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("sac.gamma"), std::string::npos);
  }
}

TEST(Sac, SaveLoadGivesIdenticalActionsAndUpdates) {
  core::ConfigureTorch(1);
  SacConfig cfg;
  cfg.hidden = 16;
  Sac a(3, 2, cfg, torch::kCPU, 1), b(3, 2, cfg, torch::kCPU, 2);
  ReplayBuffer buf(64, 3, 2, torch::kCPU, 5);
  std::vector<float> o(48), act(32), r(16), d(16, 0.f);
  for (size_t i = 0; i < o.size(); ++i) o[i] = std::sin(0.3 * i);
  for (size_t i = 0; i < act.size(); ++i) act[i] = std::cos(0.7 * i);
  buf.Add(16, o.data(), act.data(), r.data(), o.data(), d.data());
  auto batch = buf.Sample(8);
  a.Update(batch);
  torch::serialize::OutputArchive out;
  a.Save(out);
  std::stringstream ss;
  out.save_to(ss);
  torch::serialize::InputArchive in;
  in.load_from(ss);
  b.Load(in);
  torch::manual_seed(14);
  auto obs = torch::randn({4, 3});
  EXPECT_TRUE(torch::equal(a.Act(obs, true), b.Act(obs, true)));
  EXPECT_EQ(b.Updates(), 1);
  auto sa = a.Update(batch), sb = b.Update(batch);  // same generator state -> same update
  EXPECT_DOUBLE_EQ(sa.q_loss, sb.q_loss);
  EXPECT_TRUE(torch::equal(a.Act(obs, false), b.Act(obs, false)));
}

// SAC on the point task: the random phase scores about -12 per episode, the scripted expert
// about -2.5; a working SAC gets close to the expert within 4000 steps.
TEST(Sac, LearnsThePointTask) {
  auto t0 = std::chrono::steady_clock::now();
  envs::Family fam = testing::PointFamily(false);
  CollectConfig cfg;
  cfg.transitions_per_task = 4000;
  cfg.expert_episodes = 20;
  cfg.seed = 11;
  cfg.progress = false;
  cfg.sac.hidden = 64;
  cfg.sac.gamma = 0.9;
  cfg.sac.random_steps = 500;
  cfg.sac.update_after = 500;
  cfg.sac.batch_size = 64;
  cfg.sac.init_alpha = 0.1;
  core::ConfigureTorch(1);
  TaskCollection c = CollectTask(fam, 0, CollectorKind::kSac, cfg);
  const auto& eps = c.run.episodes;
  ASSERT_GE(eps.size(), 200u);
  SliceStats random_phase = ComputeSliceStats(eps, 0, 500 / testing::PointEnv::kHorizon);
  SliceStats last = ComputeSliceStats(eps, eps.size() - 20, eps.size());
  std::printf("random %.2f  last-20 %.2f  final %.2f  (%.1f s)\n", random_phase.mean_return, last.mean_return,
              c.report.final_policy.mean_return,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_LT(random_phase.mean_return, -8.0);
  EXPECT_GT(c.report.final_policy.mean_return, -4.0);
  EXPECT_GT(last.mean_return, -5.0);
  EXPECT_LT(c.report.final_terms.at("dist"), 0.2);
  EXPECT_GT(c.report.updates, 3000);
}

}  // namespace
}  // namespace harmodt::collect
