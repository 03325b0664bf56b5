// Handle tasks: handle-press / handle-pull (bar handle in front of a box, sliding along z) and
// their side variants (the handle on an arm reaching in from a box at the left). Success:
// |z_handle - z_goal| <= 0.04, the goal being the bottom (press) or top (pull) position.
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/fixture_task.h"

namespace harmodt::envs::manip {
namespace {

FixtureSpec Handle(bool side, bool pull) {
  FixtureSpec s;
  s.scene = side ? "mjcf/manipulation/handle_side.xml" : "mjcf/manipulation/handle_box.xml";
  s.body = "handlebox";
  s.joint = "handle_slide";
  s.handle = "handle";
  s.lo = side ? Vec3{-0.35, 0.65, 0} : Vec3{-0.1, 0.8, 0};
  s.hi = side ? Vec3{-0.25, 0.75, 0} : Vec3{0.1, 0.9, 0};
  Vec3 bar = side ? Vec3{0.2, 0, 0.17} : Vec3{0, -0.075, 0.17};
  s.joint_init = pull ? -0.1 : 0.0;
  if (pull) s.joint_stiffness = 0;  // no spring lifting it by itself
  s.goal_offset = bar + Vec3{0, 0, pull ? 0.0 : -0.1};
  s.threshold = 0.04;
  s.metric = MetricZ;
  if (pull) {
    s.expert = PullUpExpert;
  } else {
    s.expert = [](const float* o) { return PressDownExpert(o, 0.018); };
  }
  return s;
}

}  // namespace

void AddHandleTasks(TaskTable& t) {
  t["handle-press"] = [] { return std::make_unique<FixtureTask>(Handle(false, false)); };
  t["handle-pull"] = [] { return std::make_unique<FixtureTask>(Handle(false, true)); };
  t["handle-press-side"] = [] { return std::make_unique<FixtureTask>(Handle(true, false)); };
  t["handle-pull-side"] = [] { return std::make_unique<FixtureTask>(Handle(true, true)); };
}

}  // namespace harmodt::envs::manip
