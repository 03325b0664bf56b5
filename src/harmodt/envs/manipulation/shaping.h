// Reward shaping (tolerance functions + Hamacher product, facts sheet "Reward and info") and the
// small helpers the scripted experts share (proportional moves, observation accessors).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>

#include "harmodt/envs/manipulation/task.h"

namespace harmodt::envs::manip {

// 1 inside [lo, hi]; outside, the long-tail sigmoid 1 / ((3 d)^2 + 1) of the distance d to the
// bounds in units of `margin` (0.1 at d = margin). margin <= 0 gives a step function.
inline double Tolerance(double x, double lo, double hi, double margin) {
  if (x >= lo && x <= hi) return 1.0;
  if (margin <= 0) return 0.0;
  double d = (x < lo ? lo - x : x - hi) / margin;
  return 1.0 / (9.0 * d * d + 1.0);
}
// Tolerance of a distance: 1 within `radius`, decaying with margin beyond it.
inline double Near(double dist, double radius, double margin) {
  return Tolerance(dist, 0.0, radius, std::max(margin - radius, 1e-6));
}
// Hamacher product t-norm: ab / (a + b - ab) (0 when both are 0).
inline double Hamacher(double a, double b) {
  double den = a + b - a * b;
  return den > 0 ? a * b / den : 0.0;
}

// A shaped reward for "bring the hand to X, then X to the goal": weights sum to 10, success
// returns 10. `reach` and `progress` are tolerances in [0, 1].
inline double StagedReward(double reach, double progress, bool success) {
  if (success) return 10.0;
  double r = 2.0 * reach + 8.0 * Hamacher(reach, progress);
  return std::clamp(r, 0.0, 10.0);
}

// ----- expert helpers -----
inline Vec3 ObsHand(const float* o) { return Vec3::From(o + kHand); }
inline Vec3 ObsObj1(const float* o) { return Vec3::From(o + kObj1); }
inline Vec3 ObsObj2(const float* o) { return Vec3::From(o + kObj2); }
inline Vec3 ObsGoal(const float* o) { return Vec3::From(o + kGoal); }

inline float Clip1(double v) { return static_cast<float>(std::clamp(v, -1.0, 1.0)); }
// Proportional move p * (target - hand) clipped to [-1, 1], with gripper effort `grip`.
inline std::array<float, 4> MoveTo(const Vec3& hand, const Vec3& target, double p, double grip) {
  Vec3 d = (target - hand) * p;
  return {Clip1(d.x), Clip1(d.y), Clip1(d.z), Clip1(grip)};
}

// Stateless approach from above: rise to `safe_z`, travel above `p`, descend onto `p`. Writes the
// action and returns true while approaching; returns false once the hand is within `xy_tol` /
// `z_tol` of `p` (the caller then acts).
inline bool Approach(const Vec3& hand, const Vec3& p, double safe_z, double grip, std::array<float, 4>* a,
                     double xy_tol = 0.012, double z_tol = 0.01, double gain = 10.0) {
  if (DistXY(hand, p) <= xy_tol) {
    if (std::abs(hand.z - p.z) <= z_tol) return false;
    *a = MoveTo(hand, p, gain, grip);
  } else if (hand.z < safe_z - 0.03) {
    *a = MoveTo(hand, {hand.x, hand.y, safe_z}, gain, grip);
  } else {
    *a = MoveTo(hand, {p.x, p.y, safe_z}, gain, grip);
  }
  return true;
}

}  // namespace harmodt::envs::manip
