// A synthetic multi-task dataset made in code, for tests, demos and the conflicting-gradient
// experiment. Every task shares the same state distribution and dynamics but wants a different
// action: task i's expert is a = tanh(sigma_i W_i s) with sigma_i = +-1 and W_i = W + noise, so
// tasks of opposite sign pull shared weights in opposite directions (conflicting gradients) and
// only the prompt (or task id) tells them apart. Behaviour episodes mix the expert with noise of a
// per-episode level, so returns vary and the top-return episodes serve as prompts.
#pragma once
#include <cstdint>

#include "harmodt/data/dataset.h"

namespace harmodt::data {

struct SyntheticConfig {
  int tasks = 4;
  int episodes = 24;  // per task
  int horizon = 40;   // steps per episode
  int obs_dim = 6;
  int act_dim = 3;
  double task_noise = 0.3;  // spread of W_i around the shared W
  uint64_t seed = 0;
};

Dataset MakeSyntheticDataset(const SyntheticConfig& cfg);

}  // namespace harmodt::data
