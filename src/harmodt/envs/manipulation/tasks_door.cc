// Door tasks: door-open (push the bar handle sideways with the closed fingers until the door
// swings to its stop; facts sheet MT10 target door + (-0.3, -0.45, 0), |dx| <= 0.08) and
// door-close (starts open at -1.5 rad; push the handle back; handle within 0.08 of closed).
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/fixture_task.h"

namespace harmodt::envs::manip {
namespace {

// Come down on the +x side of the handle and push it towards -x (the lever of the handle's
// standoff turns the door; later the whole door radius does).
std::array<float, 4> DoorOpenExpert(const float* o) {
  Vec3 hand = ObsHand(o), h = ObsObj1(o);
  bool engaged =
      std::abs(hand.z - h.z) < 0.03 && hand.x > h.x && hand.x < h.x + 0.06 && std::abs(hand.y - h.y) < 0.03;
  Vec3 push{h.x - 0.1, h.y, h.z};
  if (engaged) return MoveTo(hand, push, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, h + Vec3{0.045, 0, 0}, h.z + 0.12, 1.0, &a)) return a;
  return MoveTo(hand, push, 10.0, 1.0);
}

// Come down on the -x side of the (open) door's handle, above the panel, and push it towards +x.
std::array<float, 4> DoorCloseExpert(const float* o) {
  Vec3 hand = ObsHand(o), h = ObsObj1(o);
  bool engaged =
      std::abs(hand.z - h.z) < 0.03 && hand.x < h.x && hand.x > h.x - 0.06 && std::abs(hand.y - h.y) < 0.03;
  Vec3 push{h.x + 0.1, h.y, h.z};
  if (engaged) return MoveTo(hand, push, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, h + Vec3{-0.045, 0, 0}, h.z + 0.21, 1.0, &a)) return a;
  return MoveTo(hand, push, 10.0, 1.0);
}

FixtureSpec Door() {
  FixtureSpec s;
  s.scene = "mjcf/manipulation/door.xml";
  s.body = "door";
  s.joint = "door_hinge";
  s.handle = "handle";
  s.lo = {0.0, 0.85, 0.15};
  s.hi = {0.1, 0.95, 0.15};
  s.threshold = 0.08;
  return s;
}

}  // namespace

void AddDoorTasks(TaskTable& t) {
  t["door-open"] = [] {
    FixtureSpec s = Door();
    s.goal_offset = {-0.3, -0.45, 0.0};
    s.metric = MetricX;
    s.expert = DoorOpenExpert;
    return std::make_unique<FixtureTask>(s);
  };
  t["door-close"] = [] {
    FixtureSpec s = Door();
    s.joint_init = -1.5;
    s.goal_offset = {0.047, -0.07, 0.0};  // the handle when closed
    s.metric = MetricDist;
    s.expert = DoorCloseExpert;
    return std::make_unique<FixtureTask>(s);
  };
}

}  // namespace harmodt::envs::manip
