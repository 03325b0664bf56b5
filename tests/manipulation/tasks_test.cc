// Per-task tests: each task's success predicate on constructed states (just inside / outside the
// threshold), the scripted experts' success over 50 seeded episodes, and that doing nothing fails.
#include <gtest/gtest.h>

#include <functional>
#include <map>

#include "harmodt/core/rng.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/manip_env.h"

namespace harmodt::envs::manip {
namespace {

// Puts the env into a state; `solved` selects the succeeding or the failing variant.
using StateFn = std::function<void(ManipEnv& env, bool solved)>;

void SetQ(ManipEnv& env, const char* joint, double q) {
  SetJoint(env.model(), env.mutable_data(), JointId(env.model(), joint), q);
}
void SetFree(ManipEnv& env, const char* joint, const Vec3& pos) {
  SetFreeJoint(env.model(), env.mutable_data(), JointId(env.model(), joint), pos);
}
// A joint value for success and one for failure.
StateFn Joint(const char* joint, double good, double bad) {
  return [=](ManipEnv& env, bool solved) { SetQ(env, joint, solved ? good : bad); };
}
// A free body placed at goal + offset * (0.9 or 1.1) * threshold along x.
StateFn FreeAtGoal(const char* joint, double threshold, Vec3 offset = {}) {
  return [=](ManipEnv& env, bool solved) {
    Vec3 g = env.task().Goal() + offset;
    SetFree(env, joint, g + Vec3{(solved ? 0.9 : 1.1) * threshold, 0, 0});
  };
}

const std::map<std::string, StateFn>& States() {
  static const std::map<std::string, StateFn> states = {
      // The hand body is 0.045 above the tcp.
      {"reach",
       [](ManipEnv& env, bool solved) {
         FreeAtGoal("hand_root", 0.05, {0, 0, 0.045})(env, solved);
       }},
      {"push", FreeAtGoal("obj_joint", 0.05)},
      {"pick-place", FreeAtGoal("obj_joint", 0.07)},
      {"door-open", Joint("door_hinge", -2.0, -1.0)},
      {"drawer-open", Joint("drawer_slide", -0.16, -0.1)},
      {"drawer-close", Joint("drawer_slide", 0.0, -0.05)},
      {"button-press-topdown", Joint("button_slide", -0.06, -0.03)},
      {"window-open", Joint("window_slide", 0.2, 0.12)},
      {"window-close", Joint("window_slide", 0.0, 0.08)},
      // Peg centre 0.1 behind its tip.
      {"peg-insert-side", FreeAtGoal("peg_joint", 0.07, {0.1, 0, 0})},
      {"reach-wall",
       [](ManipEnv& env, bool solved) {
         FreeAtGoal("hand_root", 0.05, {0, 0, 0.045})(env, solved);
       }},
      {"push-wall", FreeAtGoal("obj_joint", 0.05)},
      {"pick-place-wall", FreeAtGoal("obj_joint", 0.07)},
      {"push-back", FreeAtGoal("obj_joint", 0.07)},
      {"door-close", Joint("door_hinge", 0.0, -1.0)},
      {"button-press", Joint("button_slide", -0.06, -0.03)},
      {"button-press-wall", Joint("button_slide", -0.06, -0.03)},
      {"button-press-topdown-wall", Joint("button_slide", -0.06, -0.03)},
      {"coffee-button", Joint("button_slide", -0.04, -0.01)},
      {"handle-press", Joint("handle_slide", -0.1, -0.04)},
      {"handle-press-side", Joint("handle_slide", -0.1, -0.04)},
      {"handle-pull", Joint("handle_slide", 0.0, -0.06)},
      {"handle-pull-side", Joint("handle_slide", 0.0, -0.06)},
      {"soccer", FreeAtGoal("obj_joint", 0.07)},
      {"basketball", FreeAtGoal("obj_joint", 0.08)},
      {"bin-picking", FreeAtGoal("obj_joint", 0.05)},
      {"shelf-place", FreeAtGoal("obj_joint", 0.07)},
      {"box-close", FreeAtGoal("obj_joint", 0.08)},
      {"plate-slide", FreeAtGoal("obj_joint", 0.07)},
      {"plate-slide-side", FreeAtGoal("obj_joint", 0.07)},
      {"plate-slide-back", FreeAtGoal("obj_joint", 0.07)},
      {"plate-slide-back-side", FreeAtGoal("obj_joint", 0.07)},
      {"coffee-push", FreeAtGoal("obj_joint", 0.07)},
      {"coffee-pull", FreeAtGoal("obj_joint", 0.07)},
      {"assembly", FreeAtGoal("obj_joint", 0.03)},
      {"disassemble", FreeAtGoal("obj_joint", 0.05)},
      {"sweep", FreeAtGoal("obj_joint", 0.05)},
      {"sweep-into", FreeAtGoal("obj_joint", 0.05)},
      {"pick-out-of-hole", FreeAtGoal("obj_joint", 0.03)},
      {"hand-insert", FreeAtGoal("obj_joint", 0.05)},
      {"peg-unplug-side", FreeAtGoal("peg_joint", 0.07)},
      {"faucet-open", Joint("faucet_hinge", 1.5708, 0.5)},
      {"faucet-close", Joint("faucet_hinge", -1.5708, -0.5)},
      {"dial-turn", Joint("dial_hinge", 1.5708, 0.9)},
      {"lever-pull", Joint("lever_hinge", 1.0472, 0.5)},
      {"door-lock", Joint("lock_hinge", 1.5708, 0.8)},
      {"door-unlock", Joint("lock_hinge", 0.0, 0.8)},
      {"hammer", Joint("nail_slide", 0.05, 0.02)},
      {"stick-push", FreeAtGoal("obj_joint", 0.08)},
      {"stick-pull", FreeAtGoal("obj_joint", 0.08)},
  };
  return states;
}

TEST(ManipTasks, EveryTaskHasAConstructedStateTest) {
  for (const auto& [name, make] : Catalog()) EXPECT_TRUE(States().count(name)) << name;
}

TEST(ManipTasks, SuccessPredicateOnConstructedStates) {
  for (const auto& [name, state] : States()) {
    SCOPED_TRACE(name);
    ManipEnv env(MakeTask(name), 0);
    for (uint64_t seed : {1, 2, 3}) {
      env.Reset(seed);
      EXPECT_FALSE(env.EvaluateNow().success) << "initial state already solved";
      for (bool solved : {true, false}) {
        state(env, solved);
        mj_forward(env.model(), env.mutable_data());
        TaskEval e = env.EvaluateNow();
        EXPECT_EQ(e.success, solved) << "seed " << seed << " obj_to_target " << e.obj_to_target;
        EXPECT_EQ(e.reward == 10.0, solved);
        EXPECT_GE(e.reward, 0.0);
        EXPECT_LE(e.reward, 10.0);
      }
    }
  }
}

// Fraction of `episodes` seeded episodes that reach success at least once; `abnormal` counts
// episodes that ended with a warning (diverged simulation).
double SuccessRate(const std::string& name, int episodes, bool use_expert, int* abnormal = nullptr) {
  ManipEnv env(MakeTask(name), 0);
  auto expert = MakeTask(name);
  int wins = 0;
  for (int e = 0; e < episodes; ++e) {
    std::vector<float> obs = env.Reset(core::DeriveSeed(2024, core::kTagEval, e));
    std::vector<float> act(kActDim, 0.0f);
    for (int t = 0; t < kHorizon; ++t) {
      if (use_expert) {
        auto a = expert->Expert(obs.data());
        act.assign(a.begin(), a.end());
      }
      StepResult r = env.Step(act);
      obs = std::move(r.obs);
      if (r.info.success) {
        ++wins;
        break;
      }
      if (r.terminated || r.truncated) {
        if (abnormal && !r.info.warning.empty()) ++*abnormal;
        break;
      }
    }
  }
  return static_cast<double>(wins) / episodes;
}

// The datasets rest on the scripted experts: each reaches success in at least 95% of 50 seeded
// episodes (hand-insert reached 0.92 before its expert lifted the block before carrying it).
TEST(ManipTasks, ExpertsSucceed) {
  for (const auto& [name, make] : Catalog()) {
    int abnormal = 0;
    EXPECT_GE(SuccessRate(name, 50, true, &abnormal), 0.95) << name;
    EXPECT_EQ(abnormal, 0) << name;
  }
}

TEST(ManipTasks, ZeroActionFails) {
  for (const auto& [name, make] : Catalog()) {
    EXPECT_EQ(SuccessRate(name, 3, false), 0.0) << name;
  }
}

}  // namespace
}  // namespace harmodt::envs::manip
