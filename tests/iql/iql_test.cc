// MTIQL (iql/, train/iql_trainer.h, docs/mtiql.md): IQL's losses on hand-computed values, IQL
// against behaviour cloning on a one-step task with a good and a bad action, exact resume, the
// parameter count against MTBC's, and `harmodt train --method mtiql` + `harmodt eval` end to end.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "harmodt/core/jsonl.h"
#include "harmodt/core/rng.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/eval/evaluator.h"
#include "harmodt/iql/agent.h"
#include "harmodt/iql/losses.h"
#include "harmodt/run/loader.h"
#include "harmodt/train/iql_trainer.h"
#include "support/cli.h"
#include "support/random_data.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::iql {
namespace {

using harmodt::testing::FreshTempDir;
using train::IqlTrainer;

TEST(IqlLoss, ExpectileOnHandComputedValues) {
  const torch::Tensor u = torch::tensor({-2.0f, -0.5f, 0.0f, 1.0f, 3.0f});
  // tau 0.7: weight 0.3 below zero, 0.7 at and above it:
  // (0.3*4 + 0.3*0.25 + 0 + 0.7*1 + 0.7*9) / 5 = (1.2 + 0.075 + 0.7 + 6.3) / 5 = 1.655
  EXPECT_NEAR(ExpectileLoss(u, 0.7).item<double>(), 1.655, 1e-6);
  // tau 0.3 mirrors it: (0.7*4 + 0.7*0.25 + 0.3*1 + 0.3*9) / 5 = (2.8 + 0.175 + 0.3 + 2.7) / 5 = 1.195
  EXPECT_NEAR(ExpectileLoss(u, 0.3).item<double>(), 1.195, 1e-6);
  // tau 0.5 is half the mean squared error: 0.5 * (4 + 0.25 + 0 + 1 + 9) / 5 = 1.425
  EXPECT_NEAR(ExpectileLoss(u, 0.5).item<double>(), 1.425, 1e-6);
  EXPECT_NEAR(ExpectileLoss(u, 0.5).item<double>(), 0.5 * (u * u).mean().item<double>(), 1e-7);
  // Its gradient: 2 |tau - 1(u<0)| u / n.
  const torch::Tensor x = u.clone().requires_grad_();
  ExpectileLoss(x, 0.7).backward();
  const std::vector<double> want = {2 * 0.3 * -2 / 5.0, 2 * 0.3 * -0.5 / 5.0, 0, 2 * 0.7 * 1 / 5.0,
                                    2 * 0.7 * 3 / 5.0};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(x.grad()[i].item<double>(), want[i], 1e-6) << i;
}

TEST(IqlLoss, AdvantageWeightsAndGaussianLogProb) {
  const torch::Tensor w = AdvantageWeights(torch::tensor({-1.0f, 0.0f, 2.0f}), 3.0, 100.0);
  EXPECT_NEAR(w[0].item<double>(), std::exp(-3.0), 1e-6);
  EXPECT_NEAR(w[1].item<double>(), 1.0, 1e-7);
  EXPECT_NEAR(w[2].item<double>(), 100.0, 1e-5);  // exp(6) = 403 is clipped
  // Two dims: a = (0.5, -1), mean 0, log-std (0, log 2): -0.125 - 0.5 log 2pi + (-0.125 - log 2 - 0.5 log
  // 2pi)
  const torch::Tensor lp = GaussianLogProb(torch::tensor({{0.5f, -1.0f}}), torch::zeros({1, 2}),
                                           torch::tensor({0.0f, static_cast<float>(std::log(2.0))}));
  EXPECT_NEAR(lp[0].item<double>(), -0.25 - std::log(2.0) - std::log(2 * M_PI), 1e-5);
}

// One task, one step from one state: half of the episodes take a = +0.5 for reward 1, half
// a = -0.5 for reward 0 (a bandit; one state, so no network can tell the episodes apart).
data::Dataset GoodAndBadAction(int episodes) {
  data::Dataset ds;
  ds.family = "synthetic";
  ds.obs_dim = 2, ds.act_dim = 1, ds.horizon = 1;
  data::TaskData td;
  td.name = "bandit";
  for (int e = 0; e < episodes; ++e) {
    const bool good = e % 2 == 0;
    data::Episode ep;
    ep.length = 1;
    ep.obs = {0.0f, 0.0f};
    ep.actions = {good ? 0.5f : -0.5f};
    ep.rewards = {good ? 1.0f : 0.0f};
    ep.terminals = {1}, ep.truncations = {0}, ep.success = {0};
    td.episodes.push_back(ep);
  }
  ds.tasks.push_back(td);
  return ds;
}

run::RunConfig ToyConfig(double beta) {
  run::RunConfig c;
  c.method = "mtiql";
  c.train.steps = 1500;
  c.train.threads = 1;
  c.iql.hidden = 32;
  c.iql.batch_size = 64;
  c.iql.beta = beta;
  c.iql.actor_lr = c.iql.critic_lr = c.iql.value_lr = 1e-3;
  c.iql.actor_schedule = "constant";
  c.iql.reward_norm = "none";
  return c;
}

// The action of a trained agent at the toy task's state (normalised: 0), and its V there.
double ActionAt0(IqlTrainer& t, double* v = nullptr) {
  torch::NoGradGuard ng;
  const torch::Tensor s = torch::zeros({1, 2}), ids = torch::zeros({1}, torch::kLong);
  if (v) *v = t.agent().Value(s, ids).item<double>();
  return t.agent().Act(s, ids).item<double>();
}

// IQL's advantage weights move the actor to the good action; behaviour cloning (beta = 0: every
// weight 1, the same networks and data) learns the mean of the two.
TEST(Iql, BeatsBehaviourCloningOnAGoodAndABadAction) {
  const data::Dataset ds = GoodAndBadAction(200);
  IqlTrainer iql(ToyConfig(3.0), ds), bc(ToyConfig(0.0), ds);
  while (iql.step() < 1500) iql.TrainStep(0), bc.TrainStep(0);
  double v = 0;
  const double a_iql = ActionAt0(iql, &v), a_bc = ActionAt0(bc);
  std::cout << "IQL action " << a_iql << ", BC action " << a_bc << ", V " << v << "\n";
  // The 0.7-expectile of Q in {0, 1} at equal shares: 0.7 (1 - V) = 0.3 V, V = 0.7 (the training
  // episodes lack the 5 best, held out as prompts: 95 good of 195, V = 0.69).
  EXPECT_NEAR(v, 0.69, 0.08);
  // Weights exp(3 * 0.31) vs exp(-3 * 0.69): the weighted mean is 0.45.
  EXPECT_GT(a_iql, 0.35);
  EXPECT_LT(std::fabs(a_bc), 0.1);
  torch::NoGradGuard ng;
  const torch::Tensor s = torch::zeros({2, 2}), ids = torch::zeros({2}, torch::kLong);
  const torch::Tensor q = iql.agent().MinQ(s, ids, torch::tensor({{0.5f}, {-0.5f}}));
  EXPECT_NEAR(q[0].item<double>(), 1.0, 0.1);
  EXPECT_NEAR(q[1].item<double>(), 0.0, 0.1);
}

run::RunConfig ResumeConfig() {
  run::RunConfig c;
  c.method = "mtiql";
  c.train.steps = 12;
  c.train.threads = 1;
  c.train.log_every = 3;
  c.train.checkpoint_every = 1000;
  c.train.task_order = "uniform";  // the sampler stream draws the tasks too
  c.iql.hidden = 16;
  c.iql.batch_size = 32;
  return c;
}

void ExpectSameTensors(const std::vector<model::NamedParam>& a, const std::vector<model::NamedParam>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].name, b[k].name);
    EXPECT_TRUE(torch::equal(a[k].tensor, b[k].tensor)) << a[k].name;
  }
}

TEST(Iql, InterruptedRunIsBitIdenticalToUninterrupted) {
  const data::Dataset ds = harmodt::testing::SyntheticTasks(3);
  const std::string straight = FreshTempDir("straight"), parts = FreshTempDir("parts");
  IqlTrainer a(ResumeConfig(), ds);
  a.Run(straight, false);
  IqlTrainer(ResumeConfig(), ds).Run(parts, false, 6);
  EXPECT_EQ(run::Checkpoint::ReadHeader(parts + "/checkpoint").step, 6);
  IqlTrainer b(ResumeConfig(), ds);
  b.Run(parts, false);
  ASSERT_EQ(b.step(), 12);
  ExpectSameTensors(a.agent().params(), b.agent().params());
  ExpectSameTensors(a.agent().targets(), b.agent().targets());
  for (size_t k = 0; k < a.agent().adam_m().size(); ++k) {
    EXPECT_TRUE(torch::equal(a.agent().adam_m()[k], b.agent().adam_m()[k])) << k;
    EXPECT_TRUE(torch::equal(a.agent().adam_v()[k], b.agent().adam_v()[k])) << k;
  }
  EXPECT_EQ(a.Header().rng, b.Header().rng);
  // The loss terms of metrics.jsonl agree line by line (the throughput does not).
  std::vector<nlohmann::json> la, lb;
  core::ForEachJsonLine(straight + "/metrics.jsonl", [&](const nlohmann::json& j) { la.push_back(j); });
  core::ForEachJsonLine(parts + "/metrics.jsonl", [&](const nlohmann::json& j) { lb.push_back(j); });
  ASSERT_EQ(la.size(), 4u);
  ASSERT_EQ(la.size(), lb.size());
  for (size_t i = 0; i < la.size(); ++i)
    for (const char* k :
         {"step", "task", "iql/value_loss", "iql/actor_loss", "iql/critic_loss", "iql/adv_mean"})
      EXPECT_EQ(la[i][k], lb[i][k]) << i << " " << k;
  // The run moved: the trained weights are not the initial ones, and another seed trains others.
  IqlTrainer fresh(ResumeConfig(), ds);
  EXPECT_FALSE(torch::equal(fresh.agent().params()[0].tensor, a.agent().params()[0].tensor));
  // A loaded run acts as the trainer's weights.
  run::LoadedRun loaded = run::LoadRun(straight);
  ASSERT_NE(loaded.iql, nullptr);
  EXPECT_TRUE(loaded.model.is_empty());
  ExpectSameTensors(a.agent().params(), loaded.iql->params());
  // A resume with other settings is refused, naming the key.
  run::RunConfig other = ResumeConfig();
  other.iql.expectile = 0.9;
  try {
    IqlTrainer(other, ds).Run(straight, false);
    ADD_FAILURE() << "resumed with another iql.expectile";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("iql.expectile (0.7 -> 0.9)"), std::string::npos) << e.what();
  }
}

// iql.hidden = 0: one width for the four networks, the count nearest MTBC's at the same model.*
// settings. Within 0.5% at MT10 and MT50 sizes for the small and paper presets.
TEST(Iql, ParameterCountMatchesMtbc) {
  struct Suite {
    const char* name;
    int S, A, N;
  };
  for (const Suite& s : {Suite{"mt10", 39, 4, 10}, Suite{"mt50", 39, 4, 50}, Suite{"cheetah-vel", 20, 6, 35}})
    for (const char* preset : {"small", "paper"}) {
      run::RunConfig c;
      c.method = "mtiql";
      c.model.ApplyPreset(preset);
      run::ParseMethod("mtiql").Apply(c);
      run::RunConfig m;  // MTBC's own resolution of the same settings
      m.method = "mtbc";
      m.model.ApplyPreset(preset);
      run::ParseMethod("mtbc").Apply(m);
      const int64_t mtbc = model::PromptDT(m.model, s.S, s.A, s.N)->NumParams();
      EXPECT_EQ(MtbcParams(c.model, s.S, s.A, s.N), mtbc);
      const int h = ResolveHidden(c.iql, c.model, s.S, s.A, s.N);
      torch::manual_seed(0);
      const Agent agent(c.iql, s.S, s.A, s.N, h);
      EXPECT_EQ(agent.NumParams(), AgentParams(s.S, s.A, s.N, h, c.iql.hidden_layers));
      const double rel = std::fabs(static_cast<double>(agent.NumParams() - mtbc)) / static_cast<double>(mtbc);
      std::cout << s.name << " " << preset << ": MTBC " << mtbc << " parameters, MTIQL " << agent.NumParams()
                << " (hidden " << h << " x " << c.iql.hidden_layers << "), relative difference " << rel
                << "\n";
      EXPECT_LT(rel, 0.005) << s.name << " " << preset;
      // One unit wider or narrower is farther from MTBC's count.
      const auto off = [&](int w) { return std::llabs(AgentParams(s.S, s.A, s.N, w, 2) - mtbc); };
      EXPECT_LE(off(h), off(h + 1));
      EXPECT_LE(off(h), off(h - 1));
    }
}

TEST(IqlCli, TrainAndEvalWriteTheUsualFiles) {
  const std::string d = FreshTempDir("cli", harmodt::testing::Create::kYes);
  const data::Dataset ds = harmodt::testing::RandomCheetahData({0, 1}, 3, 12);
  data::WriteHdf5(d + "/cv.h5", ds);
  const std::string run = d + "/run";
  const std::string train =
      "train --data " + d + "/cv.h5 --method mtiql --steps 20 --out " + run +
      " --threads 1 --quiet --set iql.hidden=16 --set iql.batch_size=16 --set train.log_every=5"
      " --set train.eval_every=10 --set train.eval_episodes=1";
  auto r = harmodt::testing::RunCli(train);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("MTBC at these model.* settings"), std::string::npos) << r.out;
  const nlohmann::json cfg = nlohmann::json::parse(std::ifstream(run + "/config.json"));
  EXPECT_EQ(cfg["method"], "mtiql");
  EXPECT_EQ(cfg["iql"]["hidden"], 16);
  EXPECT_EQ(cfg["iql"]["expectile"], 0.7);
  int records = 0, evals = 0;
  core::ForEachJsonLine(run + "/metrics.jsonl", [&](const nlohmann::json& j) {
    if (j.contains("iql/value_loss")) {
      ++records;
      EXPECT_TRUE(j["iql/critic_loss"].is_number());
    }
    if (j.contains("eval/mean")) ++evals;
  });
  EXPECT_EQ(records, 4);
  EXPECT_EQ(evals, 2);  // steps 10 and 20
  EXPECT_TRUE(std::filesystem::exists(run + "/checkpoint.best"));
  EXPECT_EQ(run::Checkpoint::ReadHeader(run + "/checkpoint").step, 20);

  r = harmodt::testing::RunCli("eval " + run + " --episodes 1 --max-steps 5 --seeds 0,1 --threads 1 --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(run + "/eval.json"));
  EXPECT_EQ(j["format"], "harmodt-eval");
  EXPECT_EQ(j["method"], "mtiql");
  EXPECT_EQ(j["family"], "cheetah-vel");
  EXPECT_EQ(j["step"], 20);
  EXPECT_EQ(j["timing"]["engine"], "libtorch");
  ASSERT_EQ(j["tasks"].size(), 2u);
  ASSERT_EQ(j["episodes"].size(), 4u);  // 2 tasks x 2 seeds x 1 episode
  const envs::Family& f = envs::FindFamily("cheetah-vel");
  for (size_t i = 0; i < 4; ++i) {
    const nlohmann::json& e = j["episodes"][i];
    EXPECT_EQ(e["task"], j["tasks"][i / 2]["name"]);
    EXPECT_EQ(e["seed"], i % 2);
    EXPECT_EQ(e["length"], 5);
    EXPECT_TRUE(e["return"].is_number() && e.contains("success"));
    EXPECT_EQ(e["env_seed"], core::EvalEpisodeSeed(i % 2, f.TaskIndex(e["task"]), 0));
  }
  // The library's evaluation of the loaded run gives the same returns.
  run::LoadedRun loaded = run::LoadRun(run);
  eval::EvalOptions o;
  o.episodes = 1, o.max_steps = 5, o.seeds = {0, 1}, o.threads = 2;
  const eval::EvalResult lib = eval::Evaluate(loaded.Snapshot(), ds, o);
  for (size_t i = 0; i < 4; ++i)
    EXPECT_EQ(j["episodes"][i]["return"].get<double>(), lib.episodes[i].ret) << i;

  // Rerunning the finished command trains nothing more; bad input exits 2 naming the key or flag.
  r = harmodt::testing::RunCli(train);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("resuming"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("train --data " + d + "/cv.h5 --method mtiql --steps 2 --out " + d +
                               "/bad --set iql.nope=1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("iql.nope"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("train --data " + d + "/cv.h5 --method mtbc --steps 2 --out " + d +
                               "/bad --set iql.beta=1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("iql.beta: the iql.* keys are settings of --method mtiql"), std::string::npos)
      << r.out;
  r = harmodt::testing::RunCli("train --data " + d + "/missing.h5 --method mtiql --steps 2 --out " + d +
                               "/bad");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("missing.h5"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("train --data " + d + "/cv.h5 --method mtiql --steps 2 --out " + d +
                               "/bad --set iql.reward_norm=sometimes");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("iql.reward_norm 'sometimes'"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("eval " + run + " --engine packed --max-steps 2 --quiet");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("libtorch only"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("export " + run + " --task " + ds.tasks[0].name + " --out " + d + "/p.hdtp");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("MLP actor"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace harmodt::iql
