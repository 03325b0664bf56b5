// Drawer tasks: drawer-open (hook the bar handle with the open fingers and pull to the stop) and
// drawer-close (starts open; push the handle back with the closed fingers). Facts sheet MT10.
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/fixture_task.h"

namespace harmodt::envs::manip {
namespace {

FixtureSpec DrawerBase() {
  FixtureSpec s;
  s.scene = "mjcf/manipulation/drawer.xml";
  s.body = "drawer";
  s.joint = "drawer_slide";
  s.handle = "handle";
  s.lo = {-0.1, 0.9, 0.0};
  s.hi = {0.1, 0.9, 0.0};
  s.metric = MetricDist;
  return s;
}

// Descend with open fingers over the bar (the back finger drops behind it), then pull past the
// goal: the stop at -0.16 leaves the handle on the goal.
std::array<float, 4> DrawerOpenExpert(const float* o) {
  Vec3 hand = ObsHand(o), h = ObsObj1(o), goal = ObsGoal(o);
  bool engaged = std::abs(hand.z - h.z) < 0.02 && std::abs(hand.x - h.x) < 0.02 && hand.y < h.y + 0.015 &&
                 hand.y > h.y - 0.06;
  if (engaged) return MoveTo(hand, {h.x, goal.y - 0.06, h.z}, 10.0, -1.0);
  std::array<float, 4> a;
  if (Approach(hand, h, h.z + 0.1, -1.0, &a)) return a;
  return MoveTo(hand, {h.x, goal.y - 0.06, h.z}, 10.0, -1.0);
}

// Go in front of the bar (towards the robot), descend, push it home with the closed fingers.
std::array<float, 4> DrawerCloseExpert(const float* o) {
  Vec3 hand = ObsHand(o), h = ObsObj1(o), goal = ObsGoal(o);
  bool engaged = std::abs(hand.z - h.z) < 0.02 && std::abs(hand.x - h.x) < 0.03 && hand.y < h.y;
  Vec3 push{h.x, goal.y + 0.1, h.z};
  if (engaged) return MoveTo(hand, push, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, h + Vec3{0, -0.04, 0}, h.z + 0.12, 1.0, &a)) return a;
  return MoveTo(hand, push, 10.0, 1.0);
}

}  // namespace

void AddDrawerTasks(TaskTable& t) {
  t["drawer-open"] = [] {
    FixtureSpec s = DrawerBase();
    s.goal_offset = {0, -0.36, 0.09};
    s.threshold = 0.03;
    s.expert = DrawerOpenExpert;
    return std::make_unique<FixtureTask>(s);
  };
  t["drawer-close"] = [] {
    FixtureSpec s = DrawerBase();
    s.joint_init = -0.15;
    s.goal_offset = {0, -0.16, 0.09};
    s.threshold = 0.065;
    s.expert = DrawerCloseExpert;
    return std::make_unique<FixtureTask>(s);
  };
}

}  // namespace harmodt::envs::manip
