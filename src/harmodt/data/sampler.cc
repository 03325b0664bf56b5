#include "harmodt/data/sampler.h"

#include <algorithm>
#include <numeric>

#include "harmodt/core/error.h"

namespace harmodt::data {

void SamplerConfig::Validate() const {
  HARMODT_REQUIRE(normalization == "per_task" || normalization == "global" || normalization == "none",
                  "data.normalization '{}': expected per_task, global or none", normalization);
  HARMODT_REQUIRE(prompt_holdout >= 1, "data.prompt_holdout must be >= 1 (got {})", prompt_holdout);
  HARMODT_REQUIRE(prompt_position == "last" || prompt_position == "random",
                  "data.prompt_position '{}': expected last or random", prompt_position);
}

void Batch::Resize(int b, int k, int p, int s, int a) {
  B = b, K = k, P = p, S = s, A = a;
  states.assign(static_cast<size_t>(b) * k * s, 0.0f);
  actions.assign(static_cast<size_t>(b) * k * a, -10.0f);
  rtg.assign(static_cast<size_t>(b) * k, 0.0f);
  mask.assign(static_cast<size_t>(b) * k, 0.0f);
  timesteps.assign(static_cast<size_t>(b) * k, 0);
  prompt_states.assign(static_cast<size_t>(b) * p * s, 0.0f);
  prompt_actions.assign(static_cast<size_t>(b) * p * a, -10.0f);
  prompt_rtg.assign(static_cast<size_t>(b) * p, 0.0f);
  prompt_mask.assign(static_cast<size_t>(b) * p, 0.0f);
  prompt_timesteps.assign(static_cast<size_t>(b) * p, 0);
  task_ids.assign(b, 0);
}

std::vector<double> ReturnsToGo(const std::vector<float>& rewards) {
  std::vector<double> out(rewards.size());
  double acc = 0;
  for (size_t t = rewards.size(); t-- > 0;) out[t] = (acc += rewards[t]);
  return out;
}

SegmentSampler::SegmentSampler(const Dataset& ds, SamplerConfig cfg, int context, int prompt_length)
    : ds_(ds), cfg_(std::move(cfg)), K_(context), P_(prompt_length) {
  cfg_.Validate();
  const int N = num_tasks();
  global_ = ComputeGlobalStateStats(ds_);
  per_task_.resize(N);
  train_eps_.resize(N);
  cum_len_.resize(N);
  prompt_eps_.resize(N);
  for (int t = 0; t < N; ++t) {
    const TaskData& task = ds_.tasks[t];
    per_task_[t] = ComputeStateStats(ds_, t);
    std::vector<int> order(task.episodes.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return task.episodes[a].Return() > task.episodes[b].Return(); });
    if (!task.prompts.empty()) {
      std::vector<int> porder(task.prompts.size());
      std::iota(porder.begin(), porder.end(), 0);
      std::stable_sort(porder.begin(), porder.end(),
                       [&](int a, int b) { return task.prompts[a].Return() > task.prompts[b].Return(); });
      for (int i : porder) prompt_eps_[t].push_back(&task.prompts[i]);
      train_eps_[t] = order;
    } else {
      // Hold out the top-return episodes for prompts, keeping at least half of the data for training.
      const int n = static_cast<int>(order.size());
      const int hold = n == 1 ? 0 : std::min(cfg_.prompt_holdout, n / 2);
      for (int i = 0; i < std::max(hold, 1); ++i) prompt_eps_[t].push_back(&task.episodes[order[i]]);
      train_eps_[t].assign(order.begin() + hold, order.end());
    }
    std::sort(train_eps_[t].begin(), train_eps_[t].end());
    int64_t c = 0;
    for (int e : train_eps_[t]) cum_len_[t].push_back(c += task.episodes[e].length);
  }
}

void SegmentSampler::Normalise(int task, const float* in, float* out) const {
  const int S = ds_.obs_dim;
  if (cfg_.normalization == "none") {
    std::copy(in, in + S, out);
    return;
  }
  const StateStats& st = stats(task);
  for (int d = 0; d < S; ++d) out[d] = (in[d] - st.mean[d]) / st.std[d];
}

void SegmentSampler::WritePrompt(int task, int b, std::mt19937_64* rng, Batch* out) const {
  if (P_ == 0) return;
  const auto& eps = prompt_eps_[task];
  const Episode& e = rng ? *eps[std::uniform_int_distribution<size_t>(0, eps.size() - 1)(*rng)] : *eps[0];
  const int S = ds_.obs_dim, A = ds_.act_dim;
  // Window end (exclusive): "last" stops before the final step (reference HarmoDT), "random" anywhere.
  int end = std::max(1, e.length - 1);
  if (cfg_.prompt_position == "random" && rng) end = std::uniform_int_distribution<int>(1, e.length)(*rng);
  const int start = std::max(0, end - P_);
  const int len = end - start, pad = P_ - len;
  const std::vector<double> rtg = ReturnsToGo(e.rewards);
  for (int k = 0; k < len; ++k) {
    const int t = start + k, row = b * P_ + pad + k;
    Normalise(task, &e.obs[static_cast<size_t>(t) * S], &out->prompt_states[static_cast<size_t>(row) * S]);
    std::copy_n(&e.actions[static_cast<size_t>(t) * A], A,
                &out->prompt_actions[static_cast<size_t>(row) * A]);
    out->prompt_rtg[row] = static_cast<float>(rtg[t] / ds_.return_scale);
    out->prompt_timesteps[row] = std::min(t, cfg_.max_ep_len - 1);
    out->prompt_mask[row] = 1.0f;
  }
}

void SegmentSampler::Sample(int task, int B, std::mt19937_64& rng, Batch* out) const {
  const int S = ds_.obs_dim, A = ds_.act_dim;
  out->Resize(B, K_, P_, S, A);
  const TaskData& td = ds_.tasks[task];
  const auto& cum = cum_len_[task];
  for (int b = 0; b < B; ++b) {
    out->task_ids[b] = task;
    // Episode with probability proportional to its length, then a uniform start within it.
    const int64_t pick = std::uniform_int_distribution<int64_t>(0, cum.back() - 1)(rng);
    const size_t ei = std::upper_bound(cum.begin(), cum.end(), pick) - cum.begin();
    const Episode& e = td.episodes[train_eps_[task][ei]];
    const int start = std::uniform_int_distribution<int>(0, e.length - 1)(rng);
    const int len = std::min(K_, e.length - start), pad = K_ - len;
    const std::vector<double> rtg = ReturnsToGo(e.rewards);
    for (int k = 0; k < len; ++k) {  // left padding: valid steps fill the last `len` slots
      const int t = start + k, row = b * K_ + pad + k;
      Normalise(task, &e.obs[static_cast<size_t>(t) * S], &out->states[static_cast<size_t>(row) * S]);
      std::copy_n(&e.actions[static_cast<size_t>(t) * A], A, &out->actions[static_cast<size_t>(row) * A]);
      out->rtg[row] = static_cast<float>(rtg[t] / ds_.return_scale);
      out->timesteps[row] = std::min(t, cfg_.max_ep_len - 1);
      out->mask[row] = 1.0f;
    }
    WritePrompt(task, b, &rng, out);
  }
}

}  // namespace harmodt::data
