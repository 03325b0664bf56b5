// CarryTask: the common shape of the free-object tasks (reach, push, pick-place and their wall,
// bin, shelf, hoop, net, plate, mug, hole variants): an object and a goal drawn from boxes,
// fixtures placed relative to the goal, success = distance(object, goal) <= threshold, and a
// grasp-and-carry expert (optionally travelling at a safe height over obstacles).
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "harmodt/envs/manipulation/shaping.h"

namespace harmodt::envs::manip {

enum class CarryMode {
  kReach,  // the tcp itself goes to the goal
  kCarry,  // grasp the object and bring it to the goal
};

struct CarrySpec {
  std::string scene;  // scene asset
  CarryMode mode = CarryMode::kCarry;
  Vec3 hand_init{0, 0.6, 0.2};  // initial mocap position
  HandBox hand_box;             // mocap box
  Vec3 obj_lo, obj_hi;          // object start box
  Vec3 goal_lo, goal_hi;        // goal box (offsets from the object start when goal_rel_obj)
  bool goal_rel_obj = false;
  double min_sep = 0.0;     // resample while object and goal are closer in xy
  double threshold = 0.05;  // success: distance <= threshold
  // Travel height of the tcp when carrying (0 = straight line); set above walls and rims.
  double carry_z = 0.0;
  double approach_z = 0.1;       // clearance above the object when approaching it
  double place_tol = 0.02;       // xy alignment before descending onto the goal (carry_z > 0)
  bool release_at_goal = false;  // open the fingers once above the goal (drop into a hole)
  double carry_speed = 1.0;      // cap on |action| while carrying (thin objects pivot in the grasp)
  // The tcp aims at goal + goal_offset when carrying (e.g. push: carry the puck just clear).
  Vec3 goal_offset;
  double grasp_width = 0.04;  // object width between the pads (sets the "held" test)
  Vec3 grasp_offset;          // grasp point = object position + grasp_offset
  // Bodies placed relative to the goal / the object start (body name, offset); others stay put.
  std::vector<std::pair<std::string, Vec3>> at_goal, at_obj;
  std::string obj = "obj", joint = "obj_joint";
};

class CarryTask : public Task {
 public:
  explicit CarryTask(CarrySpec spec) : spec_(std::move(spec)) {}
  std::string Scene() const override { return spec_.scene; }
  Vec3 HandInit() const override { return spec_.hand_init; }
  HandBox Box() const override { return spec_.hand_box; }
  void Bind(mjModel* m) override;
  void Place(mjModel* m, mjData* d, mujoco::EnvRng& rng) override;
  void Begin(const SimView& s) override;
  void Objects(const SimView& s, float* slots) const override { WriteBodySlot(s, obj_, slots); }
  TaskEval Evaluate(const SimView& s, const float* frame) const override;
  std::array<float, 4> Expert(const float* obs) const override;

 private:
  std::array<float, 4> CarryExpert(const float* obs) const;

  CarrySpec spec_;
  int obj_ = -1, joint_ = -1;
  std::vector<int> at_goal_ids_, at_obj_ids_;
  double init_reach_ = 1, init_goal_ = 1, init_z_ = 0;
};

}  // namespace harmodt::envs::manip
