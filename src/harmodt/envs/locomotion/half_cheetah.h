// HalfCheetah with a per-task goal: cheetah-dir (run in direction +1/-1) and cheetah-vel (run at a
// goal x-velocity). Observation, reward and reset follow environment-facts.md (meta-RL variant).
#pragma once
#include <vector>

#include "harmodt/envs/mujoco/mj_env.h"

namespace harmodt::envs::locomotion {

enum class CheetahGoal {
  kDirection,  // reward = dir * v_x - 0.05 * sum(a^2)
  kVelocity,   // reward = -|v_x - v_goal| - 0.05 * sum(a^2)
};

// Observation (20): qpos[1:9] (8: rootz, rooty, 6 joints) | qvel (9) | torso centre of mass (3).
// Action (6): bthigh, bshin, bfoot, fthigh, fshin, ffoot in [-1, 1]. dt = 0.05 s, horizon 200.
class HalfCheetahEnv : public mujoco::MjEnv {
 public:
  static constexpr int kObsDim = 20;
  static constexpr int kActDim = 6;
  static constexpr double kCtrlCostWeight = 0.05;

  // `goals[t]` is task t's direction (+1/-1) or goal velocity (m/s).
  HalfCheetahEnv(CheetahGoal kind, std::vector<double> goals, int task);

  void SetTask(int task) override;
  // Overrides the goal for the following episodes (any direction/velocity, not only listed tasks).
  void SetGoal(double goal) { goal_ = goal; }
  double goal() const { return goal_; }
  CheetahGoal kind() const { return kind_; }

 protected:
  void ResetModel() override;
  void BeforeStep() override;
  void Observe(float* obs) const override;
  void ComputeReward(const float* action, StepResult* out) override;

 private:
  CheetahGoal kind_;
  std::vector<double> goals_;
  double goal_ = 0.0;
  double x_before_ = 0.0;
  int torso_ = 0;  // body id
};

}  // namespace harmodt::envs::locomotion
