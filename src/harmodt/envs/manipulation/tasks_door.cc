// Door tasks: door-open (push the bar handle sideways with the closed fingers until the door
// swings to its stop; facts sheet MT10 target door + (-0.3, -0.45, 0), |dx| <= 0.08) and
// door-close (starts open at -1.5 rad; push the handle back; handle within 0.08 of closed),
// door-lock (push the lock lever's tip down to the locked position) and door-unlock (push it
// back up from its -x side); lever tip within 0.05 of the target.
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

// Push the hanging lock lever's tip towards +x (and along its arc, upwards) from its -x side.
std::array<float, 4> UnlockExpert(const float* o) {
  Vec3 hand = ObsHand(o), tip = ObsObj1(o);
  double behind = tip.x - hand.x;
  bool engaged =
      std::abs(hand.z - tip.z) < 0.03 && behind > 0 && behind < 0.06 && std::abs(hand.y - tip.y) < 0.03;
  Vec3 push{tip.x + 0.05, tip.y, tip.z + 0.03};
  if (engaged) return MoveTo(hand, push, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, tip + Vec3{-0.045, 0, 0}, tip.z + 0.1, 1.0, &a)) return a;
  return MoveTo(hand, push, 10.0, 1.0);
}

FixtureSpec LockDoor(bool lock) {
  FixtureSpec s;
  s.scene = "mjcf/manipulation/lock_door.xml";
  s.body = "lockdoor";
  s.joint = "lock_hinge";
  s.handle = "handle";
  s.lo = {-0.1, 0.8, 0.15};
  s.hi = {0.1, 0.85, 0.15};
  const Vec3 pivot{0, -0.06, 0.08};
  s.joint_init = lock ? 0.0 : 1.5708;
  s.goal_offset = pivot + (lock ? Vec3{0, 0, -0.1} : Vec3{0.1, 0, 0});
  s.threshold = 0.05;
  s.metric = MetricDist;
  if (lock) {
    s.expert = [](const float* o) { return PressDownExpert(o, 0.025); };
  } else {
    s.expert = UnlockExpert;
  }
  return s;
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
  t["door-lock"] = [] { return std::make_unique<FixtureTask>(LockDoor(true)); };
  t["door-unlock"] = [] { return std::make_unique<FixtureTask>(LockDoor(false)); };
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
