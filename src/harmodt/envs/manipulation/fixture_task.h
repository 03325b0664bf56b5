// FixtureTask: the common shape of the articulated-fixture tasks (drawer, door, window, button,
// ...): a fixture placed at the sampled position, one joint with an initial value, a handle site
// observed in slot 1, a goal at a fixed offset, a scalar success metric and a scripted expert.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "harmodt/envs/manipulation/shaping.h"

namespace harmodt::envs::manip {

struct FixtureSpec {
  std::string scene;            // scene asset
  Vec3 hand_init{0, 0.6, 0.2};  // initial mocap position
  std::string body;             // fixture root body, placed at the sampled position
  std::string joint;            // the fixture joint set to joint_init at reset ("" = none)
  std::string handle;           // site observed in slot 1 (and reached for)
  Vec3 lo, hi;                  // random vector: fixture position box
  // Other bodies that move with the fixture: (body, offset from the sampled position).
  std::vector<std::pair<std::string, Vec3>> companions;
  double joint_init = 0;        // initial joint value (e.g. drawer-close starts open)
  double joint_stiffness = -1;  // >= 0: overrides the joint's spring stiffness
  Vec3 goal_offset;             // goal = fixture position + goal_offset
  double threshold = 0.05;      // success: metric <= threshold
  // Distance the threshold applies to (handle site, goal, joint value).
  std::function<double(const Vec3& handle, const Vec3& goal, double q)> metric;
  // Stateless scripted expert over the observation.
  std::function<std::array<float, 4>(const float* obs)> expert;
};

class FixtureTask : public Task {
 public:
  explicit FixtureTask(FixtureSpec spec) : spec_(std::move(spec)) {}
  std::string Scene() const override { return spec_.scene; }
  Vec3 HandInit() const override { return spec_.hand_init; }
  void Bind(mjModel* m) override;
  void Place(mjModel* m, mjData* d, mujoco::EnvRng& rng) override;
  void Begin(const SimView& s) override;
  void Objects(const SimView& s, float* slots) const override { WriteSiteSlot(s, handle_, slots); }
  TaskEval Evaluate(const SimView& s, const float* frame) const override;
  std::array<float, 4> Expert(const float* obs) const override { return spec_.expert(obs); }

 private:
  double Metric(const SimView& s) const;

  FixtureSpec spec_;
  int body_ = -1, joint_ = -1, handle_ = -1;
  std::vector<int> companion_ids_;
  double init_reach_ = 1, init_metric_ = 1;
};

// Distances between the handle site and the goal: along x (door, window), y (front buttons),
// z (top buttons, handles) and Euclidean (drawer).
double MetricX(const Vec3& h, const Vec3& g, double q);
double MetricY(const Vec3& h, const Vec3& g, double q);
double MetricZ(const Vec3& h, const Vec3& g, double q);
double MetricDist(const Vec3& h, const Vec3& g, double q);

// Shared fixture experts (stateless, closed fingers unless noted):
// press `h` (obs slot 1) down past the goal height; `contact` = tcp height above h at touch.
std::array<float, 4> PressDownExpert(const float* obs, double contact);
// press `h` along +y past the goal (front buttons).
std::array<float, 4> PressForwardExpert(const float* obs);
// grasp a bar handle (open fingers straddle it, then close) and lift it past the goal height.
std::array<float, 4> PullUpExpert(const float* obs);

}  // namespace harmodt::envs::manip
