// Registry, task lists, splits and observation/action spaces of the locomotion families.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "harmodt/core/error.h"
#include "harmodt/envs/env.h"

namespace harmodt::envs {
namespace {

void ExpectSpaces(const Family& f, int obs_dim, int act_dim) {
  EXPECT_EQ(f.obs_dim, obs_dim);
  EXPECT_EQ(f.act_dim, act_dim);
  auto env = f.make(0);
  EXPECT_EQ(env->ObservationSpace().dim, obs_dim);
  EXPECT_EQ(env->ActionSpace().dim, act_dim);
  ASSERT_EQ(env->ActionSpace().low.size(), size_t(act_dim));
  for (int i = 0; i < act_dim; ++i) {
    EXPECT_EQ(env->ActionSpace().low[i], -1.0f);
    EXPECT_EQ(env->ActionSpace().high[i], 1.0f);
  }
  EXPECT_EQ(env->MaxEpisodeSteps(), 200);
  EXPECT_EQ(f.eval.horizon, 200);
  EXPECT_EQ(env->Reset(1).size(), size_t(obs_dim));
}

TEST(EnvSpaces, CheetahDir) {
  const Family& f = FindFamily("cheetah-dir");
  ExpectSpaces(f, 20, 6);
  ASSERT_EQ(f.tasks.size(), 2u);
  EXPECT_EQ(f.tasks[0].params.at("direction"), 1.0);
  EXPECT_EQ(f.tasks[1].params.at("direction"), -1.0);
  EXPECT_EQ(f.train_tasks, (std::vector<int>{0, 1}));
  EXPECT_EQ(f.test_tasks, (std::vector<int>{0, 1}));
  EXPECT_EQ(f.eval.target_return, 1500);
  EXPECT_EQ(f.eval.return_scale, 1000);
  EXPECT_TRUE(static_cast<bool>(f.expert));
}

TEST(EnvSpaces, CheetahVel) {
  const Family& f = FindFamily("cheetah-vel");
  ExpectSpaces(f, 20, 6);
  ASSERT_EQ(f.tasks.size(), 40u);
  EXPECT_DOUBLE_EQ(f.tasks[0].params.at("goal_vel"), 0.075);
  EXPECT_DOUBLE_EQ(f.tasks[39].params.at("goal_vel"), 3.0);
  EXPECT_NEAR(f.tasks[1].params.at("goal_vel"), 0.075 + 2.925 / 39, 1e-12);
  EXPECT_EQ(f.test_tasks, (std::vector<int>{2, 7, 15, 23, 26}));
  EXPECT_EQ(f.train_tasks.size(), 35u);
  EXPECT_EQ(f.eval.return_scale, 500);
}

TEST(EnvSpaces, AntDir) {
  const Family& f = FindFamily("ant-dir");
  ExpectSpaces(f, 27, 8);
  ASSERT_EQ(f.tasks.size(), 50u);
  std::set<double> angles;
  for (const auto& t : f.tasks) {
    double g = t.params.at("goal_angle");
    EXPECT_GE(g, 0.0);
    EXPECT_LT(g, 2 * M_PI);
    angles.insert(g);
  }
  EXPECT_EQ(angles.size(), 50u);
  EXPECT_EQ(f.test_tasks, (std::vector<int>{6, 17, 23, 30, 41}));
  EXPECT_EQ(f.train_tasks.size(), 45u);
  for (int t : f.test_tasks) {
    EXPECT_EQ(std::count(f.train_tasks.begin(), f.train_tasks.end(), t), 0);
  }
}

TEST(EnvRegistry, LookupsAndErrors) {
  EXPECT_GE(Families().size(), 3u);
  EXPECT_EQ(FindFamily("cheetah-vel").TaskIndex("vel-03"), 3);
  EXPECT_THROW(FindFamily("no-such-env"), core::UsageError);
  EXPECT_THROW(FindFamily("cheetah-vel").TaskIndex("vel-99"), core::UsageError);
  try {
    FindFamily("no-such-env");
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("cheetah-vel"), std::string::npos) << "lists the known names";
  }
}

TEST(EnvRegistry, InferFamilyTakesTheSmallestFamilyWithEveryTask) {
  std::vector<std::string> mt10;
  for (const TaskSpec& t : FindFamily("mt10").tasks) mt10.push_back(t.name);
  ASSERT_EQ(mt10.size(), 10u);
  const Family* f = InferFamily(mt10, 39, 4);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->name, "mt10") << "mt50 and mt30 have these tasks too, but more of them";
  f = InferFamily({"reach"}, 39, 4);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->name, "mt50/reach");
  f = InferFamily({"vel-03", "vel-07"}, 20, 6);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->name, "cheetah-vel");
  EXPECT_EQ(InferFamily(mt10, 39, 5), nullptr) << "the dims must match";
  mt10.push_back("my-own-task");
  EXPECT_EQ(InferFamily(mt10, 39, 4), nullptr) << "every task must be in the family";
  EXPECT_EQ(InferFamily({}, 39, 4), nullptr);
}

}  // namespace
}  // namespace harmodt::envs
