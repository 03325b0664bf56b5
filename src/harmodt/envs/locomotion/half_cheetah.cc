// HalfCheetah: reset noise, the 20-value meta-RL observation and the dir/vel rewards.
#include "harmodt/envs/locomotion/half_cheetah.h"

#include <cmath>
#include <stdexcept>

namespace harmodt::envs::locomotion {

namespace {
mujoco::MjEnvConfig CheetahConfig() {
  mujoco::MjEnvConfig c;
  c.asset = "mjcf/half_cheetah.xml";
  c.frame_skip = 5;
  c.max_episode_steps = 200;
  c.obs_dim = HalfCheetahEnv::kObsDim;
  return c;
}
}  // namespace

HalfCheetahEnv::HalfCheetahEnv(CheetahGoal kind, std::vector<double> goals, int task)
    : MjEnv(CheetahConfig()), kind_(kind), goals_(std::move(goals)) {
  torso_ = mj_name2id(m(), mjOBJ_BODY, "torso");
  if (torso_ < 0 || m()->nq != 9 || m()->nu != kActDim)
    throw std::runtime_error("half_cheetah.xml: bad model");
  SetTask(task);
}

void HalfCheetahEnv::SetTask(int task) {
  if (task < 0 || task >= static_cast<int>(goals_.size())) {
    throw std::out_of_range("HalfCheetahEnv: task " + std::to_string(task) + " out of range");
  }
  MjEnv::SetTask(task);
  goal_ = goals_[task];
}

// qpos = qpos0 + U(-0.1, 0.1), qvel = 0.1 * N(0, 1).
void HalfCheetahEnv::ResetModel() {
  for (int i = 0; i < m()->nq; ++i) d()->qpos[i] = m()->qpos0[i] + rng().Uniform(-0.1, 0.1);
  for (int i = 0; i < m()->nv; ++i) d()->qvel[i] = 0.1 * rng().Normal();
}

void HalfCheetahEnv::BeforeStep() { x_before_ = d()->qpos[0]; }

void HalfCheetahEnv::Observe(float* obs) const {
  const mjData* dd = data();
  for (int i = 1; i < 9; ++i) *obs++ = static_cast<float>(dd->qpos[i]);
  for (int i = 0; i < 9; ++i) *obs++ = static_cast<float>(dd->qvel[i]);
  for (int k = 0; k < 3; ++k) *obs++ = static_cast<float>(dd->xipos[3 * torso_ + k]);
}

void HalfCheetahEnv::ComputeReward(const float* action, StepResult* out) {
  double v = (d()->qpos[0] - x_before_) / control_dt();
  double ctrl_cost = 0.0;
  for (int i = 0; i < kActDim; ++i) ctrl_cost += double(action[i]) * action[i];
  ctrl_cost *= kCtrlCostWeight;
  double task_reward = kind_ == CheetahGoal::kDirection ? goal_ * v : -std::abs(v - goal_);
  out->reward = task_reward - ctrl_cost;
  out->terminated = false;  // the cheetah never terminates (divergence is handled by MjEnv)
  auto& t = out->info.terms;
  t["forward_vel"] = v;
  t["task_reward"] = task_reward;
  t["ctrl_cost"] = ctrl_cost;
  t["goal"] = goal_;
  t["x_position"] = d()->qpos[0];
}

}  // namespace harmodt::envs::locomotion
