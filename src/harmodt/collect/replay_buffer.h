// SAC replay buffer: a fixed-capacity ring of transitions held as preallocated tensors on the
// learner's device, with uniform minibatch sampling from a counter-based seeded stream.
//
// Legend: N = capacity, B = batch, S = obs_dim, A = act_dim.
#pragma once
#include <torch/torch.h>

#include <cstdint>

namespace harmodt::collect {

// One minibatch of transitions (all on the buffer's device).
struct TransitionBatch {
  torch::Tensor obs;       // [B, S]
  torch::Tensor actions;   // [B, A] in the policy's [-1, 1] space
  torch::Tensor rewards;   // [B, 1]
  torch::Tensor next_obs;  // [B, S]
  torch::Tensor not_done;  // [B, 1] 0 where the MDP terminated (a time-limit truncation is not done)
};

class ReplayBuffer {
 public:
  ReplayBuffer(int64_t capacity, int obs_dim, int act_dim, torch::Device device, uint64_t seed);

  // Appends `n` transitions given as host row-major arrays: obs/next_obs [n, S], actions [n, A],
  // rewards [n], terminated [n] (1 = no bootstrap).
  void Add(int n, const float* obs, const float* actions, const float* rewards, const float* next_obs,
           const float* terminated);

  // Samples `batch` transitions uniformly (with replacement) from those stored.
  TransitionBatch Sample(int batch);

  int64_t Size() const { return size_; }
  int64_t Capacity() const { return capacity_; }

 private:
  int64_t capacity_;
  int obs_dim_, act_dim_;
  torch::Device device_;
  uint64_t seed_;
  uint64_t draws_ = 0;  // counter of the sampling stream
  int64_t next_ = 0, size_ = 0;
  torch::Tensor obs_, actions_, rewards_, next_obs_, not_done_;  // [N, S] [N, A] [N, 1] [N, S] [N, 1]
};

}  // namespace harmodt::collect
