// Shared by bench/train_bench.cc and bench/step_timer.cc: the training setting both time (synthetic
// tasks shaped like the paper's Meta-World: obs 39, act 4, horizon 100; the preset's model, a
// 10-step warm-up and a run long enough that no schedule ends). Needs neither MuJoCo nor Google
// Benchmark, so the core-only build compiles it.
#pragma once
#include <string>

#include "harmodt/data/synthetic.h"
#include "harmodt/run/config.h"

namespace harmodt::bench {

inline data::Dataset MetaWorldShapedTasks(int tasks) {
  data::SyntheticConfig sc;
  sc.tasks = tasks;
  sc.obs_dim = 39;
  sc.act_dim = 4;
  sc.horizon = 100;
  sc.episodes = 8;
  return data::MakeSyntheticDataset(sc);
}

inline run::RunConfig TimedRunConfig(const std::string& preset, const std::string& method) {
  run::RunConfig c;
  c.method = method;
  c.model.ApplyPreset(preset);
  c.train.warmup = 10;
  c.train.steps = 1000000;
  return c;
}

}  // namespace harmodt::bench
