// Peg tasks: peg-insert-side (grasp the peg lying along x, carry it level, push its tip into the
// side hole of the box; facts sheet: target = box + (0.03, 0, 0.13), weighted distance <= 0.07).
#include <algorithm>

#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/shaping.h"

namespace harmodt::envs::manip {
namespace {

constexpr double kPegHalfLength = 0.1;  // peg centre to tip along -x

// Weighted tip-target distance (x counts once, y and z twice).
double WeightedDist(const Vec3& tip, const Vec3& target) {
  Vec3 d = tip - target;
  return std::sqrt(d.x * d.x + 4 * d.y * d.y + 4 * d.z * d.z);
}

class PegInsertSide : public Task {
 public:
  std::string Scene() const override { return "mjcf/manipulation/peg_insert.xml"; }
  void Bind(mjModel* m) override {
    peg_ = BodyId(m, "peg");
    joint_ = JointId(m, "peg_joint");
    tip_ = SiteId(m, "peg_tip");
    box_ = BodyId(m, "box");
  }
  void Place(mjModel* m, mjData* d, mujoco::EnvRng& rng) override {
    Vec3 peg, box;
    do {
      peg = UniformBox(rng, {0.0, 0.5, 0.02}, {0.2, 0.7, 0.02});
      box = UniformBox(rng, {-0.35, 0.4, 0.0}, {-0.25, 0.7, 0.0});
    } while (DistXY(peg, box) < 0.1);
    SetFreeJoint(m, d, joint_, peg);
    box.CopyTo(m->body_pos + 3 * box_);
    goal_ = box + Vec3{0.03, 0, 0.13};
  }
  void Begin(const SimView& s) override {
    init_reach_ = Dist(s.Tcp(), s.Body(peg_));
    init_goal_ = WeightedDist(s.Site(tip_), goal_);
    init_z_ = s.Body(peg_).z;
  }
  void Objects(const SimView& s, float* slots) const override { WriteBodySlot(s, peg_, slots); }
  TaskEval Evaluate(const SimView& s, const float* frame) const override {
    TaskEval e;
    Vec3 tcp = Vec3::From(frame + kHand), peg = s.Body(peg_);
    double tcp_peg = Dist(tcp, peg);
    e.near_object = tcp_peg < 0.03;
    e.grasp_success = tcp_peg < 0.02 && frame[kGrip] < 0.7 && peg.z > init_z_ + 0.01;
    e.obj_to_target = WeightedDist(s.Site(tip_), goal_);
    e.success = e.obj_to_target <= 0.07;
    e.reward =
        StagedReward(Near(tcp_peg, 0.02, init_reach_), Near(e.obj_to_target, 0.07, init_goal_), e.success);
    return e;
  }
  // Grasp the peg's centre; lift and line the tip up 7 cm in front of the hole; push it in.
  std::array<float, 4> Expert(const float* o) const override {
    Vec3 hand = ObsHand(o), peg = ObsObj1(o), goal = ObsGoal(o);
    bool held = DistXY(hand, peg) < 0.02 && std::abs(hand.z - peg.z) < 0.02;
    if (held && o[kGrip] < 0.6) {
      Vec3 lined{goal.x + kPegHalfLength + 0.1, goal.y, goal.z};
      bool aligned = std::abs(hand.y - goal.y) < 0.01 && std::abs(hand.z - goal.z) < 0.01;
      if (!aligned && hand.x > lined.x - 0.04) return MoveTo(hand, lined, 10.0, 1.0);
      return MoveTo(hand, {goal.x + kPegHalfLength - 0.03, goal.y, goal.z}, 10.0, 1.0);
    }
    std::array<float, 4> a;
    if (!held && Approach(hand, peg, peg.z + 0.1, -1.0, &a, 0.012, 0.008)) return a;
    return MoveTo(hand, peg, 10.0, 1.0);
  }

 private:
  int peg_ = -1, joint_ = -1, tip_ = -1, box_ = -1;
  double init_reach_ = 1, init_goal_ = 1, init_z_ = 0;
};

}  // namespace

void AddPegTasks(TaskTable& t) {
  t["peg-insert-side"] = [] { return std::make_unique<PegInsertSide>(); };
}

}  // namespace harmodt::envs::manip
