// Shared by the benchmarks: random-action prompt data and an untrained run snapshot (speed does
// not depend on the weights).
#pragma once
#include <memory>
#include <random>
#include <string>

#include "harmodt/data/dataset.h"
#include "harmodt/envs/env.h"
#include "harmodt/masks/masked_params.h"
#include "harmodt/model/prompt_dt.h"
#include "harmodt/run/method.h"
#include "harmodt/run/snapshot.h"

namespace harmodt::bench {

// Random-action prompt data for the first `n` trained cheetah-vel tasks.
inline data::Dataset PromptData(const envs::Family& f, int n) {
  data::Dataset ds;
  ds.family = f.name;
  ds.obs_dim = f.obs_dim;
  ds.act_dim = f.act_dim;
  ds.horizon = 30;
  ds.return_scale = f.eval.return_scale;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int k = 0; k < n; ++k) {
    const int ti = f.train_tasks[k];
    data::TaskData td;
    td.name = f.tasks[ti].name;
    auto env = f.make(ti);
    for (int e = 0; e < 2; ++e) {
      data::Episode ep;
      std::vector<float> obs = env->Reset(e);
      for (int t = 0; t < ds.horizon; ++t, ++ep.length) {
        std::vector<float> a(f.act_dim);
        for (float& x : a) x = u(rng);
        ep.obs.insert(ep.obs.end(), obs.begin(), obs.end());
        ep.actions.insert(ep.actions.end(), a.begin(), a.end());
        auto r = env->Step(a);
        ep.rewards.push_back(static_cast<float>(r.reward));
        ep.terminals.push_back(0), ep.truncations.push_back(0), ep.success.push_back(0);
        obs = r.obs;
      }
      td.episodes.push_back(std::move(ep));
    }
    ds.tasks.push_back(std::move(td));
  }
  return ds;
}

struct Setup {
  model::PromptDT model{nullptr};
  std::unique_ptr<masks::MaskedParamSet> set;
  masks::TaskMasks masks;
  run::Snapshot view;
};

inline std::unique_ptr<Setup> MakeSetup(const envs::Family& f, const data::Dataset& ds,
                                        const std::string& preset, const std::string& method) {
  auto s = std::make_unique<Setup>();
  run::RunConfig cfg;
  cfg.method = method;
  cfg.model.ApplyPreset(preset);
  const int N = static_cast<int>(ds.tasks.size());
  s->model = model::PromptDT(cfg.model, f.obs_dim, f.act_dim, N);
  s->model->eval();
  s->view.model = s->model.get();
  s->view.method = run::ParseMethod(method);
  if (s->view.method.masked) {
    s->set = std::make_unique<masks::MaskedParamSet>(s->model->BodyParams(), cfg.masks.scope);
    s->masks = masks::TaskMasks(N, s->set->layers());
    s->masks.InitErk(cfg.masks.sparsity, 0);
    s->view.set = s->set.get(), s->view.masks = &s->masks;
  }
  s->view.cfg = cfg;
  for (const auto& t : ds.tasks) {
    s->view.task_names.push_back(t.name);
    s->view.stats.push_back(data::ComputeStateStats(ds, s->view.task_names.size() - 1));
  }
  s->view.family = f.name, s->view.return_scale = f.eval.return_scale;
  return s;
}

}  // namespace harmodt::bench
