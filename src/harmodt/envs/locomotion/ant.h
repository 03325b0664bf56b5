// Ant with a per-task goal direction (ant-dir): reward for torso velocity along (cos g, sin g),
// minus control and contact costs, plus a survival bonus; terminates when the torso leaves
// z in [0.2, 1.0]. Definitions from environment-facts.md.
#pragma once
#include <vector>

#include "harmodt/envs/mujoco/mj_env.h"

namespace harmodt::envs::locomotion {

// Observation (27): qpos[2:15] (13: torso z, quaternion, 8 joints) | qvel (14).
// Action (8): hip/ankle motors of legs 4, 1, 2, 3 in [-1, 1]. dt = 0.05 s, horizon 200.
class AntDirEnv : public mujoco::MjEnv {
 public:
  static constexpr int kObsDim = 27;
  static constexpr int kActDim = 8;
  static constexpr double kCtrlCostWeight = 0.5;
  static constexpr double kContactCostWeight = 5e-4;
  static constexpr double kSurviveReward = 1.0;
  static constexpr double kMinZ = 0.2, kMaxZ = 1.0;

  // `angles[t]` is task t's goal direction in radians.
  AntDirEnv(std::vector<double> angles, int task);

  void SetTask(int task) override;
  // Overrides the goal direction (radians) for the following episodes.
  void SetGoal(double angle) { goal_ = angle; }
  double goal() const { return goal_; }
  // True while the state is finite and the torso height is within [kMinZ, kMaxZ].
  bool IsHealthy() const;

 protected:
  void ResetModel() override;
  void BeforeStep() override;
  void Observe(float* obs) const override;
  void ComputeReward(const float* action, StepResult* out) override;

 private:
  std::vector<double> angles_;
  double goal_ = 0.0;
  double xy_before_[2] = {0.0, 0.0};
  int torso_ = 0;  // body id
};

}  // namespace harmodt::envs::locomotion
