// Learning-free policies for checks and data collection: uniform random, zero, and the family's
// expert, chosen by name ("random" | "zero" | "expert").
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "harmodt/envs/env.h"
#include "harmodt/envs/mujoco/mj_env.h"

namespace harmodt::envs {

// Uniform actions in the box; the stream restarts from each Reset(seed).
class RandomPolicy : public Policy {
 public:
  explicit RandomPolicy(Box action_space) : space_(std::move(action_space)) {}
  void Reset(uint64_t seed) override { rng_ = mujoco::EnvRng(seed); }
  std::vector<float> Act(const std::vector<float>& obs) override;

 private:
  Box space_;
  mujoco::EnvRng rng_;
};

// All-zero actions.
class ZeroPolicy : public Policy {
 public:
  explicit ZeroPolicy(int act_dim) : act_dim_(act_dim) {}
  std::vector<float> Act(const std::vector<float>&) override { return std::vector<float>(act_dim_, 0.0f); }

 private:
  int act_dim_;
};

// The policy `name` for `task` of `family` acting in `action_space`; UsageError naming --policy
// for an unknown name or a family without an expert.
std::unique_ptr<Policy> MakePolicy(const Family& family, int task, const std::string& name,
                                   const Box& action_space);

}  // namespace harmodt::envs
