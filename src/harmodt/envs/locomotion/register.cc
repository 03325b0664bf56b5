// Registration of the locomotion families cheetah-dir, cheetah-vel and ant-dir (horizon 200):
// their tasks, train/test splits and evaluation constants (environment-facts.md, method-facts.md).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "harmodt/core/rng.h"
#include "harmodt/envs/builtin.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/locomotion/ant.h"
#include "harmodt/envs/locomotion/cheetah_gait.h"
#include "harmodt/envs/locomotion/half_cheetah.h"
#include "harmodt/envs/mujoco/mj_env.h"

namespace harmodt::envs {
namespace {

// Fixed seed of the 50 ant-dir goal angles (the task set is part of the benchmark definition).
constexpr uint64_t kAntDirTaskSeed = 20240101;

std::vector<int> Complement(int n, const std::vector<int>& test) {
  std::vector<int> train;
  for (int i = 0; i < n; ++i) {
    if (std::find(test.begin(), test.end(), i) == test.end()) train.push_back(i);
  }
  return train;
}

std::vector<double> Params(const Family& f, const char* key) {
  std::vector<double> v;
  for (const TaskSpec& t : f.tasks) v.push_back(t.params.at(key));
  return v;
}

void RegisterCheetahDir() {
  Family f;
  f.name = "cheetah-dir";
  f.description = "HalfCheetah running forward (+1) or backward (-1); reward dir * v_x - 0.05 |a|^2";
  f.obs_dim = locomotion::HalfCheetahEnv::kObsDim;
  f.act_dim = locomotion::HalfCheetahEnv::kActDim;
  f.tasks = {{"forward", {{"direction", 1.0}}}, {"backward", {{"direction", -1.0}}}};
  f.train_tasks = {0, 1};
  f.test_tasks = {0, 1};  // train = test (paper Table 7)
  f.eval = {/*horizon=*/200, /*target_return=*/1500, /*return_scale=*/1000, /*has_success=*/false};
  std::vector<double> dirs = Params(f, "direction");
  f.make = [dirs](int task) {
    return std::make_unique<locomotion::HalfCheetahEnv>(locomotion::CheetahGoal::kDirection, dirs, task);
  };
  f.expert = [dirs](int task) -> std::unique_ptr<Policy> {
    return std::make_unique<locomotion::CheetahGaitPolicy>(
        locomotion::CheetahGaitPolicy::ForVelocity(dirs.at(task) * locomotion::kCheetahTopSpeed));
  };
  f.task_distance = [dirs](int a, int b) { return std::abs(dirs.at(a) - dirs.at(b)); };
  RegisterFamily(std::move(f));
}

void RegisterCheetahVel() {
  Family f;
  f.name = "cheetah-vel";
  f.description = "HalfCheetah tracking a goal x-velocity; reward -|v_x - v_goal| - 0.05 |a|^2";
  f.obs_dim = locomotion::HalfCheetahEnv::kObsDim;
  f.act_dim = locomotion::HalfCheetahEnv::kActDim;
  for (int i = 0; i < 40; ++i) {
    double v = 0.075 + (3.0 - 0.075) * i / 39.0;  // linspace(0.075, 3.0, 40)
    f.tasks.push_back({fmt::format("vel-{:02d}", i), {{"goal_vel", v}}});
  }
  f.test_tasks = {2, 7, 15, 23, 26};
  f.train_tasks = Complement(40, f.test_tasks);
  f.eval = {/*horizon=*/200, /*target_return=*/0, /*return_scale=*/500, /*has_success=*/false};
  std::vector<double> vels = Params(f, "goal_vel");
  f.make = [vels](int task) {
    return std::make_unique<locomotion::HalfCheetahEnv>(locomotion::CheetahGoal::kVelocity, vels, task);
  };
  f.expert = [vels](int task) -> std::unique_ptr<Policy> {
    return std::make_unique<locomotion::CheetahGaitPolicy>(
        locomotion::CheetahGaitPolicy::ForVelocity(vels.at(task)));
  };
  f.task_distance = [vels](int a, int b) { return std::abs(vels.at(a) - vels.at(b)); };
  RegisterFamily(std::move(f));
}

void RegisterAntDir() {
  Family f;
  f.name = "ant-dir";
  f.description = "Ant walking in a goal direction g; reward v . (cos g, sin g) - costs + 1";
  f.obs_dim = locomotion::AntDirEnv::kObsDim;
  f.act_dim = locomotion::AntDirEnv::kActDim;
  mujoco::EnvRng rng(kAntDirTaskSeed);
  for (int i = 0; i < 50; ++i) {
    f.tasks.push_back({fmt::format("dir-{:02d}", i), {{"goal_angle", rng.Uniform(0.0, 2.0 * M_PI)}}});
  }
  f.test_tasks = {6, 17, 23, 30, 41};
  f.train_tasks = Complement(50, f.test_tasks);
  f.eval = {/*horizon=*/200, /*target_return=*/500, /*return_scale=*/500, /*has_success=*/false};
  std::vector<double> angles = Params(f, "goal_angle");
  f.make = [angles](int task) { return std::make_unique<locomotion::AntDirEnv>(angles, task); };
  f.task_distance = [angles](int a, int b) {  // the angle between the two directions, in [0, pi]
    const double d = std::fmod(std::abs(angles.at(a) - angles.at(b)), 2.0 * M_PI);
    return std::min(d, 2.0 * M_PI - d);
  };
  RegisterFamily(std::move(f));
}

}  // namespace

void RegisterLocomotionFamilies() {
  RegisterCheetahDir();
  RegisterCheetahVel();
  RegisterAntDir();
}

}  // namespace harmodt::envs
