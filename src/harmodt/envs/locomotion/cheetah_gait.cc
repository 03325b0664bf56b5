// Hand-tuned HalfCheetah gait: sine pattern per joint, amplitude adapted to the velocity error.
#include "harmodt/envs/locomotion/cheetah_gait.h"

#include <algorithm>
#include <cmath>

namespace harmodt::envs::locomotion {

namespace {
constexpr double kDt = 0.05;  // control step of HalfCheetahEnv (s)
}

CheetahGaitPolicy::CheetahGaitPolicy(CheetahGaitConfig config) : config_(config) {}

void CheetahGaitPolicy::Reset(uint64_t) {
  t_ = 0;
  amp_ = 0.5 * (config_.min_amp + config_.max_amp);
  vel_filter_ = 0.0;
}

std::vector<float> CheetahGaitPolicy::Act(const std::vector<float>& obs) {
  const double v = obs.size() > 8 ? obs[8] : 0.0;
  vel_filter_ += 0.3 * (v - vel_filter_);
  const double sign = config_.target_vel < 0 ? -1.0 : 1.0;
  amp_ += config_.gain * kDt * (std::abs(config_.target_vel) - sign * vel_filter_);
  amp_ = std::clamp(amp_, config_.min_amp, config_.max_amp);
  const double w = 2.0 * M_PI * config_.freq_hz * t_ * kDt;
  std::vector<float> a(6);
  for (int j = 0; j < 6; ++j) {
    a[j] =
        static_cast<float>(std::clamp(amp_ * config_.weight[j] * std::sin(w + config_.phase[j]), -1.0, 1.0));
  }
  ++t_;
  return a;
}

// Patterns found by random search + hill climbing over (frequency, phases, weights) at full
// amplitude, maximising the mean speed of 2 episodes with |pitch| < 1 rad (about 4.3 m/s forward
// and 3.5 m/s backward open loop); the velocity controller then scales the amplitude.
CheetahGaitConfig CheetahGaitPolicy::ForVelocity(double target_vel) {
  CheetahGaitConfig c;
  c.target_vel = target_vel;
  if (target_vel >= 0) {
    c.freq_hz = 4.062;
    c.phase = {2.510, 4.441, 2.687, 5.229, 5.178, 4.898};
    c.weight = {0.761, 0.943, 1.000, 0.757, 0.915, 0.830};
  } else {
    c.freq_hz = 3.530;
    c.phase = {-0.121, 1.978, 7.502, 3.123, 1.097, 0.853};
    c.weight = {0.462, 0.626, 0.749, 0.698, 1.000, 0.835};
  }
  return c;
}

}  // namespace harmodt::envs::locomotion
