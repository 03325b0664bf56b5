// The transitions MTIQL learns from (docs/mtiql.md, "Data"): per task, (s_t, a_t, r_t, s_{t+1},
// done_t) of the training episodes MTBC trains on (a SegmentSampler's: prompt hold-outs removed),
// states normalised with the same statistics. s_{t+1} is the next row of the episode, so the last
// step of an episode is a transition only when it is terminal (done = 1, s' unused); an episode that
// the horizon truncated (a timeout) ends one step earlier, as in D4RL's q-learning datasets.
// Rewards are scaled per IqlConfig::reward_norm; actions are clipped to [-1 + 1e-5, 1 - 1e-5] as in
// IQL's dataset (the actor's mean is a tanh).
#pragma once
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/data/sampler.h"

namespace harmodt::iql {

struct TransitionBatch {
  int B = 0, S = 0, A = 0;
  std::vector<float> states, actions, rewards, next_states, dones;  // [B,S] [B,A] [B] [B,S] [B]
  std::vector<int64_t> task_ids;                                    // [B]
  void Resize(int b, int s, int a);
};

class TransitionSampler {
 public:
  // `segments` gives the training episodes and state statistics of each task (it must outlive this
  // sampler, as `ds`). `reward_norm`: per_task, global or none (IqlConfig::reward_norm). UsageError
  // naming the task when one has no transition.
  TransitionSampler(const data::Dataset& ds, const data::SegmentSampler& segments,
                    const std::string& reward_norm);

  int num_tasks() const { return static_cast<int>(cum_.size()); }
  int64_t transitions(int task) const { return cum_[task].empty() ? 0 : cum_[task].back(); }
  // The factor the rewards of `task` are multiplied by.
  double reward_scale(int task) const { return scale_[task]; }
  // B transitions of `task`, uniformly over its transitions.
  void Sample(int task, int B, std::mt19937_64& rng, TransitionBatch* out) const;

 private:
  void Normalise(int task, const float* in, float* out) const;

  const data::Dataset& ds_;
  const data::SegmentSampler& seg_;
  std::vector<std::vector<int64_t>> cum_;  // per task: cumulative transitions of its training episodes
  std::vector<double> scale_;              // per task
};

// IQL's locomotion reward scale 1000 / (max - min) over `returns` (episode returns); 1 when they
// span less than 1e-9 (every episode scores the same: there is nothing to scale by).
double ReturnSpanScale(const std::vector<double>& returns);

}  // namespace harmodt::iql
