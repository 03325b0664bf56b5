// Test helper: the one tiny training configuration the train tests start from (tiny preset, K = 5,
// K* = 2, batch 4, one thread, S = 0.3 and a mask update every 6 steps); a test sets what it needs
// on top, e.g. c.train.lr or c.masks.eta_max.
#pragma once
#include <cstdint>
#include <cstdlib>
#include <string>

#include "harmodt/data/synthetic.h"
#include "harmodt/run/config.h"

namespace harmodt::testing {

inline run::RunConfig TinyRunConfig(const std::string& method, int64_t steps) {
  run::RunConfig c;
  c.method = method;
  c.model.ApplyPreset("tiny");
  c.model.context = 5;
  c.model.prompt_length = 2;
  c.model.max_ep_len = 64;
  c.train.steps = steps;
  c.train.batch_size = 4;
  c.train.warmup = 5;
  c.train.lr = 3e-3;
  c.train.threads = 1;
  c.train.log_every = 5;
  c.train.checkpoint_every = 1000;
  c.masks.sparsity = 0.3;
  c.masks.interval = 6;
  c.masks.eta_max = 30;
  // scripts/gpu_check.sh runs the train tests on the GPU machine's device.
  if (const char* d = std::getenv("HARMODT_TEST_DEVICE"); d != nullptr && *d != '\0') c.train.device = d;
  return c;
}

// TinyRunConfig with B = `tasks_per_iter` tasks per iteration.
inline run::RunConfig TinyRunConfig(const std::string& method, int64_t steps, int tasks_per_iter) {
  run::RunConfig c = TinyRunConfig(method, steps);
  c.train.tasks_per_iter = tasks_per_iter;
  return c;
}

// The built-in synthetic tasks, `n` of them, at their default settings.
inline data::Dataset SyntheticTasks(int n) {
  data::SyntheticConfig sc;
  sc.tasks = n;
  return data::MakeSyntheticDataset(sc);
}

}  // namespace harmodt::testing
