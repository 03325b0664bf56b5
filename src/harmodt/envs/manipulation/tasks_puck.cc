// Puck tasks: reach, push, pick-place (facts sheet MT10), push-back and the wall variants
// reach-wall, push-wall, pick-place-wall (a 12 cm wall between puck and goal).
#include "harmodt/envs/manipulation/carry_task.h"
#include "harmodt/envs/manipulation/catalog.h"

namespace harmodt::envs::manip {
namespace {

CarrySpec Puck(CarryMode mode, const char* scene, Vec3 goal_lo, Vec3 goal_hi, double threshold) {
  CarrySpec s;
  s.scene = scene;
  s.mode = mode;
  s.obj_lo = {-0.1, 0.6, 0.02};
  s.obj_hi = {0.1, 0.7, 0.02};
  s.goal_lo = goal_lo;
  s.goal_hi = goal_hi;
  s.min_sep = 0.15;
  s.threshold = threshold;
  return s;
}

void Add(TaskTable& t, const char* name, CarrySpec s) {
  t[name] = [s] { return std::make_unique<CarryTask>(s); };
}

}  // namespace

void AddPuckTasks(TaskTable& t) {
  const char* plain = "mjcf/manipulation/puck.xml";
  const char* wall = "mjcf/manipulation/puck_wall.xml";
  const Vec3 air_lo{-0.1, 0.8, 0.05}, air_hi{0.1, 0.9, 0.3}, low_lo{-0.1, 0.8, 0.01}, low_hi{0.1, 0.9, 0.02};
  CarrySpec push = Puck(CarryMode::kCarry, plain, low_lo, low_hi, 0.05);
  push.goal_offset = {0, 0, 0.015};  // the expert carries the puck just clear of the table
  Add(t, "reach", Puck(CarryMode::kReach, plain, air_lo, air_hi, 0.05));
  Add(t, "push", push);
  Add(t, "pick-place", Puck(CarryMode::kCarry, plain, air_lo, air_hi, 0.07));
  CarrySpec back = push;
  back.obj_lo = {-0.1, 0.8, 0.02};
  back.obj_hi = {0.1, 0.85, 0.02};
  back.goal_lo = {-0.1, 0.6, 0.0199};
  back.goal_hi = {0.1, 0.7, 0.0201};
  back.threshold = 0.07;
  Add(t, "push-back", back);
  // Wall variants: the wall (y = 0.75, top at z = 0.12) forces travel at carry_z.
  CarrySpec reach_wall = Puck(CarryMode::kReach, wall, air_lo, air_hi, 0.05);
  reach_wall.carry_z = 0.2;
  Add(t, "reach-wall", reach_wall);
  CarrySpec push_wall = push;
  push_wall.scene = wall;
  push_wall.carry_z = 0.2;
  Add(t, "push-wall", push_wall);
  CarrySpec pick_wall = Puck(CarryMode::kCarry, wall, air_lo, air_hi, 0.07);
  pick_wall.carry_z = 0.2;
  Add(t, "pick-place-wall", pick_wall);
}

}  // namespace harmodt::envs::manip
