// Locomotion envs: determinism, reward terms on constructed states, ant termination, bad actions
// and physics sanity (zero-action cheetah; random policy far below the hand-tuned gait).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "harmodt/envs/check.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/locomotion/ant.h"
#include "harmodt/envs/locomotion/half_cheetah.h"
#include "harmodt/envs/policies.h"

namespace harmodt::envs {
namespace {

using locomotion::AntDirEnv;
using locomotion::CheetahGoal;
using locomotion::HalfCheetahEnv;

struct Trace {
  std::vector<std::vector<float>> obs;
  std::vector<double> rewards;
};

Trace Roll(Env& env, uint64_t seed, int steps) {
  RandomPolicy pol(env.ActionSpace());
  pol.Reset(seed + 1);
  Trace tr;
  tr.obs.push_back(env.Reset(seed));
  for (int t = 0; t < steps; ++t) {
    StepResult r = env.Step(pol.Act(tr.obs.back()));
    tr.obs.push_back(r.obs);
    tr.rewards.push_back(r.reward);
  }
  return tr;
}

TEST(Locomotion, SameSeedSameTrajectoryBitForBit) {
  for (const char* name : {"cheetah-vel", "ant-dir"}) {
    const Family& f = FindFamily(name);
    auto a = f.make(3), b = f.make(3);
    Trace ta = Roll(*a, 42, 60), tb = Roll(*b, 42, 60);
    EXPECT_EQ(ta.obs, tb.obs) << name;  // exact float equality
    EXPECT_EQ(ta.rewards, tb.rewards) << name;
    Trace again = Roll(*a, 42, 60);  // the same instance, reused
    EXPECT_EQ(ta.obs, again.obs) << name;
    Trace other = Roll(*b, 43, 60);
    EXPECT_NE(ta.obs[0], other.obs[0]) << name << ": different seeds give different initial states";
    EXPECT_NE(ta.rewards, other.rewards) << name;
  }
}

// Puts the cheetah in a state with root x-velocity v and nothing else moving, in a world without
// gravity or contacts, so the step's forward velocity is exactly v.
void SetSlidingState(HalfCheetahEnv& env, double v) {
  env.Reset(0);
  mjModel* m = env.mutable_model();
  mjData* d = env.mutable_data();
  m->opt.gravity[2] = 0.0;
  m->opt.disableflags |= mjDSBL_CONTACT;
  mju_copy(d->qpos, m->qpos0, m->nq);
  mju_zero(d->qvel, m->nv);
  d->qvel[0] = v;
  mj_forward(m, d);
}

TEST(Locomotion, CheetahRewardMatchesFormula) {
  std::vector<float> zero(6, 0.0f);
  HalfCheetahEnv vel(CheetahGoal::kVelocity, {0.5, 2.0}, 1);
  SetSlidingState(vel, 1.5);
  double x0 = vel.data()->qpos[0];
  StepResult r = vel.Step(zero);
  double measured_v = (vel.data()->qpos[0] - x0) / 0.05;
  EXPECT_NEAR(measured_v, 1.5, 1e-6);
  EXPECT_NEAR(r.info.terms.at("forward_vel"), measured_v, 1e-12);
  EXPECT_NEAR(r.reward, -std::abs(measured_v - 2.0), 1e-12);

  HalfCheetahEnv dir(CheetahGoal::kDirection, {1.0, -1.0}, 1);
  SetSlidingState(dir, 1.5);
  r = dir.Step(zero);
  EXPECT_NEAR(r.reward, -1.5, 1e-6);  // dir = -1

  // Control cost on the clipped action: 5 -> 1 and -3 -> -1, so 0.05 * (1 + 1 + 0.25).
  SetSlidingState(dir, 0.0);
  r = dir.Step({5.0f, -3.0f, 0.5f, 0.0f, 0.0f, 0.0f});
  EXPECT_NEAR(r.info.terms.at("ctrl_cost"), 0.05 * 2.25, 1e-9);
  EXPECT_NEAR(r.reward, r.info.terms.at("task_reward") - 0.05 * 2.25, 1e-12);
  EXPECT_EQ(dir.data()->ctrl[0], 1.0);
  EXPECT_EQ(dir.data()->ctrl[1], -1.0);
}

TEST(Locomotion, CheetahObservationLayout) {
  HalfCheetahEnv env(CheetahGoal::kVelocity, {1.0}, 0);
  std::vector<float> obs = env.Reset(7);
  const mjData* d = env.data();
  for (int i = 0; i < 8; ++i) EXPECT_EQ(obs[i], static_cast<float>(d->qpos[i + 1]));
  for (int i = 0; i < 9; ++i) EXPECT_EQ(obs[8 + i], static_cast<float>(d->qvel[i]));
  int torso = mj_name2id(env.model(), mjOBJ_BODY, "torso");
  for (int k = 0; k < 3; ++k) EXPECT_EQ(obs[17 + k], static_cast<float>(d->xipos[3 * torso + k]));
  // Reset noise: qpos within qpos0 +- 0.1, qvel about 0.1 * N(0, 1).
  for (int i = 0; i < 9; ++i) EXPECT_LE(std::abs(d->qpos[i] - env.model()->qpos0[i]), 0.1);
  EXPECT_NEAR(env.model()->body_subtreemass[torso], 14.0, 1e-6);
}

TEST(Locomotion, AntRewardMatchesFormula) {
  const double g = 0.7;
  AntDirEnv env({g}, 0);
  env.Reset(0);
  mjModel* m = env.mutable_model();
  mjData* d = env.mutable_data();
  m->opt.gravity[2] = 0.0;
  m->opt.disableflags |= mjDSBL_CONTACT;
  mju_copy(d->qpos, m->qpos0, m->nq);
  mju_zero(d->qvel, m->nv);
  d->qvel[0] = 1.0;
  d->qvel[1] = 2.0;
  mj_forward(m, d);
  StepResult r = env.Step(std::vector<float>(8, 0.0f));
  EXPECT_NEAR(r.info.terms.at("forward_reward"), std::cos(g) + 2 * std::sin(g), 1e-6);
  EXPECT_EQ(r.info.terms.at("contact_cost"), 0.0);
  EXPECT_NEAR(r.reward, std::cos(g) + 2 * std::sin(g) + 1.0, 1e-6);
  EXPECT_FALSE(r.terminated);

  // Costs of an action on the floor: ctrl 0.5 * |a|^2; contact 5e-4 * sum(clip(cfrc_ext)^2) > 0.
  AntDirEnv floor({0.0}, 0);
  floor.Reset(1);
  for (int t = 0; t < 5; ++t) floor.Step(std::vector<float>(8, 0.0f));
  r = floor.Step(std::vector<float>(8, 0.5f));
  EXPECT_NEAR(r.info.terms.at("ctrl_cost"), 0.5 * 8 * 0.25, 1e-9);
  double contact = 0.0;
  for (int i = 0; i < 6 * floor.model()->nbody; ++i) {
    double c = std::clamp(floor.data()->cfrc_ext[i], -1.0, 1.0);
    contact += c * c;
  }
  EXPECT_GT(contact, 0.0) << "the ant stands on the floor, so contact forces are non-zero";
  EXPECT_NEAR(r.info.terms.at("contact_cost"), 5e-4 * contact, 1e-12);
  const auto& t = r.info.terms;
  EXPECT_NEAR(r.reward, t.at("forward_reward") - t.at("ctrl_cost") - t.at("contact_cost") + 1.0, 1e-12);
}

TEST(Locomotion, AntTerminatesOutsideHeightRange) {
  AntDirEnv env({0.0}, 0);
  // Torso put at z = 0.15 (contacts off so the floor does not push it back up): terminated.
  env.Reset(0);
  env.mutable_model()->opt.disableflags |= mjDSBL_CONTACT;
  env.mutable_data()->qpos[2] = 0.15;
  mju_zero(env.mutable_data()->qvel, env.model()->nv);
  mj_forward(env.model(), env.mutable_data());
  EXPECT_FALSE(env.IsHealthy());
  StepResult r = env.Step(std::vector<float>(8, 0.0f));
  EXPECT_LT(r.obs[0], 0.2);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_TRUE(r.info.warning.empty()) << "falling is a normal termination";
  EXPECT_THROW(env.Step(std::vector<float>(8, 0.0f)), std::logic_error) << "needs Reset";

  // Torso lifted to z = 1.5: above 1.0, terminated.
  AntDirEnv high({0.0}, 0);
  high.Reset(0);
  high.mutable_data()->qpos[2] = 1.5;
  mj_forward(high.model(), high.mutable_data());
  EXPECT_TRUE(high.Step(std::vector<float>(8, 0.0f)).terminated);

  // Standing normally: not terminated.
  AntDirEnv ok({0.0}, 0);
  ok.Reset(0);
  EXPECT_FALSE(ok.Step(std::vector<float>(8, 0.0f)).terminated);
}

TEST(Locomotion, NonFiniteActionEndsEpisodeWithWarning) {
  for (float bad : {NAN, INFINITY, -INFINITY}) {
    HalfCheetahEnv env(CheetahGoal::kVelocity, {1.0}, 0);
    env.Reset(3);
    std::vector<float> a(6, 0.1f);
    a[2] = bad;
    StepResult r = env.Step(a);
    EXPECT_TRUE(r.terminated);
    EXPECT_EQ(r.info.warning, "non-finite action");
    EXPECT_EQ(r.reward, 0.0);
    for (float o : r.obs) EXPECT_TRUE(std::isfinite(o));
    EXPECT_EQ(env.Reset(3).size(), 20u) << "the env is usable again after Reset";
    EXPECT_FALSE(env.Step(std::vector<float>(6, 0.0f)).terminated);
  }
}

TEST(Locomotion, DivergingSimulationEndsEpisodeWithWarning) {
  AntDirEnv env({0.0}, 0);
  env.Reset(0);
  env.mutable_data()->qvel[6] = 1e12;  // a joint spinning absurdly fast
  StepResult r = env.Step(std::vector<float>(8, 0.0f));
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.warning, "simulation diverged");
  for (float o : r.obs) EXPECT_TRUE(std::isfinite(o));

  HalfCheetahEnv cheetah(CheetahGoal::kVelocity, {1.0}, 0);
  cheetah.Reset(0);
  cheetah.mutable_data()->qpos[3] = NAN;  // MuJoCo resets bad states itself and warns; we report it
  r = cheetah.Step(std::vector<float>(6, 0.0f));
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.warning, "simulation diverged");
}

TEST(Locomotion, TruncatesAtHorizon) {
  HalfCheetahEnv env(CheetahGoal::kVelocity, {1.0}, 0);
  env.Reset(0);
  for (int t = 1; t <= 200; ++t) {
    StepResult r = env.Step(std::vector<float>(6, 0.0f));
    ASSERT_EQ(r.truncated, t == 200) << t;
    ASSERT_FALSE(r.terminated);
  }
}

TEST(PhysicsSanity, ZeroActionCheetahStaysUprightNearOrigin) {
  HalfCheetahEnv env(CheetahGoal::kVelocity, {1.0}, 0);
  for (uint64_t seed : {0, 1, 2}) {
    env.Reset(seed);
    for (int t = 0; t < 200; ++t) {
      StepResult r = env.Step(std::vector<float>(6, 0.0f));
      ASSERT_LT(std::abs(env.data()->qpos[2]), 0.5) << "pitch at step " << t;  // rooty (rad)
    }
    EXPECT_LT(std::abs(env.data()->qpos[0]), 0.2) << "x after 200 steps";
    EXPECT_GT(env.data()->qpos[1], -0.3) << "torso height offset";
  }
}

TEST(PhysicsSanity, RandomPolicyFarBelowHandTunedGait) {
  const Family& f = FindFamily("cheetah-vel");
  CheckConfig cfg;
  cfg.episodes = 2;
  double random = 0.0, gait = 0.0;
  for (int task : {5, 20, 35}) {
    cfg.policy = "random";
    random += CheckTask(f, task, cfg).mean_return / 3;
    cfg.policy = "expert";
    gait += CheckTask(f, task, cfg).mean_return / 3;
  }
  EXPECT_GT(gait, random + 150.0) << "gait " << gait << " vs random " << random;
  EXPECT_GT(gait, -120.0);

  const Family& dir = FindFamily("cheetah-dir");
  cfg.policy = "expert";
  for (int task : {0, 1}) EXPECT_GT(CheckTask(dir, task, cfg).mean_return, 300.0) << "task " << task;
}

}  // namespace
}  // namespace harmodt::envs
