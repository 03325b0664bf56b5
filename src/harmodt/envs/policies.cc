// Random, zero and expert policies by name.
#include "harmodt/envs/policies.h"

#include "harmodt/core/error.h"

namespace harmodt::envs {

std::vector<float> RandomPolicy::Act(const std::vector<float>&) {
  std::vector<float> a(space_.dim);
  for (int i = 0; i < space_.dim; ++i) a[i] = static_cast<float>(rng_.Uniform(space_.low[i], space_.high[i]));
  return a;
}

std::unique_ptr<Policy> MakePolicy(const Family& family, int task, const std::string& name,
                                   const Box& action_space) {
  if (name == "zero") return std::make_unique<ZeroPolicy>(action_space.dim);
  if (name == "random") return std::make_unique<RandomPolicy>(action_space);
  if (name == "expert") {
    HARMODT_REQUIRE(static_cast<bool>(family.expert), "--policy expert: family '{}' has no expert policy",
                    family.name);
    return family.expert(task);
  }
  core::FailUsage("--policy: unknown policy '{}' (use random, zero or expert)", name);
}

}  // namespace harmodt::envs
