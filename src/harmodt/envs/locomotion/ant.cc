// Ant for ant-dir: reset noise, the 27-value observation, reward terms and the health check.
#include "harmodt/envs/locomotion/ant.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace harmodt::envs::locomotion {

namespace {
mujoco::MjEnvConfig AntConfig() {
  mujoco::MjEnvConfig c;
  c.asset = "mjcf/ant.xml";
  c.frame_skip = 5;
  c.max_episode_steps = 200;
  c.obs_dim = AntDirEnv::kObsDim;
  return c;
}
}  // namespace

AntDirEnv::AntDirEnv(std::vector<double> angles, int task) : MjEnv(AntConfig()), angles_(std::move(angles)) {
  torso_ = mj_name2id(m(), mjOBJ_BODY, "torso");
  if (torso_ < 0 || m()->nq != 15 || m()->nv != 14 || m()->nu != kActDim) {
    throw std::runtime_error("ant.xml: bad model");
  }
  SetTask(task);
}

void AntDirEnv::SetTask(int task) {
  if (task < 0 || task >= static_cast<int>(angles_.size())) {
    throw std::out_of_range("AntDirEnv: task " + std::to_string(task) + " out of range");
  }
  MjEnv::SetTask(task);
  goal_ = angles_[task];
}

// qpos = qpos0 + U(-0.1, 0.1) (torso quaternion renormalised), qvel = 0.1 * N(0, 1).
void AntDirEnv::ResetModel() {
  for (int i = 0; i < m()->nq; ++i) d()->qpos[i] = m()->qpos0[i] + rng().Uniform(-0.1, 0.1);
  mju_normalize4(d()->qpos + 3);
  for (int i = 0; i < m()->nv; ++i) d()->qvel[i] = 0.1 * rng().Normal();
}

void AntDirEnv::BeforeStep() {
  xy_before_[0] = d()->qpos[0];  // the free joint's position is the torso's frame origin
  xy_before_[1] = d()->qpos[1];
}

void AntDirEnv::Observe(float* obs) const {
  const mjData* dd = data();
  for (int i = 2; i < 15; ++i) *obs++ = static_cast<float>(dd->qpos[i]);
  for (int i = 0; i < 14; ++i) *obs++ = static_cast<float>(dd->qvel[i]);
}

bool AntDirEnv::IsHealthy() const {
  const mjData* dd = data();
  for (int i = 0; i < model()->nq; ++i) {
    if (!std::isfinite(dd->qpos[i])) return false;
  }
  for (int i = 0; i < model()->nv; ++i) {
    if (!std::isfinite(dd->qvel[i])) return false;
  }
  return dd->qpos[2] >= kMinZ && dd->qpos[2] <= kMaxZ;
}

void AntDirEnv::ComputeReward(const float* action, StepResult* out) {
  // cfrc_ext is only filled by mj_rnePostConstraint in MuJoCo 2.x (mj_step skips it without
  // acceleration sensors); this evaluates it at the last substep's (consistent) forward state.
  mj_rnePostConstraint(m(), d());
  const double dt = control_dt();
  double vx = (d()->qpos[0] - xy_before_[0]) / dt;
  double vy = (d()->qpos[1] - xy_before_[1]) / dt;
  double forward = vx * std::cos(goal_) + vy * std::sin(goal_);
  double ctrl_cost = 0.0;
  for (int i = 0; i < kActDim; ++i) ctrl_cost += double(action[i]) * action[i];
  ctrl_cost *= kCtrlCostWeight;
  double contact_cost = 0.0;
  for (int i = 0; i < 6 * m()->nbody; ++i) {
    double f = std::clamp(d()->cfrc_ext[i], -1.0, 1.0);
    contact_cost += f * f;
  }
  contact_cost *= kContactCostWeight;
  out->reward = forward - ctrl_cost - contact_cost + kSurviveReward;
  out->terminated = !IsHealthy();
  auto& t = out->info.terms;
  t["forward_reward"] = forward;
  t["ctrl_cost"] = ctrl_cost;
  t["contact_cost"] = contact_cost;
  t["survive_reward"] = kSurviveReward;
  t["goal"] = goal_;
  t["x_velocity"] = vx;
  t["y_velocity"] = vy;
}

}  // namespace harmodt::envs::locomotion
