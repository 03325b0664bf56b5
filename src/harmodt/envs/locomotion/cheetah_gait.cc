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
  correction_ = 0.0;
}

// Linear interpolation of the amplitude that gives |target_vel| in the open-loop speed table.
double CheetahGaitPolicy::FeedForwardAmplitude() const {
  const auto& tab = config_.speed_table;
  const double v = std::abs(config_.target_vel);
  double prev_v = 0.0, prev_a = 0.0;
  for (size_t i = 0; i < tab.size(); ++i) {
    double a = 0.1 * (i + 1);
    if (v <= tab[i]) return prev_a + (a - prev_a) * (v - prev_v) / std::max(1e-9, tab[i] - prev_v);
    prev_v = tab[i];
    prev_a = a;
  }
  return prev_a;
}

std::vector<float> CheetahGaitPolicy::Act(const std::vector<float>& obs) {
  const double sign = config_.target_vel < 0 ? -1.0 : 1.0;
  const double v = obs.size() > 8 ? sign * obs[8] : 0.0;  // speed along the goal direction
  correction_ += config_.gain * kDt * (std::abs(config_.target_vel) - v);
  correction_ = std::clamp(correction_, -config_.max_correction, config_.max_correction);
  const double amp = std::clamp(FeedForwardAmplitude() + correction_, config_.min_amp, config_.max_amp);
  const double w = 2.0 * M_PI * config_.freq_hz * t_ * kDt;
  std::vector<float> a(6);
  for (int j = 0; j < 6; ++j) {
    a[j] =
        static_cast<float>(std::clamp(amp * config_.weight[j] * std::sin(w + config_.phase[j]), -1.0, 1.0));
  }
  ++t_;
  return a;
}

// Patterns found by random search + hill climbing over (frequency, phases, weights) at a fixed
// amplitude of 0.8, maximising the mean speed over 4 seeded episodes with |pitch| < 0.6 rad
// (open loop: 2.99 m/s forward, 3.58 m/s backward). speed_table: 6 seeded episodes per amplitude.
CheetahGaitConfig CheetahGaitPolicy::ForVelocity(double target_vel) {
  CheetahGaitConfig c;
  c.target_vel = target_vel;
  if (target_vel >= 0) {
    c.freq_hz = 3.823558;
    c.phase = {3.969958, -0.522398, 2.750738, 1.995891, 1.870751, 1.482124};
    c.weight = {0.517566, 1.000000, 0.674702, 0.801131, 0.996026, 0.906568};
    c.max_amp = 0.75;  // occasional flips at 0.8 and above
    c.speed_table = {0.006, 0.139, 0.481, 0.965, 1.520, 2.062, 2.508, 2.884};
  } else {
    c.freq_hz = 3.722583;
    c.phase = {3.330194, 2.924238, 4.931443, 2.033968, 4.390021, 4.638601};
    c.weight = {0.628674, 0.597063, 0.997502, 1.000000, 1.000000, 0.980802};
    c.max_amp = 0.7;  // the backward pattern flips above about 0.7
    c.speed_table = {0.032, 0.300, 0.802, 1.374, 1.921, 2.423, 2.913};
  }
  return c;
}

}  // namespace harmodt::envs::locomotion
