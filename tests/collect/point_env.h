// A tiny deterministic task family for the collector tests: a 1-D point that moves by 0.1 * a per
// step towards a goal (task 0: +0.5, task 1: -0.5), with a scripted expert. Fast enough that a
// SAC learns it in seconds, and a broken SAC does not.
#pragma once
#include <algorithm>
#include <cmath>
#include <memory>

#include "harmodt/core/rng.h"
#include "harmodt/envs/env.h"

namespace harmodt::collect::testing {

class PointEnv : public envs::Env {
 public:
  static constexpr int kHorizon = 20;
  explicit PointEnv(int task) : task_(task) {
    obs_space_ = {2, {-2.f, -2.f}, {2.f, 2.f}};
    act_space_ = {1, {-1.f}, {1.f}};
  }
  const envs::Box& ObservationSpace() const override { return obs_space_; }
  const envs::Box& ActionSpace() const override { return act_space_; }
  int MaxEpisodeSteps() const override { return kHorizon; }
  void SetTask(int task) override { task_ = task; }
  int Task() const override { return task_; }
  float Goal() const { return task_ == 0 ? 0.5f : -0.5f; }
  std::vector<float> Reset(uint64_t seed) override {
    x_ = 2.0f * core::HashToUnit(core::Mix64(seed)) - 1.0f;  // U(-1, 1)
    t_ = 0;
    return {x_, Goal()};
  }
  envs::StepResult Step(const std::vector<float>& action) override {
    float a = std::clamp(action[0], -1.0f, 1.0f);
    x_ = std::clamp(x_ + 0.1f * a, -2.0f, 2.0f);
    ++t_;
    envs::StepResult r;
    float d = std::fabs(x_ - Goal());
    r.obs = {x_, Goal()};
    r.reward = -d;
    r.truncated = t_ >= kHorizon;
    r.info.success = d < 0.05f;
    r.info.terms["dist"] = d;
    return r;
  }

 private:
  int task_;
  float x_ = 0;
  int t_ = 0;
  envs::Box obs_space_, act_space_;
};

// Proportional expert: a = clip(10 (goal - x)).
class PointExpert : public envs::Policy {
 public:
  std::vector<float> Act(const std::vector<float>& obs) override {
    return {std::clamp(10.0f * (obs[1] - obs[0]), -1.0f, 1.0f)};
  }
};

inline envs::Family PointFamily(bool has_success) {
  envs::Family f;
  f.name = "point";
  f.obs_dim = 2;
  f.act_dim = 1;
  f.tasks = {{"right", {{"goal", 0.5}}}, {"left", {{"goal", -0.5}}}};
  f.train_tasks = {0, 1};
  f.test_tasks = {0, 1};
  f.eval.horizon = PointEnv::kHorizon;
  f.eval.return_scale = 10;
  f.eval.has_success = has_success;
  f.make = [](int task) { return std::make_unique<PointEnv>(task); };
  f.expert = [](int) { return std::make_unique<PointExpert>(); };
  return f;
}

}  // namespace harmodt::collect::testing
