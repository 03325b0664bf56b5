// The in-memory offline dataset: per task, episodes of observations, actions, rewards and flags.
// Everything the trainer and the samplers read comes from here; the HDF5 reader/writer
// (hdf5_io.h), the npz importer and the synthetic generator all produce a Dataset.
//
// Legend: T = episode length, S = obs_dim, A = act_dim.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace harmodt::data {

constexpr int kFormatVersion = 1;

struct Episode {
  int length = 0;                    // T
  std::vector<float> obs;            // [T, S] row-major: the observation at which action t was taken
  std::vector<float> actions;        // [T, A]
  std::vector<float> rewards;        // [T]
  std::vector<uint8_t> terminals;    // [T] 1 where the MDP ended after step t
  std::vector<uint8_t> truncations;  // [T] 1 where the time limit ended the episode after step t
  std::vector<uint8_t> success;      // [T] info.success at step t (all 0 where undefined)

  double Return() const;    // undiscounted sum of rewards
  bool AnySuccess() const;  // success at any step
};

struct TaskData {
  std::string name;
  std::map<std::string, double> params;  // task parameters (goal velocity, direction, ...)
  std::vector<Episode> episodes;         // training data
  // Expert episodes to draw prompts from, held out from `episodes`. When empty, the sampler holds
  // out the top-return episodes of `episodes` instead (method-facts "Prompts").
  std::vector<Episode> prompts;

  int64_t Transitions() const;
};

struct Dataset {
  std::string family;     // env family name ("cheetah-vel", "mt10", "synthetic", ...)
  int obs_dim = 0;        // S
  int act_dim = 0;        // A
  std::string collector;  // "sac", "scripted-expert", "npz-import", "synthetic"
  std::string quality;    // "near-optimal", "sub-optimal", "expert", ""
  uint64_t seed = 0;
  int horizon = 0;           // max episode length
  double return_scale = 1;   // RTG scale of the suite
  double target_return = 0;  // evaluation target return (unscaled)
  int format_version = kFormatVersion;
  std::vector<TaskData> tasks;

  int64_t Transitions() const;
  // Index of task `name`, or -1.
  int TaskIndex(const std::string& name) const;
  // Checks dims, lengths and finiteness; throws UsageError naming `origin`, the task and the key.
  void Validate(const std::string& origin) const;
};

// Largest |reward| and |action| of any environment harmodt knows, with a wide margin: a larger
// value in a dataset is corruption (a flipped exponent bit gives 1e38) or a unit error. Readers
// refuse it unless asked not to (docs/data-format.md, "Value bounds").
constexpr double kMaxValueMagnitude = 1e6;

// The first reward or action of `e` whose magnitude is above kMaxValueMagnitude.
struct ExtremeValue {
  bool found = false;
  const char* key = "";  // "rewards" or "actions"
  int64_t step = 0;
  int column = 0;  // 0 for rewards
  double value = 0;
  std::string Describe() const;  // "|value| 2.1e+38 at step 3, column 1 is above 1e+06, ..."
};
ExtremeValue FindExtremeValue(const Episode& e, int act_dim);

// Action values outside a box [low, high] (one bound per action dim), over every task's training
// and prompt episodes: how many, and the one farthest outside. A policy whose output is squashed
// into the box (tanh) cannot imitate them, so the CLI warns about them (cmd_data.cc).
struct ActionsOutside {
  int64_t count = 0, values = 0;  // outside / all action values
  double worst = 0;               // the value farthest outside the box
  std::string task;               // its task
  int column = 0;                 // its action dim
};
ActionsOutside CountActionsOutside(const Dataset& ds, const std::vector<float>& low,
                                   const std::vector<float>& high);

// A warning (empty when none) for episodes of `ds` longer than a model's timestep table
// (`max_ep_len` rows): legitimate data, but their later timesteps share the last embedding row.
std::string LongEpisodeWarning(const std::string& origin, const Dataset& ds, int max_ep_len);

// Per-dimension state statistics (std already includes +1e-6, method-facts "Data conventions").
struct StateStats {
  std::vector<float> mean, std;  // [S]
};

// Statistics of one task's training episodes (and of all tasks together for `global`).
StateStats ComputeStateStats(const Dataset& ds, int task);
StateStats ComputeGlobalStateStats(const Dataset& ds);

struct ReturnStats {
  int64_t episodes = 0, transitions = 0;
  double mean_return = 0, max_return = 0, min_return = 0;
  double success_share = 0;  // fraction of episodes with success at any step
};
ReturnStats ComputeReturnStats(const TaskData& task);

}  // namespace harmodt::data
