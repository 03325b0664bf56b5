// Rotary fixture tasks: faucet-open / faucet-close (turn the faucet arm +-90 degrees; knob within
// 0.07 of the target), dial-turn (turn the dial 90 degrees; knob within 0.02 of the target) and
// lever-pull (lift the lever arm 60 degrees; tip within 0.05 of the target). The experts push the
// knob / tip tangentially (closed fingers; the lever from below with the top of the hand).
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/fixture_task.h"

namespace harmodt::envs::manip {
namespace {

// Pushes the knob (obs slot 1) around `pivot` = goal - `goal_from_pivot`; dir +1 turns ccw.
std::array<float, 4> TangentialPush(const float* o, const Vec3& goal_from_pivot, double dir) {
  Vec3 hand = ObsHand(o), k = ObsObj1(o), pivot = ObsGoal(o) - goal_from_pivot;
  Vec3 r = k - pivot;
  double n = std::max(r.NormXY(), 1e-6);
  Vec3 t{-dir * r.y / n, dir * r.x / n, 0};  // direction the knob must move
  Vec3 rel = hand - k;
  double along = rel.x * t.x + rel.y * t.y, across = std::abs(rel.x * t.y - rel.y * t.x);
  bool engaged = std::abs(hand.z - k.z) < 0.03 && along < -0.005 && along > -0.06 && across < 0.02;
  Vec3 push = k + t * 0.06;
  if (engaged) return MoveTo(hand, {push.x, push.y, k.z}, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, k - t * 0.035, k.z + 0.1, 1.0, &a)) return a;
  return MoveTo(hand, {push.x, push.y, k.z}, 10.0, 1.0);
}

FixtureSpec Faucet(double dir) {
  FixtureSpec s;
  s.scene = "mjcf/manipulation/faucet.xml";
  s.body = "faucet";
  s.joint = "faucet_hinge";
  s.handle = "handle";
  s.lo = {-0.1, 0.8, 0};
  s.hi = {0.1, 0.85, 0};
  Vec3 from_pivot{dir * 0.175, 0, 0};
  s.goal_offset = from_pivot + Vec3{0, 0, 0.125};
  s.threshold = 0.07;
  s.metric = MetricDist;
  s.expert = [from_pivot, dir](const float* o) {
    return TangentialPush(o, from_pivot + Vec3{0, 0, 0.125}, dir);
  };
  return s;
}

// Lever: the tip moves on a circle about `pivot` in the y-z plane; the hand stays 11 cm below the
// tip along the tip's direction of motion and pushes along it with the top of the palm.
std::array<float, 4> LeverExpert(const float* o) {
  constexpr double kBelow = 0.11;  // tcp to palm top (0.087) + tip radius + clearance
  Vec3 hand = ObsHand(o), tip = ObsObj1(o), pivot = ObsGoal(o) - Vec3{0, -0.1, 0.1732};
  Vec3 r = tip - pivot;
  double n = std::max(std::sqrt(r.y * r.y + r.z * r.z), 1e-6);
  Vec3 t{0, r.z / n, -r.y / n};  // unit tangent of a lifting turn
  Vec3 rel = hand - tip;
  double along = rel.y * t.y + rel.z * t.z, across = std::abs(rel.y * t.z - rel.z * t.y);
  bool engaged = std::abs(rel.x) < 0.02 && along < -kBelow + 0.03 && along > -kBelow - 0.03 && across < 0.03;
  Vec3 target = tip + t * (engaged ? -kBelow + 0.05 : -kBelow);
  return MoveTo(hand, {tip.x, target.y, target.z}, 10.0, 1.0);
}

}  // namespace

void AddRotaryTasks(TaskTable& t) {
  t["faucet-open"] = [] { return std::make_unique<FixtureTask>(Faucet(1.0)); };
  t["faucet-close"] = [] { return std::make_unique<FixtureTask>(Faucet(-1.0)); };
  t["dial-turn"] = [] {
    FixtureSpec s;
    s.scene = "mjcf/manipulation/dial.xml";
    s.body = "dial";
    s.joint = "dial_hinge";
    s.handle = "handle";
    s.lo = {-0.1, 0.7, 0};
    s.hi = {0.1, 0.8, 0};
    s.goal_offset = {0.04, 0, 0.07};
    s.threshold = 0.02;
    s.metric = MetricDist;
    s.expert = [](const float* o) { return TangentialPush(o, {0.04, 0, 0.07}, 1.0); };
    return std::make_unique<FixtureTask>(s);
  };
  t["lever-pull"] = [] {
    FixtureSpec s;
    s.scene = "mjcf/manipulation/lever.xml";
    s.hand_init = {0, 0.4, 0.2};
    s.body = "lever";
    s.joint = "lever_hinge";
    s.handle = "handle";
    s.lo = {-0.1, 0.7, 0};
    s.hi = {0.1, 0.8, 0};
    s.goal_offset = {0, -0.1, 0.4232};  // the tip at 60 degrees
    s.threshold = 0.05;
    s.metric = MetricDist;
    s.expert = LeverExpert;
    return std::make_unique<FixtureTask>(s);
  };
}

}  // namespace harmodt::envs::manip
