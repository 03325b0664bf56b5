// Tests of the manipulation env mechanics: observation layout, action clipping and the 1 cm
// mocap step, seeding, and the suite registration (names, order, constants).
#include "harmodt/envs/manipulation/manip_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "harmodt/envs/env.h"
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/shaping.h"

namespace harmodt::envs::manip {
namespace {

std::unique_ptr<ManipEnv> Make(const std::string& name) {
  return std::make_unique<ManipEnv>(MakeTask(name), 0);
}

Vec3 SitePos(const ManipEnv& env, const char* name) {
  return Vec3::From(env.data()->site_xpos + 3 * SiteId(env.model(), name));
}

TEST(ManipObservation, LayoutMatchesSimulation) {
  for (const char* name : {"reach", "drawer-open"}) {
    SCOPED_TRACE(name);
    auto env = Make(name);
    std::vector<float> obs = env->Reset(7);
    ASSERT_EQ(obs.size(), 39u);
    // [0:3] tcp = hand body origin - 0.045 z (fixed orientation); [3] gripper open at reset.
    Vec3 tcp = SitePos(*env, "tcp");
    Vec3 hand = Vec3::From(env->data()->xpos + 3 * BodyId(env->model(), "hand"));
    EXPECT_FLOAT_EQ(obs[0], static_cast<float>(tcp.x));
    EXPECT_FLOAT_EQ(obs[2], static_cast<float>(tcp.z));
    EXPECT_NEAR(Dist(tcp, hand + Vec3{0, 0, -0.045}), 0.0, 1e-3);
    EXPECT_GT(obs[3], 0.95f);
    // At reset the previous frame equals the current one; [36:39] is the sampled goal.
    for (int i = 0; i < kFrame; ++i) EXPECT_EQ(obs[kFrame + i], obs[i]) << i;
    Vec3 goal = env->task().Goal();
    EXPECT_FLOAT_EQ(obs[36], static_cast<float>(goal.x));
    EXPECT_FLOAT_EQ(obs[37], static_cast<float>(goal.y));
    EXPECT_FLOAT_EQ(obs[38], static_cast<float>(goal.z));
    EXPECT_NEAR(Dist(SitePos(*env, "goal"), goal), 0.0, 1e-9);
    // After a step, [18:36] is the last step's [0:18].
    StepResult r = env->Step({0.5f, 0.5f, -0.5f, 1.0f});
    for (int i = 0; i < kFrame; ++i) EXPECT_EQ(r.obs[kFrame + i], obs[i]) << i;
    EXPECT_NE(r.obs[0], obs[0]);
  }
}

TEST(ManipObservation, ObjectSlotIsPuckPose) {
  auto env = Make("push");
  std::vector<float> obs = env->Reset(3);
  Vec3 puck = Vec3::From(env->data()->xpos + 3 * BodyId(env->model(), "obj"));
  EXPECT_NEAR(Dist(ObsObj1(obs.data()), puck), 0.0, 1e-6);
  EXPECT_NEAR(obs[7], 1.0, 1e-3);                                // upright quaternion
  for (int i = kObj2; i < kFrame; ++i) EXPECT_EQ(obs[i], 0.0f);  // unused slot
}

TEST(ManipAction, OneCentimetreStepAndClipping) {
  auto env = Make("reach");
  env->Reset(1);
  Vec3 start = env->MocapPos();
  env->Step({1, 0, 0, 0});
  EXPECT_NEAR(env->MocapPos().x - start.x, 0.01, 1e-12);
  env->Step({5, -3, 0, 0});  // clipped to (1, -1)
  EXPECT_NEAR(env->MocapPos().x - start.x, 0.02, 1e-12);
  EXPECT_NEAR(env->MocapPos().y - start.y, -0.01, 1e-12);
  for (int t = 0; t < 100; ++t) env->Step({1, -1, 1, 0});
  Vec3 m = env->MocapPos();
  EXPECT_DOUBLE_EQ(m.x, 0.5);  // hand box (-0.5, 0.40, 0.05) .. (0.5, 1.0, 0.5)
  EXPECT_DOUBLE_EQ(m.y, 0.4);
  EXPECT_DOUBLE_EQ(m.z, 0.5);
  // The hand follows the mocap through the weld (no offset left by the compiler).
  EXPECT_NEAR(Dist(Vec3::From(env->data()->xpos + 3 * BodyId(env->model(), "hand")), m), 0.0, 0.01);
}

TEST(ManipAction, NonFiniteActionEndsEpisode) {
  auto env = Make("reach");
  env->Reset(1);
  StepResult r = env->Step({NAN, 0, 0, 0});
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.info.warning.empty());
}

TEST(ManipAction, GripperClosesAndOpens) {
  auto env = Make("reach");
  std::vector<float> obs = env->Reset(1);
  float open = obs[kGrip];
  for (int t = 0; t < 10; ++t) obs = env->Step({0, 0, 0, 1}).obs;
  EXPECT_LT(obs[kGrip], 0.2f);
  EXPECT_GT(open, 0.95f);
  for (int t = 0; t < 10; ++t) obs = env->Step({0, 0, 0, -1}).obs;
  EXPECT_GT(obs[kGrip], 0.95f);
}

TEST(ManipSeeding, SameSeedSameTrajectoryOtherSeedOtherGoal) {
  for (const auto& name : Mt10Tasks()) {
    SCOPED_TRACE(name);
    auto a = Make(name), b = Make(name);
    std::vector<float> oa = a->Reset(42), ob = b->Reset(42);
    ASSERT_EQ(oa, ob);
    for (int t = 0; t < 20; ++t) {
      std::vector<float> act = {std::sin(t * 0.7f), std::cos(t * 0.3f), -0.5f, t % 2 ? 1.0f : -1.0f};
      StepResult ra = a->Step(act), rb = b->Step(act);
      ASSERT_EQ(ra.obs, rb.obs);
      ASSERT_EQ(ra.reward, rb.reward);
    }
    std::vector<float> oc = b->Reset(43);
    bool differs = false;
    for (int i = 0; i < kObsDim; ++i) differs |= oc[i] != oa[i];
    EXPECT_TRUE(differs);
  }
}

TEST(ManipSeeding, RewardInRangeAndInfoTerms) {
  auto env = Make("pick-place");
  env->Reset(5);
  for (int t = 0; t < 30; ++t) {
    StepResult r = env->Step({0.3f, 0.5f, -0.4f, 0.0f});
    EXPECT_GE(r.reward, 0.0);
    EXPECT_LE(r.reward, 10.0);
    for (const char* k : {"success", "near_object", "grasp_success", "obj_to_target"}) {
      EXPECT_TRUE(r.info.terms.count(k)) << k;
    }
  }
}

TEST(ManipSeeding, OneTaskPerEnv) {
  auto env = Make("reach");
  EXPECT_NO_THROW(env->SetTask(0));
  EXPECT_THROW(env->SetTask(1), std::logic_error);
}

// pieces/common.xml sizes the contact and constraint buffers (njmax, nconmax) small, since mjData
// holds an njmax x njmax matrix. Every task's expert episode and a random-action episode must use
// at most half of each, so the scenes have headroom and no constraint is ever dropped.
TEST(ManipCapacity, ExpertAndRandomRolloutsUseAtMostHalfTheBuffers) {
  const Family& mt50 = FindFamily("mt50");
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  for (size_t ti = 0; ti < mt50.tasks.size(); ++ti) {
    auto env = mt50.make(static_cast<int>(ti));
    auto* mj = dynamic_cast<mujoco::MjEnv*>(env.get());
    ASSERT_NE(mj, nullptr);
    auto expert = mt50.expert(static_cast<int>(ti));
    for (int ep = 0; ep < 2; ++ep) {  // 0: expert, 1: random actions
      std::vector<float> obs = env->Reset(ep);
      expert->Reset(ep);
      for (int t = 0; t < env->MaxEpisodeSteps(); ++t) {
        std::vector<float> a = expert->Act(obs);
        if (ep == 1)
          for (float& x : a) x = u(rng);
        StepResult r = env->Step(a);
        ASSERT_EQ(r.info.warning, "") << mt50.tasks[ti].name;
        obs = r.obs;
        if (r.terminated || r.truncated) break;
      }
    }
    EXPECT_LE(2 * mj->data()->maxuse_efc, mj->model()->njmax) << mt50.tasks[ti].name;
    EXPECT_LE(2 * mj->data()->maxuse_con, mj->model()->nconmax) << mt50.tasks[ti].name;
  }
}

TEST(ManipRegistry, SuitesFollowTheFactsSheet) {
  const Family& mt10 = FindFamily("mt10");
  ASSERT_EQ(mt10.tasks.size(), 10u);
  for (size_t i = 0; i < 10; ++i) EXPECT_EQ(mt10.tasks[i].name, Mt10Tasks()[i]);
  EXPECT_EQ(mt10.obs_dim, 39);
  EXPECT_EQ(mt10.act_dim, 4);
  EXPECT_EQ(mt10.eval.horizon, 500);
  EXPECT_DOUBLE_EQ(mt10.eval.target_return, 4500);
  EXPECT_DOUBLE_EQ(mt10.eval.return_scale, 1000);
  EXPECT_TRUE(mt10.eval.has_success);
  // mt5/mt30/mt50 keep the paper's order (restricted to implemented tasks).
  const auto& order = PaperMt50Order();
  ASSERT_EQ(order.size(), 50u);
  const Family& mt50 = FindFamily("mt50");
  size_t k = 0;
  for (const auto& n : order) {
    if (Catalog().count(n)) {
      ASSERT_LT(k, mt50.tasks.size());
      EXPECT_EQ(mt50.tasks[k++].name, n);
    }
  }
  EXPECT_EQ(k, mt50.tasks.size());
  EXPECT_EQ(k, Catalog().size());
  for (const auto& n : order) {
    if (Catalog().count(n)) {
      const Family& one = FindFamily("mt50/" + n);
      EXPECT_EQ(one.tasks.size(), 1u);
      EXPECT_TRUE(static_cast<bool>(one.expert));
    }
  }
  // Every suite is complete.
  EXPECT_EQ(FindFamily("mt5").tasks.size(), 5u);
  EXPECT_EQ(FindFamily("mt30").tasks.size(), 30u);
  EXPECT_EQ(mt50.tasks.size(), 50u);
}

}  // namespace
}  // namespace harmodt::envs::manip
