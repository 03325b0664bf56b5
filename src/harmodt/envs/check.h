// Rolling out a learning-free policy on a task for a few episodes with the vector runner, and the
// statistics `harmodt envs check` prints (return, success, length, steps/s).
#pragma once
#include <cstdint>
#include <string>

#include "harmodt/envs/env.h"

namespace harmodt::envs {

struct CheckConfig {
  std::string policy = "random";  // random | zero | expert
  int episodes = 10;              // episodes per task, run side by side in one VectorEnv
  int threads = 1;                // VectorEnv threads
  uint64_t seed = 0;              // episode e of task t starts from EpisodeSeed(seed, t, e)
};

struct CheckStats {
  int episodes = 0;
  double mean_return = 0.0, std_return = 0.0;
  double success_rate = 0.0;  // fraction of episodes with info.success at any step
  double mean_length = 0.0;   // steps
  int warnings = 0;           // episodes that ended abnormally (NaN action, divergence)
  int64_t steps = 0;          // env steps taken
  double steps_per_s = 0.0;   // env steps per wall second, policy time included
};

// The reset seed of episode `episode` of `task` in a check run with `seed`.
uint64_t EpisodeSeed(uint64_t seed, int task, int episode);

// Runs cfg.episodes episodes of `task` of `family` with cfg.policy. UsageError on a bad policy.
CheckStats CheckTask(const Family& family, int task, const CheckConfig& cfg);

}  // namespace harmodt::envs
