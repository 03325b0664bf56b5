// VectorEnv: steps N environment instances (any mix of tasks) in parallel on a small thread pool
// over one batched observation/action buffer, so one batched policy forward serves all of them.
// Each instance only touches its own row, so results are identical for any thread count.
// Legend: N = number of instances, O = observation dim, A = action dim.
#pragma once
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "harmodt/envs/env.h"

namespace harmodt::envs {

// A fixed pool: ParallelFor(n, fn) runs fn(0..n-1) on the workers and the calling thread.
class WorkerPool {
 public:
  explicit WorkerPool(int num_threads);  // total threads including the caller (>= 1)
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Blocks until every index ran; rethrows the first exception a task threw.
  void ParallelFor(int n, const std::function<void(int)>& fn);

 private:
  void WorkerLoop();
  void Drain();

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* fn_ = nullptr;
  int n_ = 0;
  int next_ = 0;      // next index to run (guarded by mu_)
  int finished_ = 0;  // indices finished in this round
  uint64_t round_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

struct VectorEnvConfig {
  int num_threads = 1;     // threads stepping the instances (1 = the calling thread only)
  bool auto_reset = true;  // reset an instance inside Step as soon as its episode ends
};

class VectorEnv {
 public:
  // All envs must share the observation and action dims (UsageError otherwise).
  VectorEnv(std::vector<std::unique_ptr<Env>> envs, VectorEnvConfig config = {});
  // One instance per entry of `tasks` (indices into family.tasks; repeats allowed).
  static std::unique_ptr<VectorEnv> Make(const Family& family, const std::vector<int>& tasks,
                                         VectorEnvConfig config = {});

  int size() const { return static_cast<int>(envs_.size()); }
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }
  Env& env(int i) { return *envs_[i]; }

  // Starts an episode in every instance: instance i with seeds[i] ([N]). With auto reset, the
  // e-th later episode of instance i uses core::DeriveSeed(seeds[i], kTagEnv, e).
  void Reset(const std::vector<uint64_t>& seeds);
  // Starts a new episode in instance i with `seed` (manual reset, or restarting early).
  void ResetOne(int i, uint64_t seed);
  // Steps every active instance with its row of actions(). Inactive rows are ignored and get
  // reward 0 and no flags.
  void Step();

  float* actions() { return actions_.data(); }                            // [N, A], written by the caller
  const float* observations() const { return obs_.data(); }               // [N, O]
  const float* final_observations() const { return final_obs_.data(); }   // [N, O], see below
  const std::vector<double>& rewards() const { return rewards_; }         // [N], last Step
  const std::vector<uint8_t>& terminated() const { return terminated_; }  // [N], last Step
  const std::vector<uint8_t>& truncated() const { return truncated_; }    // [N], last Step
  // [N] instance is inside an episode. Manual mode: 0 from the end of an episode until ResetOne.
  const std::vector<uint8_t>& active() const { return active_; }
  const StepInfo& info(int i) const { return results_[i].info; }  // last Step of instance i
  int episode_count(int i) const { return episodes_[i]; }         // episodes started since Reset
  // When instance i's episode ended at the last Step, its final observation is row i of
  // final_observations() (with auto reset, observations() already holds the next episode's first).

 private:
  void StepOne(int i);

  VectorEnvConfig config_;
  std::vector<std::unique_ptr<Env>> envs_;
  std::unique_ptr<WorkerPool> pool_;
  int obs_dim_ = 0, act_dim_ = 0;
  std::vector<float> obs_, final_obs_, actions_;  // [N, O], [N, O], [N, A]
  std::vector<double> rewards_;
  std::vector<uint8_t> terminated_, truncated_, active_;
  std::vector<StepResult> results_;  // per-instance scratch (obs unused), reused across steps
  std::vector<uint64_t> seeds_;
  std::vector<int> episodes_;
};

}  // namespace harmodt::envs
