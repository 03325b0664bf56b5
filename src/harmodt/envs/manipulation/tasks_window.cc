// Window tasks: window-open / window-close (push the bar handle along x with the closed fingers;
// facts sheet MT10: target = window + (0.2, 0, 0) resp. the closed position, |dx| <= 0.05).
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/fixture_task.h"

namespace harmodt::envs::manip {
namespace {

// Push the handle along `dir` (+1: +x) from its far side.
std::array<float, 4> WindowExpert(const float* o, double dir) {
  Vec3 hand = ObsHand(o), h = ObsObj1(o), goal = ObsGoal(o);
  double behind = (h.x - hand.x) * dir;  // > 0 when the hand is on the pushing side
  bool engaged =
      std::abs(hand.z - h.z) < 0.03 && behind > 0 && behind < 0.06 && std::abs(hand.y - h.y) < 0.03;
  Vec3 push{goal.x + dir * 0.05, h.y, h.z};
  if (engaged) return MoveTo(hand, push, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, h + Vec3{-dir * 0.045, 0, 0}, h.z + 0.12, 1.0, &a)) return a;
  return MoveTo(hand, push, 10.0, 1.0);
}

FixtureSpec WindowBase() {
  FixtureSpec s;
  s.scene = "mjcf/manipulation/window.xml";
  s.hand_init = {0, 0.4, 0.2};
  s.body = "window";
  s.joint = "window_slide";
  s.handle = "handle";
  s.threshold = 0.05;
  s.metric = MetricX;
  return s;
}

}  // namespace

void AddWindowTasks(TaskTable& t) {
  t["window-open"] = [] {
    FixtureSpec s = WindowBase();
    s.lo = {-0.1, 0.7, 0.16};
    s.hi = {0.1, 0.9, 0.16};
    s.goal_offset = {0.2, -0.06, 0};
    s.expert = [](const float* o) { return WindowExpert(o, 1.0); };
    return std::make_unique<FixtureTask>(s);
  };
  t["window-close"] = [] {
    FixtureSpec s = WindowBase();
    s.lo = {0.0, 0.75, 0.2};
    s.hi = {0.0, 0.9, 0.2};
    s.joint_init = 0.2;
    s.goal_offset = {0.0, -0.06, 0};
    s.expert = [](const float* o) { return WindowExpert(o, -1.0); };
    return std::make_unique<FixtureTask>(s);
  };
}

}  // namespace harmodt::envs::manip
