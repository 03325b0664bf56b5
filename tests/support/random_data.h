// Test helper: random-action cheetah-vel episodes of family tasks `tasks`, `episodes` each of T
// steps, made here (seeded: the same dataset every call).
#pragma once
#include <random>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/envs/env.h"

namespace harmodt::testing {

inline data::Dataset RandomCheetahData(const std::vector<int>& tasks, int episodes, int T) {
  const envs::Family& f = envs::FindFamily("cheetah-vel");
  data::Dataset ds;
  ds.family = f.name;
  ds.obs_dim = f.obs_dim;
  ds.act_dim = f.act_dim;
  ds.collector = "random";
  ds.quality = "random";
  ds.horizon = T;
  ds.return_scale = f.eval.return_scale;
  ds.target_return = f.eval.target_return;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int ti : tasks) {
    data::TaskData td;
    td.name = f.tasks[ti].name;
    td.params = f.tasks[ti].params;
    auto env = f.make(ti);
    for (int e = 0; e < episodes; ++e) {
      data::Episode ep;
      std::vector<float> obs = env->Reset(100 * ti + e);
      for (int t = 0; t < T; ++t) {
        std::vector<float> a(f.act_dim);
        for (float& x : a) x = u(rng);
        ep.obs.insert(ep.obs.end(), obs.begin(), obs.end());
        ep.actions.insert(ep.actions.end(), a.begin(), a.end());
        envs::StepResult r = env->Step(a);
        ep.rewards.push_back(static_cast<float>(r.reward));
        ep.terminals.push_back(r.terminated), ep.truncations.push_back(t + 1 == T), ep.success.push_back(0);
        obs = r.obs;
        ++ep.length;
      }
      td.episodes.push_back(std::move(ep));
    }
    ds.tasks.push_back(std::move(td));
  }
  return ds;
}

}  // namespace harmodt::testing
