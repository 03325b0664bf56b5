// Free-object tasks beyond the puck set: soccer, basketball, bin-picking, shelf-place, the four
// plate-slide tasks, coffee-push/-pull, box-close, assembly, disassemble, sweep, sweep-into,
// pick-out-of-hole, hand-insert and peg-unplug-side (all CarryTask; ranges in the docs table).
#include "harmodt/envs/manipulation/carry_task.h"
#include "harmodt/envs/manipulation/catalog.h"

namespace harmodt::envs::manip {
namespace {

CarrySpec Base(const char* scene, Vec3 obj_lo, Vec3 obj_hi, Vec3 goal_lo, Vec3 goal_hi, double threshold) {
  CarrySpec s;
  s.scene = scene;
  s.obj_lo = obj_lo;
  s.obj_hi = obj_hi;
  s.goal_lo = goal_lo;
  s.goal_hi = goal_hi;
  s.threshold = threshold;
  return s;
}

void Add(TaskTable& t, const char* name, CarrySpec s) {
  t[name] = [s] { return std::make_unique<CarryTask>(s); };
}

void AddBallTasks(TaskTable& t) {
  CarrySpec soccer = Base("mjcf/manipulation/soccer.xml", {-0.1, 0.6, 0.026}, {0.1, 0.7, 0.026},
                          {-0.1, 0.8, 0.0}, {0.1, 0.9, 0.0}, 0.07);
  soccer.min_sep = 0.1;
  soccer.grasp_width = 0.052;
  soccer.goal_offset = {0, 0, 0.03};
  soccer.at_goal = {{"net", {0, 0, 0}}};
  Add(t, "soccer", soccer);
  CarrySpec hoop = Base("mjcf/manipulation/basketball.xml", {-0.1, 0.6, 0.026}, {0.1, 0.7, 0.026},
                        {-0.1, 0.85, 0.28}, {0.1, 0.9, 0.28}, 0.08);
  hoop.grasp_width = 0.052;
  hoop.carry_z = 0.38;
  hoop.at_goal = {{"hoop", {0, 0, -0.28}}};
  Add(t, "basketball", hoop);
}

void AddPlaceTasks(TaskTable& t) {
  CarrySpec bins = Base("mjcf/manipulation/bin_picking.xml", {-0.21, 0.65, 0.02}, {-0.03, 0.75, 0.02},
                        {0.12, 0.7, 0.02}, {0.15, 0.75, 0.02}, 0.05);
  bins.carry_z = 0.12;
  Add(t, "bin-picking", bins);
  CarrySpec shelf = Base("mjcf/manipulation/shelf_place.xml", {-0.1, 0.5, 0.02}, {0.1, 0.6, 0.02},
                         {-0.1, 0.8, 0.3}, {0.1, 0.9, 0.3}, 0.07);
  shelf.carry_z = 0.4;
  shelf.at_goal = {{"shelf", {0, 0, -0.3}}};
  Add(t, "shelf-place", shelf);
  CarrySpec lid = Base("mjcf/manipulation/box_close.xml", {-0.05, 0.5, 0.01}, {0.05, 0.55, 0.01},
                       {-0.1, 0.7, 0.133}, {0.1, 0.8, 0.133}, 0.08);
  lid.carry_z = 0.25;
  lid.grasp_offset = {0, 0, 0.035};
  lid.grasp_width = 0.03;
  lid.at_goal = {{"box", {0, 0, -0.133}}};
  Add(t, "box-close", lid);
}

void AddPlateTasks(TaskTable& t) {
  const char* front = "mjcf/manipulation/plate_slide.xml";
  const char* side = "mjcf/manipulation/plate_slide_side.xml";
  auto plate = [](CarrySpec s) {
    s.grasp_width = 0.07;
    s.goal_offset = {0, 0, 0.035};  // carried just over the cabinet's 3 cm walls
    s.carry_speed = 0.25;
    return s;
  };
  CarrySpec slide =
      plate(Base(front, {0, 0.6, 0.012}, {0, 0.6, 0.012}, {-0.1, 0.85, 0}, {0.1, 0.9, 0}, 0.07));
  slide.at_goal = {{"cabinet", {0, 0, 0}}};
  Add(t, "plate-slide", slide);
  CarrySpec slide_side =
      plate(Base(side, {0, 0.6, 0.012}, {0, 0.6, 0.012}, {-0.3, 0.54, 0}, {-0.25, 0.66, 0}, 0.07));
  slide_side.at_goal = {{"cabinet", {0, 0, 0}}};
  Add(t, "plate-slide-side", slide_side);
  CarrySpec back =
      plate(Base(front, {-0.1, 0.85, 0.012}, {0.1, 0.9, 0.012}, {-0.1, 0.6, 0.015}, {0.1, 0.6, 0.015}, 0.07));
  back.at_obj = {{"cabinet", {0, 0, -0.012}}};
  back.carry_z = 0.07;  // lift clear of the cabinet walls before travelling
  Add(t, "plate-slide-back", back);
  CarrySpec back_side = plate(
      Base(side, {-0.3, 0.54, 0.012}, {-0.25, 0.66, 0.012}, {-0.05, 0.6, 0.015}, {0.15, 0.6, 0.015}, 0.07));
  back_side.at_obj = {{"cabinet", {0, 0, -0.012}}};
  back_side.carry_z = 0.07;
  Add(t, "plate-slide-back-side", back_side);
}

void AddCoffeeMugTasks(TaskTable& t) {
  const char* scene = "mjcf/manipulation/coffee_mug.xml";
  const Vec3 machine{0, 0.02, -0.04};  // the spout above the mug (centre 0.04 above the table)
  CarrySpec push =
      Base(scene, {-0.1, 0.55, 0.04}, {0.1, 0.65, 0.04}, {-0.05, 0.7, 0.04}, {0.05, 0.75, 0.04}, 0.07);
  push.grasp_width = 0.06;
  push.goal_offset = {0, 0, 0.01};
  push.at_goal = {{"coffee_machine", machine}};
  Add(t, "coffee-push", push);
  CarrySpec pull =
      Base(scene, {-0.05, 0.7, 0.04}, {0.05, 0.75, 0.04}, {-0.1, 0.55, 0.04}, {0.1, 0.65, 0.04}, 0.07);
  pull.grasp_width = 0.06;
  pull.approach_z = 0.08;  // stay under the machine's head
  pull.goal_offset = {0, 0, 0.01};
  pull.at_obj = {{"coffee_machine", machine}};
  Add(t, "coffee-pull", pull);
}

void AddNutTasks(TaskTable& t) {
  const char* scene = "mjcf/manipulation/nut_peg.xml";
  CarrySpec assembly =
      Base(scene, {0, 0.6, 0.01}, {0, 0.6, 0.01}, {-0.1, 0.75, 0.05}, {0.1, 0.85, 0.05}, 0.03);
  assembly.grasp_offset = {0.09, 0, 0};
  assembly.grasp_width = 0.02;
  assembly.carry_z = 0.18;
  assembly.place_tol = 0.006;
  assembly.at_goal = {{"peg", {0, 0, -0.05}}};
  Add(t, "assembly", assembly);
  CarrySpec dis =
      Base(scene, {-0.1, 0.75, 0.05}, {0.1, 0.85, 0.05}, {0, -0.05, 0.15}, {0, -0.05, 0.15}, 0.05);
  dis.goal_rel_obj = true;
  dis.grasp_offset = {0.09, 0, 0};
  dis.grasp_width = 0.02;
  dis.carry_z = 0.2;
  dis.at_obj = {{"peg", {0, 0, -0.05}}};
  Add(t, "disassemble", dis);
}

void AddSweepTasks(TaskTable& t) {
  CarrySpec sweep = Base("mjcf/manipulation/puck.xml", {-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02}, {0.49, 0.6, 0.02},
                         {0.51, 0.7, 0.02}, 0.05);
  sweep.goal_offset = {0, 0, 0.015};
  Add(t, "sweep", sweep);
  CarrySpec into = Base("mjcf/manipulation/sweep_into.xml", {-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02},
                        {-0.001, 0.8399, -0.02}, {0.001, 0.8401, -0.02}, 0.05);
  into.goal_offset = {0, 0, 0.06};  // carry over the hole, then let go
  into.release_at_goal = true;
  Add(t, "sweep-into", into);
  CarrySpec out = Base("mjcf/manipulation/pick_out_of_hole.xml", {0, 0.75, -0.04}, {0, 0.75, -0.04},
                       {-0.1, 0.5, 0.15}, {0.1, 0.6, 0.3}, 0.03);
  out.hand_box.lo.z = -0.06;
  out.carry_z = 0.1;  // lift out of the hole before travelling
  Add(t, "pick-out-of-hole", out);
  CarrySpec insert = Base("mjcf/manipulation/hand_insert.xml", {-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02},
                          {-0.04, 0.8, -0.08}, {0.04, 0.88, -0.08}, 0.05);
  insert.goal_offset = {0, 0, 0.1};  // carry above the hole, then let go
  insert.carry_z = 0.1;              // lift before travelling: a diagonal drag slipped out of a closing grip
  insert.release_at_goal = true;
  Add(t, "hand-insert", insert);
}

void AddUnplugTask(TaskTable& t) {
  // The peg starts plugged into the box's side hole (tip at box + (0.03, 0, 0.13)).
  CarrySpec s = Base("mjcf/manipulation/peg_insert.xml", {-0.12, 0.6, 0.13}, {-0.02, 0.8, 0.13}, {0.15, 0, 0},
                     {0.15, 0, 0}, 0.07);
  s.goal_rel_obj = true;
  s.obj = "peg";
  s.joint = "peg_joint";
  s.at_obj = {{"box", {-0.13, 0, -0.13}}};
  Add(t, "peg-unplug-side", s);
}

}  // namespace

void AddObjectTasks(TaskTable& t) {
  AddBallTasks(t);
  AddPlaceTasks(t);
  AddPlateTasks(t);
  AddCoffeeMugTasks(t);
  AddNutTasks(t);
  AddSweepTasks(t);
  AddUnplugTask(t);
}

}  // namespace harmodt::envs::manip
