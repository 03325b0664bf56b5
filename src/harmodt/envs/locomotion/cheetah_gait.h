// A hand-tuned HalfCheetah gait: a central pattern generator (one sine per joint, fixed phase
// offsets) whose amplitude comes from a measured speed-vs-amplitude table (feed-forward) plus a
// small integral correction on the observed forward velocity.
// It is the `expert` of cheetah-dir and cheetah-vel (a reference far above random, not optimal).
#pragma once
#include <array>
#include <vector>

#include "harmodt/envs/env.h"

namespace harmodt::envs::locomotion {

struct CheetahGaitConfig {
  double target_vel = 2.0;      // desired x-velocity (m/s); negative runs backward
  double freq_hz = 2.0;         // stride frequency
  double gain = 0.0;            // integral gain: amplitude per (m/s * s) of velocity error (off:
                                // amplitude changes mid-stride destabilise the fast gaits)
  double max_correction = 0.1;  // bound of the integral correction (amplitude units)
  double min_amp = 0.0;         // amplitude bounds of the pattern
  double max_amp = 0.8;
  // Measured open-loop |v_x| (m/s) at amplitude 0.1 * (i + 1); increasing.
  std::vector<double> speed_table = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8};
  std::array<double, 6> phase = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};   // radians per joint
  std::array<double, 6> weight = {1.0, 1.0, 1.0, 1.0, 1.0, 1.0};  // per-joint amplitude scale
};

// Speed the cheetah-dir expert aims for (m/s), in the task direction.
inline constexpr double kCheetahTopSpeed = 2.5;

class CheetahGaitPolicy : public Policy {
 public:
  explicit CheetahGaitPolicy(CheetahGaitConfig config);
  // The tuned gait for a goal velocity (cheetah-vel) or direction * top speed (cheetah-dir).
  static CheetahGaitConfig ForVelocity(double target_vel);

  void Reset(uint64_t seed) override;
  // obs [20]: obs[8] is the root x-velocity (qvel[0]). Returns action [6] in [-1, 1].
  std::vector<float> Act(const std::vector<float>& obs) override;

 private:
  double FeedForwardAmplitude() const;

  CheetahGaitConfig config_;
  int t_ = 0;
  double correction_ = 0.0;
};

}  // namespace harmodt::envs::locomotion
