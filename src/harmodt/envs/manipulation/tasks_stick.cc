// stick-push / stick-pull: grasp the stick (body origin = grasp point), then use its crossbar end
// (0.18 along +x) to push the thermos to the goal (+x) or hook it from behind and pull it (-x).
// Success: thermos within 0.08 of the goal in xy (it may stand or slide, not tip: z is ignored).
#include <algorithm>

#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/shaping.h"

namespace harmodt::envs::manip {
namespace {

constexpr double kReach = 0.18;  // grasp point to crossbar along +x
constexpr double kThermosR = 0.03;

class StickTask : public Task {
 public:
  explicit StickTask(bool pull) : pull_(pull) {}
  std::string Scene() const override { return "mjcf/manipulation/stick.xml"; }
  Vec3 HandInit() const override { return {0, 0.6, 0.2}; }
  void Bind(mjModel* m) override {
    stick_ = BodyId(m, "stick");
    stick_joint_ = JointId(m, "stick_joint");
    obj_ = BodyId(m, "obj");
    obj_joint_ = JointId(m, "obj_joint");
  }
  void Place(mjModel* m, mjData* d, mujoco::EnvRng& rng) override {
    Vec3 stick = UniformBox(rng, {-0.2, 0.55, 0.01}, {-0.15, 0.6, 0.01});
    Vec3 thermos = pull_ ? UniformBox(rng, {0.15, 0.55, 0.06}, {0.2, 0.6, 0.06})
                         : stick + Vec3{kReach + kThermosR + 0.06, rng.Uniform(-0.01, 0.01), 0.05};
    SetFreeJoint(m, d, stick_joint_, stick);
    SetFreeJoint(m, d, obj_joint_, thermos);
    goal_ =
        pull_ ? Vec3{rng.Uniform(-0.1, 0.0), thermos.y, 0.06} : Vec3{rng.Uniform(0.3, 0.4), thermos.y, 0.06};
  }
  void Begin(const SimView& s) override {
    init_reach_ = Dist(s.Tcp(), s.Body(stick_));
    init_goal_ = DistXY(s.Body(obj_), goal_);
  }
  // Slot 1: stick (grasp point) pose; slot 2: thermos pose.
  void Objects(const SimView& s, float* slots) const override {
    WriteBodySlot(s, stick_, slots);
    WriteBodySlot(s, obj_, slots + 7);
  }
  TaskEval Evaluate(const SimView& s, const float* frame) const override {
    TaskEval e;
    double tcp_stick = Dist(Vec3::From(frame + kHand), s.Body(stick_));
    e.near_object = tcp_stick < 0.03;
    e.grasp_success = tcp_stick < 0.02 && frame[kGrip] < 0.4;
    e.obj_to_target = DistXY(s.Body(obj_), goal_);
    e.success = e.obj_to_target <= 0.08;
    e.reward =
        StagedReward(Near(tcp_stick, 0.02, init_reach_), Near(e.obj_to_target, 0.08, init_goal_), e.success);
    return e;
  }
  std::array<float, 4> Expert(const float* o) const override;

 private:
  bool pull_;
  int stick_ = -1, stick_joint_ = -1, obj_ = -1, obj_joint_ = -1;
  double init_reach_ = 1, init_goal_ = 1;
};

// Grasp the stick; push: line the crossbar up behind (-x of) the thermos and drive it to the goal;
// pull: carry the crossbar past the thermos with the shaft 5 cm to its side, lower it, and drag
// the thermos back with the crossbar's overhang.
std::array<float, 4> StickTask::Expert(const float* o) const {
  Vec3 hand = ObsHand(o), grip = ObsObj1(o), thermos = ObsObj2(o), goal = ObsGoal(o);
  bool at_grasp = DistXY(hand, grip) < 0.02 && std::abs(hand.z - grip.z) < 0.02;
  if (!(at_grasp && o[kGrip] < 0.4)) {
    std::array<float, 4> a;
    if (!at_grasp && Approach(hand, grip, grip.z + 0.1, -1.0, &a, 0.012, 0.008)) return a;
    return MoveTo(hand, grip, 10.0, 1.0);
  }
  const double low = 0.02;  // tcp height while pushing/pulling (crossbar near the thermos base)
  if (!pull_) {
    Vec3 behind{thermos.x - kThermosR - kReach - 0.01, thermos.y, low};
    bool lined = std::abs(hand.y - thermos.y) < 0.01 && hand.x < behind.x + 0.02;
    if (!lined) return MoveTo(hand, {std::min(hand.x, behind.x), thermos.y, low}, 10.0, 1.0);
    return MoveTo(hand, {goal.x - kThermosR - kReach, thermos.y, low}, 10.0, 1.0);
  }
  const double side = thermos.y - 0.05;  // shaft beside the thermos
  Vec3 beyond{thermos.x + kThermosR - kReach + 0.03, side, low};
  Vec3 drag{goal.x + kThermosR - kReach, side, low};
  // In contact the crossbar sits 2.2 cm short of `beyond`.
  bool hooked = hand.x > beyond.x - 0.035 && std::abs(hand.y - side) < 0.015 && hand.z < low + 0.015;
  if (hooked) return MoveTo(hand, drag, 10.0, 1.0);
  std::array<float, 4> a;
  if (Approach(hand, beyond, 0.16, 1.0, &a, 0.01, 0.01)) return a;
  return MoveTo(hand, drag, 10.0, 1.0);
}

}  // namespace

void AddStickTasks(TaskTable& t) {
  t["stick-push"] = [] { return std::make_unique<StickTask>(false); };
  t["stick-pull"] = [] { return std::make_unique<StickTask>(true); };
}

}  // namespace harmodt::envs::manip
