// VectorEnv and its WorkerPool: batched, thread-count-independent stepping of many envs.
#include "harmodt/envs/vector_env.h"

#include <algorithm>
#include <cstring>

#include "harmodt/core/error.h"
#include "harmodt/core/rng.h"

namespace harmodt::envs {

// ---- WorkerPool ----

WorkerPool::WorkerPool(int num_threads) {
  for (int t = 1; t < std::max(1, num_threads); ++t) workers_.emplace_back([this] { WorkerLoop(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

// Runs indices until none is left; called by the workers and the caller with mu_ unlocked.
void WorkerPool::Drain() {
  for (;;) {
    int i;
    const std::function<void(int)>* fn;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (next_ >= n_) return;
      i = next_++;
      fn = fn_;
    }
    try {
      (*fn)(i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu_);
      if (!error_) error_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mu_);
    if (++finished_ == n_) done_.notify_all();
  }
}

void WorkerPool::WorkerLoop() {
  uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      wake_.wait(lock, [&] { return stop_ || round_ != seen; });
      if (stop_) return;
      seen = round_;
    }
    Drain();
  }
}

void WorkerPool::ParallelFor(int n, const std::function<void(int)>& fn) {
  if (n <= 0) return;
  if (workers_.empty() || n == 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    fn_ = &fn;
    n_ = n;
    next_ = finished_ = 0;
    error_ = nullptr;
    ++round_;
  }
  wake_.notify_all();
  Drain();
  std::unique_lock<std::mutex> lock(mu_);
  done_.wait(lock, [&] { return finished_ == n_; });
  n_ = 0;  // late-waking workers find nothing to do
  if (error_) std::rethrow_exception(error_);
}

// ---- VectorEnv ----

VectorEnv::VectorEnv(std::vector<std::unique_ptr<Env>> envs, VectorEnvConfig config)
    : config_(config), envs_(std::move(envs)) {
  HARMODT_REQUIRE(!envs_.empty(), "VectorEnv needs at least one environment");
  HARMODT_REQUIRE(config_.num_threads >= 1, "--threads must be >= 1 (got {})", config_.num_threads);
  obs_dim_ = envs_[0]->ObservationSpace().dim;
  act_dim_ = envs_[0]->ActionSpace().dim;
  for (const auto& e : envs_) {
    HARMODT_REQUIRE(e->ObservationSpace().dim == obs_dim_ && e->ActionSpace().dim == act_dim_,
                    "VectorEnv: all environments must share obs/action dims ({}/{} vs {}/{})",
                    e->ObservationSpace().dim, e->ActionSpace().dim, obs_dim_, act_dim_);
  }
  const size_t n = envs_.size();
  obs_.assign(n * obs_dim_, 0.0f);
  final_obs_.assign(n * obs_dim_, 0.0f);
  actions_.assign(n * act_dim_, 0.0f);
  rewards_.assign(n, 0.0);
  terminated_.assign(n, 0);
  truncated_.assign(n, 0);
  active_.assign(n, 0);
  results_.resize(n);
  seeds_.assign(n, 0);
  episodes_.assign(n, 0);
  int threads = std::min<int>(config_.num_threads, static_cast<int>(n));
  pool_ = std::make_unique<WorkerPool>(threads);
}

std::unique_ptr<VectorEnv> VectorEnv::Make(const Family& family, const std::vector<int>& tasks,
                                           VectorEnvConfig config) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int t : tasks) {
    HARMODT_REQUIRE(t >= 0 && t < static_cast<int>(family.tasks.size()), "family '{}' has no task {}",
                    family.name, t);
    envs.push_back(family.make(t));
  }
  return std::make_unique<VectorEnv>(std::move(envs), config);
}

void VectorEnv::Reset(const std::vector<uint64_t>& seeds) {
  HARMODT_REQUIRE(seeds.size() == envs_.size(), "VectorEnv::Reset: {} seeds for {} instances", seeds.size(),
                  envs_.size());
  seeds_ = seeds;
  std::fill(episodes_.begin(), episodes_.end(), 0);
  pool_->ParallelFor(size(), [&](int i) { ResetOne(i, seeds_[i]); });
}

void VectorEnv::ResetOne(int i, uint64_t seed) {
  envs_[i]->ResetInto(seed, &obs_[size_t(i) * obs_dim_]);
  active_[i] = 1;
  ++episodes_[i];
}

void VectorEnv::StepOne(int i) {
  rewards_[i] = 0.0;
  terminated_[i] = truncated_[i] = 0;
  if (!active_[i]) return;
  float* obs = &obs_[size_t(i) * obs_dim_];
  StepResult& r = results_[i];
  envs_[i]->StepInto(&actions_[size_t(i) * act_dim_], obs, &r);
  rewards_[i] = r.reward;
  terminated_[i] = r.terminated;
  truncated_[i] = r.truncated;
  if (!(r.terminated || r.truncated)) return;
  std::memcpy(&final_obs_[size_t(i) * obs_dim_], obs, sizeof(float) * obs_dim_);
  active_[i] = 0;
  if (config_.auto_reset) ResetOne(i, core::DeriveSeed(seeds_[i], core::kTagEnv, episodes_[i]));
}

void VectorEnv::Step() {
  pool_->ParallelFor(size(), [this](int i) { StepOne(i); });
}

}  // namespace harmodt::envs
