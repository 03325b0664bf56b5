// FixtureTask implementation: placement, staged tolerance reward, success metric.
#include "harmodt/envs/manipulation/fixture_task.h"

#include <cmath>

namespace harmodt::envs::manip {

double MetricX(const Vec3& h, const Vec3& g, double) { return std::abs(h.x - g.x); }
double MetricY(const Vec3& h, const Vec3& g, double) { return std::abs(h.y - g.y); }
double MetricZ(const Vec3& h, const Vec3& g, double) { return std::abs(h.z - g.z); }
double MetricDist(const Vec3& h, const Vec3& g, double) { return Dist(h, g); }

std::array<float, 4> PressDownExpert(const float* o, double contact) {
  Vec3 hand = ObsHand(o), b = ObsObj1(o), goal = ObsGoal(o);
  bool engaged = DistXY(hand, b) < 0.015 && hand.z < b.z + contact + 0.01;
  Vec3 press{b.x, b.y, goal.z + contact - 0.04};
  if (engaged) return MoveTo(hand, press, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, b + Vec3{0, 0, contact}, b.z + 0.1, 1.0, &a, 0.008, 0.008)) return a;
  return MoveTo(hand, press, 10.0, 1.0);
}

std::array<float, 4> PressForwardExpert(const float* o) {
  Vec3 hand = ObsHand(o), b = ObsObj1(o), goal = ObsGoal(o);
  bool engaged = std::abs(hand.z - b.z) < 0.02 && std::abs(hand.x - b.x) < 0.02 && hand.y < b.y;
  Vec3 press{b.x, goal.y + 0.03, b.z};
  if (engaged) return MoveTo(hand, press, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, b + Vec3{0, -0.03, 0}, b.z + 0.1, 1.0, &a)) return a;
  return MoveTo(hand, press, 10.0, 1.0);
}

std::array<float, 4> PullUpExpert(const float* o) {
  Vec3 hand = ObsHand(o), h = ObsObj1(o), goal = ObsGoal(o);
  bool at_bar = DistXY(hand, h) < 0.02 && std::abs(hand.z - h.z) < 0.02;
  Vec3 lift{h.x, h.y, goal.z + 0.05};
  if (at_bar && o[kGrip] < 0.3) return MoveTo(hand, lift, 10.0, 1.0);
  std::array<float, 4> a;
  if (!at_bar && Approach(hand, h, h.z + 0.1, -1.0, &a, 0.01, 0.008)) return a;
  return MoveTo(hand, h, 10.0, 1.0);  // close on the bar
}

void FixtureTask::Bind(mjModel* m) {
  body_ = BodyId(m, spec_.body.c_str());
  joint_ = spec_.joint.empty() ? -1 : JointId(m, spec_.joint.c_str());
  if (joint_ >= 0 && spec_.joint_stiffness >= 0) {
    m->jnt_stiffness[joint_] = spec_.joint_stiffness;  // the env owns its model copy
  }
  handle_ = SiteId(m, spec_.handle.c_str());
  for (const auto& [name, offset] : spec_.companions) companion_ids_.push_back(BodyId(m, name.c_str()));
}

void FixtureTask::Place(mjModel* m, mjData* d, mujoco::EnvRng& rng) {
  Vec3 pos = UniformBox(rng, spec_.lo, spec_.hi);
  pos.CopyTo(m->body_pos + 3 * body_);
  for (size_t i = 0; i < companion_ids_.size(); ++i) {
    (pos + spec_.companions[i].second).CopyTo(m->body_pos + 3 * companion_ids_[i]);
  }
  if (joint_ >= 0) SetJoint(m, d, joint_, spec_.joint_init);
  goal_ = pos + spec_.goal_offset;
}

double FixtureTask::Metric(const SimView& s) const {
  return spec_.metric(s.Site(handle_), goal_, joint_ >= 0 ? s.Qpos(joint_) : 0.0);
}

void FixtureTask::Begin(const SimView& s) {
  init_reach_ = Dist(s.Tcp(), s.Site(handle_));
  init_metric_ = Metric(s);
}

TaskEval FixtureTask::Evaluate(const SimView& s, const float* frame) const {
  TaskEval e;
  double tcp_handle = Dist(Vec3::From(frame + kHand), s.Site(handle_));
  e.near_object = tcp_handle < 0.05;
  e.grasp_success = e.near_object;
  e.obj_to_target = Metric(s);
  e.success = e.obj_to_target <= spec_.threshold;
  double reach = Near(tcp_handle, 0.03, init_reach_);
  double progress = Near(e.obj_to_target, spec_.threshold, init_metric_);
  e.reward = StagedReward(reach, progress, e.success);
  return e;
}

}  // namespace harmodt::envs::manip
