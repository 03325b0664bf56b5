// VectorEnv: identical results for 1 and 2 threads, agreement with single envs, auto and manual
// reset semantics, and input checks.
#include "harmodt/envs/vector_env.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "harmodt/core/error.h"
#include "harmodt/core/rng.h"
#include "harmodt/envs/policies.h"

namespace harmodt::envs {
namespace {

struct Rollout {
  std::vector<float> obs;  // every step's observations, concatenated
  std::vector<double> rewards;
  std::vector<uint8_t> dones;
};

// Steps a vector env of `tasks` for `steps` steps with seeded random actions.
Rollout RunVector(const Family& f, const std::vector<int>& tasks, int threads, int steps, bool auto_reset) {
  auto vec = VectorEnv::Make(f, tasks, {threads, auto_reset});
  const int n = vec->size(), A = vec->act_dim(), O = vec->obs_dim();
  std::vector<uint64_t> seeds;
  for (int i = 0; i < n; ++i) seeds.push_back(100 + i);
  vec->Reset(seeds);
  mujoco::EnvRng rng(9);
  Rollout run;
  for (int t = 0; t < steps; ++t) {
    for (int k = 0; k < n * A; ++k) vec->actions()[k] = static_cast<float>(rng.Uniform(-1.0, 1.0));
    vec->Step();
    run.obs.insert(run.obs.end(), vec->observations(), vec->observations() + n * O);
    for (int i = 0; i < n; ++i) {
      run.rewards.push_back(vec->rewards()[i]);
      run.dones.push_back(vec->terminated()[i] | vec->truncated()[i]);
    }
  }
  return run;
}

TEST(VectorEnv, OneAndTwoThreadsGiveIdenticalResults) {
  const Family& f = FindFamily("cheetah-vel");
  std::vector<int> tasks = {0, 3, 3, 10, 22, 39, 7};
  Rollout one = RunVector(f, tasks, 1, 230, true);  // crosses the 200-step horizon: auto reset
  Rollout two = RunVector(f, tasks, 2, 230, true);
  EXPECT_EQ(one.obs, two.obs);
  EXPECT_EQ(one.rewards, two.rewards);
  EXPECT_EQ(one.dones, two.dones);
  EXPECT_EQ(std::count(one.dones.begin(), one.dones.end(), 1), 7) << "each instance truncated once";
  Rollout ant1 = RunVector(FindFamily("ant-dir"), {1, 2, 3}, 1, 40, true);
  Rollout ant2 = RunVector(FindFamily("ant-dir"), {1, 2, 3}, 2, 40, true);
  EXPECT_EQ(ant1.obs, ant2.obs);
  EXPECT_EQ(ant1.rewards, ant2.rewards);
}

TEST(VectorEnv, MatchesSingleEnvironments) {
  const Family& f = FindFamily("ant-dir");
  std::vector<int> tasks = {4, 9};
  auto vec = VectorEnv::Make(f, tasks, {2, true});
  vec->Reset({11, 12});
  std::vector<std::unique_ptr<Env>> singles;
  std::vector<std::vector<float>> obs;
  for (int i = 0; i < 2; ++i) {
    singles.push_back(f.make(tasks[i]));
    obs.push_back(singles[i]->Reset(11 + i));
    EXPECT_EQ(obs[i], std::vector<float>(vec->observations() + i * 27, vec->observations() + (i + 1) * 27));
  }
  for (int t = 0; t < 20; ++t) {
    double rewards[2];
    for (int i = 0; i < 2; ++i) {
      std::vector<float> a(8, 0.3f * ((t + i) % 3 - 1));
      std::copy(a.begin(), a.end(), vec->actions() + 8 * i);
      StepResult r = singles[i]->Step(a);
      obs[i] = r.obs;
      rewards[i] = r.reward;
    }
    vec->Step();
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(obs[i], std::vector<float>(vec->observations() + i * 27, vec->observations() + (i + 1) * 27));
      ASSERT_EQ(rewards[i], vec->rewards()[i]);
    }
  }
}

TEST(VectorEnv, ManualResetKeepsFinishedInstancesIdle) {
  const Family& f = FindFamily("cheetah-dir");
  auto vec = VectorEnv::Make(f, {0, 1}, {1, /*auto_reset=*/false});
  vec->Reset({1, 2});
  vec->actions()[0] = NAN;  // instance 0 ends at once
  vec->Step();
  EXPECT_TRUE(vec->terminated()[0]);
  EXPECT_FALSE(vec->active()[0]);
  EXPECT_TRUE(vec->active()[1]);
  EXPECT_EQ(vec->info(0).warning, "non-finite action");
  std::vector<float> idle(vec->observations(), vec->observations() + 20);
  vec->Step();
  EXPECT_EQ(std::vector<float>(vec->observations(), vec->observations() + 20), idle);
  EXPECT_EQ(vec->rewards()[0], 0.0);
  EXPECT_FALSE(vec->terminated()[0]);
  vec->ResetOne(0, 5);
  EXPECT_TRUE(vec->active()[0]);
  EXPECT_EQ(vec->episode_count(0), 2);
}

TEST(VectorEnv, AutoResetUsesDerivedSeedsAndKeepsFinalObservation) {
  const Family& f = FindFamily("cheetah-dir");
  auto vec = VectorEnv::Make(f, {0}, {1, true});
  vec->Reset({77});
  vec->actions()[0] = INFINITY;
  vec->Step();
  EXPECT_TRUE(vec->terminated()[0]);
  EXPECT_TRUE(vec->active()[0]) << "auto reset started the next episode";
  EXPECT_EQ(vec->episode_count(0), 2);
  auto single = f.make(0);
  std::vector<float> expected = single->Reset(core::DeriveSeed(77, core::kTagEnv, 1));
  EXPECT_EQ(std::vector<float>(vec->observations(), vec->observations() + 20), expected);
  EXPECT_NE(std::vector<float>(vec->final_observations(), vec->final_observations() + 20), expected);
}

TEST(VectorEnv, RejectsMismatchedInputs) {
  std::vector<std::unique_ptr<Env>> mixed;
  mixed.push_back(FindFamily("cheetah-vel").make(0));
  mixed.push_back(FindFamily("ant-dir").make(0));
  EXPECT_THROW(VectorEnv(std::move(mixed)), core::UsageError);
  auto vec = VectorEnv::Make(FindFamily("cheetah-vel"), {0, 1});
  EXPECT_THROW(vec->Reset({1}), core::UsageError);
  EXPECT_THROW(VectorEnv::Make(FindFamily("cheetah-vel"), {40}), core::UsageError);
  EXPECT_THROW(VectorEnv::Make(FindFamily("cheetah-vel"), {0}, {0, true}), core::UsageError);
}

TEST(WorkerPool, RunsEveryIndexOnceAndRethrows) {
  WorkerPool pool(2);
  std::vector<int> hits(1000, 0);
  for (int round = 0; round < 50; ++round) pool.ParallelFor(1000, [&](int i) { hits[i] += 1; });
  for (int h : hits) ASSERT_EQ(h, 50);
  EXPECT_THROW(pool.ParallelFor(10,
                                [](int i) {
                                  if (i == 7) throw std::runtime_error("x");
                                }),
               std::runtime_error);
  pool.ParallelFor(3, [&](int i) { hits[i] = -1; });  // still usable
  EXPECT_EQ(hits[2], -1);
}

}  // namespace
}  // namespace harmodt::envs
