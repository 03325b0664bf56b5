// A hand-tuned HalfCheetah gait: a central pattern generator (one sine per joint, fixed phase
// offsets) whose amplitude is set by a proportional controller on the observed forward velocity.
// It is the `expert` of cheetah-dir and cheetah-vel (a reference far above random, not optimal).
#pragma once
#include <array>
#include <vector>

#include "harmodt/envs/env.h"

namespace harmodt::envs::locomotion {

struct CheetahGaitConfig {
  double target_vel = 2.0;  // desired x-velocity (m/s); negative runs backward
  double freq_hz = 2.0;     // stride frequency
  double gain = 0.6;        // amplitude change per (m/s) of velocity error
  double min_amp = 0.15;    // amplitude bounds of the pattern
  double max_amp = 1.0;
  std::array<double, 6> phase = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};   // radians per joint
  std::array<double, 6> weight = {1.0, 1.0, 1.0, 1.0, 1.0, 1.0};  // per-joint amplitude scale
};

// Speed the cheetah-dir expert aims for (m/s), in the task direction.
inline constexpr double kCheetahTopSpeed = 3.0;

class CheetahGaitPolicy : public Policy {
 public:
  explicit CheetahGaitPolicy(CheetahGaitConfig config);
  // The tuned gait for a goal velocity (cheetah-vel) or direction * top speed (cheetah-dir).
  static CheetahGaitConfig ForVelocity(double target_vel);

  void Reset(uint64_t seed) override;
  // obs [20]: obs[8] is the root x-velocity (qvel[0]). Returns action [6] in [-1, 1].
  std::vector<float> Act(const std::vector<float>& obs) override;

 private:
  CheetahGaitConfig config_;
  int t_ = 0;
  double amp_ = 0.5;
  double vel_filter_ = 0.0;
};

}  // namespace harmodt::envs::locomotion
