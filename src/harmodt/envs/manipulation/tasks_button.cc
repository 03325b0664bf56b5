// Button tasks: button-press-topdown (facts sheet MT10: |z_button - z_pressed| <= 0.02),
// button-press-topdown-wall, button-press, button-press-wall and coffee-button (front buttons:
// |y_button - y_pressed| <= 0.02). The goal is the button face when fully pressed.
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/fixture_task.h"

namespace harmodt::envs::manip {
namespace {

FixtureSpec ButtonBase(const char* scene, Vec3 lo, Vec3 hi) {
  FixtureSpec s;
  s.scene = scene;
  s.hand_init = {0, 0.4, 0.2};
  s.body = "buttonbox";
  s.joint = "button_slide";
  s.handle = "button";
  s.lo = lo;
  s.hi = hi;
  s.threshold = 0.02;
  return s;
}

FixtureSpec Topdown(const char* scene) {
  FixtureSpec s = ButtonBase(scene, {-0.1, 0.8, 0.115}, {0.1, 0.9, 0.115});
  s.metric = MetricZ;
  s.expert = [](const float* o) { return PressDownExpert(o, 0.012); };
  return s;
}

FixtureSpec Front(const char* scene, Vec3 lo, Vec3 hi) {
  FixtureSpec s = ButtonBase(scene, lo, hi);
  s.metric = MetricY;
  s.expert = PressForwardExpert;
  return s;
}

void Add(TaskTable& t, const char* name, FixtureSpec s) {
  t[name] = [s] { return std::make_unique<FixtureTask>(s); };
}

}  // namespace

void AddButtonTasks(TaskTable& t) {
  const Vec3 wall_offset{0, -0.15, 0.05 - 0.115};  // the wall body sits on the table
  Add(t, "button-press-topdown", Topdown("mjcf/manipulation/button_top.xml"));
  FixtureSpec top_wall = Topdown("mjcf/manipulation/button_top_wall.xml");
  top_wall.companions = {{"button_wall", wall_offset}};
  Add(t, "button-press-topdown-wall", top_wall);
  Add(t, "button-press", Front("mjcf/manipulation/button_front.xml", {-0.1, 0.85, 0.115}, {0.1, 0.9, 0.115}));
  FixtureSpec wall =
      Front("mjcf/manipulation/button_front_wall.xml", {-0.05, 0.85, 0.115}, {0.05, 0.9, 0.115});
  wall.companions = {{"button_wall", wall_offset}};
  Add(t, "button-press-wall", wall);
  FixtureSpec coffee = Front("mjcf/manipulation/coffee_button.xml", {-0.1, 0.8, 0.0}, {0.1, 0.9, 0.0});
  coffee.body = "coffee_machine";
  coffee.goal_offset = {0, -0.08, 0.3};  // the button face fully pressed (rest: -0.12)
  Add(t, "coffee-button", coffee);
}

}  // namespace harmodt::envs::manip
