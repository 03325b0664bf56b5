// CarryTask implementation: sampling, staged tolerance reward, grasp-and-carry expert.
#include "harmodt/envs/manipulation/carry_task.h"

#include <algorithm>

namespace harmodt::envs::manip {

void CarryTask::Bind(mjModel* m) {
  obj_ = BodyId(m, spec_.obj.c_str());
  joint_ = JointId(m, spec_.joint.c_str());
  for (const auto& [name, offset] : spec_.at_goal) at_goal_ids_.push_back(BodyId(m, name.c_str()));
  for (const auto& [name, offset] : spec_.at_obj) at_obj_ids_.push_back(BodyId(m, name.c_str()));
}

void CarryTask::Place(mjModel* m, mjData* d, mujoco::EnvRng& rng) {
  Vec3 obj;
  int tries = 0;
  do {
    obj = UniformBox(rng, spec_.obj_lo, spec_.obj_hi);
    goal_ = UniformBox(rng, spec_.goal_lo, spec_.goal_hi);
    if (spec_.goal_rel_obj) goal_ = goal_ + obj;
  } while (DistXY(obj, goal_) < spec_.min_sep && ++tries < 1000);
  SetFreeJoint(m, d, joint_, obj);
  for (size_t i = 0; i < at_goal_ids_.size(); ++i) {
    (goal_ + spec_.at_goal[i].second).CopyTo(m->body_pos + 3 * at_goal_ids_[i]);
  }
  for (size_t i = 0; i < at_obj_ids_.size(); ++i) {
    (obj + spec_.at_obj[i].second).CopyTo(m->body_pos + 3 * at_obj_ids_[i]);
  }
}

void CarryTask::Begin(const SimView& s) {
  Vec3 obj = s.Body(obj_);
  bool reach = spec_.mode == CarryMode::kReach;
  init_reach_ = Dist(s.Tcp(), reach ? goal_ : obj + spec_.grasp_offset);
  init_goal_ = Dist(obj, goal_);
  init_z_ = obj.z;
}

TaskEval CarryTask::Evaluate(const SimView& s, const float* frame) const {
  TaskEval e;
  Vec3 tcp = Vec3::From(frame + kHand), obj = s.Body(obj_);
  double tcp_obj = Dist(tcp, obj + spec_.grasp_offset);
  e.near_object = tcp_obj < 0.03;
  e.grasp_success = tcp_obj < 0.02 && frame[kGrip] < 0.8 && obj.z > init_z_ + 0.01;
  if (spec_.mode == CarryMode::kReach) {
    e.obj_to_target = Dist(tcp, goal_);
    e.success = e.obj_to_target <= spec_.threshold;
    e.reward = e.success ? 10.0 : 10.0 * Near(e.obj_to_target, spec_.threshold, init_reach_);
    return e;
  }
  e.obj_to_target = Dist(obj, goal_);
  e.success = e.obj_to_target <= spec_.threshold;
  double reach = Near(tcp_obj, 0.02, init_reach_);
  double progress = Near(e.obj_to_target, spec_.threshold, init_goal_);
  e.reward = StagedReward(reach, progress, e.success);
  return e;
}

std::array<float, 4> CarryTask::Expert(const float* o) const {
  if (spec_.mode == CarryMode::kCarry) return CarryExpert(o);
  Vec3 hand = ObsHand(o), goal = ObsGoal(o);
  std::array<float, 4> a;
  if (spec_.carry_z > 0 && Approach(hand, goal, spec_.carry_z, 0.0, &a, 0.03, 0.02)) return a;
  return MoveTo(hand, goal, 10.0, 0.0);
}

// Above the grasp point, descend, close; once held, carry to the goal (over obstacles at
// carry_z when set) and hold it there.
std::array<float, 4> CarryTask::CarryExpert(const float* o) const {
  Vec3 hand = ObsHand(o), grasp = ObsObj1(o) + spec_.grasp_offset, goal = ObsGoal(o);
  bool at_grasp = DistXY(hand, grasp) < 0.02 && std::abs(hand.z - grasp.z) < 0.02;
  double held_grip = (spec_.grasp_width + 0.008) / 0.1 + 0.04;
  std::array<float, 4> a;
  if (at_grasp && o[kGrip] < held_grip) {
    Vec3 target = goal + spec_.goal_offset + spec_.grasp_offset;
    if (spec_.release_at_goal && DistXY(hand, target) < 0.01 && hand.z < target.z + 0.02) {
      return MoveTo(hand, target, 10.0, -1.0);
    }
    if (!(spec_.carry_z > 0 && Approach(hand, target, spec_.carry_z, 1.0, &a, spec_.place_tol, 0.02))) {
      a = MoveTo(hand, target, 10.0, 1.0);
    }
    for (int i = 0; i < 3; ++i)
      a[i] = std::clamp(a[i], static_cast<float>(-spec_.carry_speed), static_cast<float>(spec_.carry_speed));
    return a;
  }
  if (!at_grasp && Approach(hand, grasp, grasp.z + spec_.approach_z, -1.0, &a, 0.012, 0.008)) return a;
  return MoveTo(hand, grasp, 10.0, 1.0);  // close on the object
}

}  // namespace harmodt::envs::manip
