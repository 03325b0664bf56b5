// harmodt sweep as a library call: train + eval over a grid of config values (paper Section 5.3),
// resumable, several points at once, each point a child process of the harmodt binary.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace harmodt::sweep {

// The sweep's settings, one field per `harmodt sweep` flag (error messages name the flags).
struct SweepSpec {
  std::string data;                  // --data: dataset .h5 ("synthetic" only with dry_run)
  std::string methods;               // --method: comma-separated methods
  std::string out;                   // --out: runs go to OUT/<method>/<key=value,...>/s<seed>
  std::vector<std::string> grid;     // --grid: KEY=V1,V2,... each (Cartesian product)
  std::string seeds = "0";           // --seeds: comma-separated training seeds
  int64_t steps = -1;                // --steps: training iterations per run (-1: the config's)
  int threads = -1;                  // --threads per child (-1: theirs)
  std::vector<std::string> sets;     // --set group.key=value for every run
  int eval_episodes = -1;            // --eval-episodes (-1: eval's default)
  std::string eval_split = "train";  // --eval-split: train, test or all
  std::string prompt_data;           // --prompt-data for eval
  int jobs = 1;                      // --jobs: points at once
  bool dry_run = false;              // --dry-run: print the points and commands only
  std::string exe;                   // the harmodt binary the children run (empty: this process's)
};

// Runs the sweep (or prints it, with dry_run). Throws core::UsageError naming the flag on bad
// settings before anything runs, and core::CommandFailed when a child fails (exit 1, naming its
// log) or on Ctrl-C / SIGTERM (exit 130, after the running trainings checkpointed).
void RunSweep(const SweepSpec& spec);

}  // namespace harmodt::sweep
