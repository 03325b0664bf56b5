// SAC replay buffer (see replay_buffer.h).
#include "harmodt/collect/replay_buffer.h"

#include <vector>

#include "harmodt/core/rng.h"

namespace harmodt::collect {

ReplayBuffer::ReplayBuffer(int64_t capacity, int obs_dim, int act_dim, torch::Device device, uint64_t seed)
    : capacity_(capacity), obs_dim_(obs_dim), act_dim_(act_dim), device_(device), seed_(seed) {
  auto opt = torch::TensorOptions().dtype(torch::kFloat32).device(device);
  obs_ = torch::zeros({capacity, obs_dim}, opt);
  actions_ = torch::zeros({capacity, act_dim}, opt);
  rewards_ = torch::zeros({capacity, 1}, opt);
  next_obs_ = torch::zeros({capacity, obs_dim}, opt);
  not_done_ = torch::zeros({capacity, 1}, opt);
}

namespace {
// Copies host rows [n, d] into `dst` rows [at, at + n).
void CopyRows(torch::Tensor& dst, int64_t at, int n, int d, const float* src) {
  auto host = torch::from_blob(const_cast<float*>(src), {n, d}, torch::kFloat32);
  dst.narrow(0, at, n).copy_(host);
}
}  // namespace

void ReplayBuffer::Add(int n, const float* obs, const float* actions, const float* rewards,
                       const float* next_obs, const float* terminated) {
  std::vector<float> not_done(n);  // [n]
  for (int i = 0; i < n; ++i) not_done[i] = 1.0f - terminated[i];
  int done = 0;
  while (done < n) {  // at most two chunks when the ring wraps
    int chunk = static_cast<int>(std::min<int64_t>(n - done, capacity_ - next_));
    CopyRows(obs_, next_, chunk, obs_dim_, obs + int64_t{done} * obs_dim_);
    CopyRows(actions_, next_, chunk, act_dim_, actions + int64_t{done} * act_dim_);
    CopyRows(rewards_, next_, chunk, 1, rewards + done);
    CopyRows(next_obs_, next_, chunk, obs_dim_, next_obs + int64_t{done} * obs_dim_);
    CopyRows(not_done_, next_, chunk, 1, not_done.data() + done);
    next_ = (next_ + chunk) % capacity_;
    done += chunk;
  }
  size_ = std::min(capacity_, size_ + n);
}

TransitionBatch ReplayBuffer::Sample(int batch) {
  auto idx = torch::empty({batch}, torch::kInt64);  // [B]
  auto* p = idx.data_ptr<int64_t>();
  for (int i = 0; i < batch; ++i) {
    p[i] = static_cast<int64_t>(core::Mix64(seed_ ^ core::Mix64(draws_++)) % static_cast<uint64_t>(size_));
  }
  idx = idx.to(device_);
  return {obs_.index_select(0, idx), actions_.index_select(0, idx), rewards_.index_select(0, idx),
          next_obs_.index_select(0, idx), not_done_.index_select(0, idx)};
}

}  // namespace harmodt::collect
