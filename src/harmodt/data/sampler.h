// Segment and prompt samplers (method-facts "Data conventions" and "Prompts"): K-step windows
// left-padded to K (states 0, actions -10, RTG 0, mask 0), trajectories chosen with probability
// proportional to their length, returns-to-go divided by the suite's scale, states normalised,
// and K*-step prompts taken from held-out expert (top-return) episodes of the same task.
//
// Legend: B = batch, K = context, P = prompt steps (K*), S = obs_dim, A = act_dim.
#pragma once
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"

namespace harmodt::data {

struct SamplerConfig {
  std::string normalization = "per_task";
  int prompt_holdout = 5;
  std::string prompt_position = "last";
  int max_ep_len = 1000;  // timesteps are clipped to max_ep_len - 1

  template <class V>
  void Visit(V& v) {
    v("normalization", normalization,
      "state normalisation: per_task (the HarmoDT reference), global (Prompt-DT) or none");
    v("prompt_holdout", prompt_holdout,
      "top-return episodes held out per task for prompts when the file has none");
    v("prompt_position", prompt_position, "prompt window: last (before the final step) or random");
  }
  void Validate() const;
};

// A batch in plain arrays (row-major), ready to be wrapped as tensors.
struct Batch {
  int B = 0, K = 0, P = 0, S = 0, A = 0;
  std::vector<float> states, actions, rtg, mask;                              // [B,K,S] [B,K,A] [B,K] [B,K]
  std::vector<int64_t> timesteps;                                             // [B,K]
  std::vector<float> prompt_states, prompt_actions, prompt_rtg, prompt_mask;  // [B,P,S] [B,P,A] [B,P] [B,P]
  std::vector<int64_t> prompt_timesteps;                                      // [B,P]
  std::vector<int64_t> task_ids;                                              // [B]
  void Resize(int b, int k, int p, int s, int a);
};

class SegmentSampler {
 public:
  SegmentSampler(const Dataset& ds, SamplerConfig cfg, int context, int prompt_length);

  int num_tasks() const { return static_cast<int>(ds_.tasks.size()); }
  // B training segments (with prompts) from task `task`.
  void Sample(int task, int B, std::mt19937_64& rng, Batch* out) const;
  // Writes one prompt for `task` into row `b` of `out` (the evaluation prompt when rng == nullptr:
  // the best-return prompt episode).
  void WritePrompt(int task, int b, std::mt19937_64* rng, Batch* out) const;

  const StateStats& stats(int task) const {
    return cfg_.normalization == "global" ? global_ : per_task_[task];
  }
  // Training episode indices of `task` (prompt hold-outs removed).
  const std::vector<int>& train_episodes(int task) const { return train_eps_[task]; }
  const std::vector<const Episode*>& prompt_episodes(int task) const { return prompt_eps_[task]; }
  const SamplerConfig& config() const { return cfg_; }

 private:
  void Normalise(int task, const float* in, float* out) const;

  const Dataset& ds_;
  SamplerConfig cfg_;
  int K_, P_;
  std::vector<StateStats> per_task_;
  StateStats global_;
  std::vector<std::vector<int>> train_eps_;              // per task
  std::vector<std::vector<int64_t>> cum_len_;            // per task: cumulative lengths of train_eps_
  std::vector<std::vector<const Episode*>> prompt_eps_;  // per task, best return first
};

// Undiscounted suffix sums of `rewards` (the returns-to-go), unscaled.
std::vector<double> ReturnsToGo(const std::vector<float>& rewards);

}  // namespace harmodt::data
