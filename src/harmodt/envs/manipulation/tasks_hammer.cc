// hammer: grasp the hammer's handle, bring its head in front of the nail and drive the nail into
// the box (success: nail head within 0.015 of the fully-in position, i.e. pushed >= 3.5 cm).
#include <algorithm>

#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/shaping.h"

namespace harmodt::envs::manip {
namespace {

constexpr double kHeadX = 0.1;      // head centre along the handle (+x) from the grasp point
constexpr double kHeadFace = 0.04;  // head centre to its striking (+y) face

class Hammer : public Task {
 public:
  std::string Scene() const override { return "mjcf/manipulation/hammer.xml"; }
  Vec3 HandInit() const override { return {0, 0.4, 0.2}; }
  void Bind(mjModel* m) override {
    obj_ = BodyId(m, "obj");
    joint_ = JointId(m, "obj_joint");
    nail_ = SiteId(m, "nail");
    nail_joint_ = JointId(m, "nail_slide");
  }
  void Place(mjModel* m, mjData* d, mujoco::EnvRng& rng) override {
    SetFreeJoint(m, d, joint_, UniformBox(rng, {-0.1, 0.4, 0.012}, {0.1, 0.5, 0.012}));
    SetJoint(m, d, nail_joint_, 0.0);
    goal_ = {0.24, 0.79, 0.11};  // the nail head fully in
  }
  void Begin(const SimView& s) override {
    init_reach_ = Dist(s.Tcp(), s.Body(obj_));
    init_goal_ = Dist(s.Site(nail_), goal_);
  }
  // Slot 1: hammer (grasp point) pose; slot 2: nail head position (+ its body quaternion).
  void Objects(const SimView& s, float* slots) const override {
    WriteBodySlot(s, obj_, slots);
    WriteSiteSlot(s, nail_, slots + 7);
  }
  TaskEval Evaluate(const SimView& s, const float* frame) const override {
    TaskEval e;
    double tcp_obj = Dist(Vec3::From(frame + kHand), s.Body(obj_));
    e.near_object = tcp_obj < 0.03;
    e.grasp_success = tcp_obj < 0.02 && frame[kGrip] < 0.6;
    e.obj_to_target = Dist(s.Site(nail_), goal_);
    e.success = e.obj_to_target <= 0.015;
    e.reward =
        StagedReward(Near(tcp_obj, 0.02, init_reach_), Near(e.obj_to_target, 0.015, init_goal_), e.success);
    return e;
  }
  // Grasp the handle; line the head's face up 2 cm in front of the nail; drive it in.
  std::array<float, 4> Expert(const float* o) const override {
    Vec3 hand = ObsHand(o), grip = ObsObj1(o), nail = ObsObj2(o), goal = ObsGoal(o);
    bool at_grasp = DistXY(hand, grip) < 0.02 && std::abs(hand.z - grip.z) < 0.02;
    if (at_grasp && o[kGrip] < 0.4) {
      Vec3 lined = nail - Vec3{kHeadX, kHeadFace + 0.02, 0};
      bool aligned = std::abs(hand.x - lined.x) < 0.01 && std::abs(hand.z - lined.z) < 0.01;
      if (!aligned || hand.y < lined.y - 0.01) return MoveTo(hand, lined, 10.0, 1.0);
      return MoveTo(hand, goal - Vec3{kHeadX, kHeadFace - 0.02, 0}, 10.0, 1.0);
    }
    std::array<float, 4> a;
    if (!at_grasp && Approach(hand, grip, grip.z + 0.1, -1.0, &a, 0.012, 0.008)) return a;
    return MoveTo(hand, grip, 10.0, 1.0);
  }

 private:
  int obj_ = -1, joint_ = -1, nail_ = -1, nail_joint_ = -1;
  double init_reach_ = 1, init_goal_ = 1;
};

}  // namespace

void AddHammerTask(TaskTable& t) {
  t["hammer"] = [] { return std::make_unique<Hammer>(); };
}

}  // namespace harmodt::envs::manip
