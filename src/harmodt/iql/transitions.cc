#include "harmodt/iql/transitions.h"

#include <algorithm>

#include "harmodt/core/error.h"

namespace harmodt::iql {
namespace {

constexpr float kActionLimit = 1.0f - 1e-5f;

// Transitions of an episode: every step with a next row, and the last step when it is terminal.
int64_t EpisodeTransitions(const data::Episode& e) {
  if (e.length <= 0) return 0;
  return (e.length - 1) + (e.terminals[e.length - 1] ? 1 : 0);
}

}  // namespace

void TransitionBatch::Resize(int b, int s, int a) {
  B = b, S = s, A = a;
  states.assign(static_cast<size_t>(b) * s, 0.0f);
  next_states.assign(static_cast<size_t>(b) * s, 0.0f);
  actions.assign(static_cast<size_t>(b) * a, 0.0f);
  rewards.assign(b, 0.0f);
  dones.assign(b, 0.0f);
  task_ids.assign(b, 0);
}

double ReturnSpanScale(const std::vector<double>& returns) {
  if (returns.empty()) return 1.0;
  const auto [lo, hi] = std::minmax_element(returns.begin(), returns.end());
  const double span = *hi - *lo;
  return span < 1e-9 ? 1.0 : 1000.0 / span;
}

TransitionSampler::TransitionSampler(const data::Dataset& ds, const data::SegmentSampler& segments,
                                     const std::string& reward_norm)
    : ds_(ds), seg_(segments) {
  const int N = seg_.num_tasks();
  cum_.resize(N);
  scale_.assign(N, 1.0);
  std::vector<double> all_returns;
  for (int i = 0; i < N; ++i) {
    std::vector<double> returns;
    int64_t c = 0;
    for (int e : seg_.train_episodes(i)) {
      const data::Episode& ep = ds_.tasks[i].episodes[e];
      cum_[i].push_back(c += EpisodeTransitions(ep));
      returns.push_back(ep.Return());
    }
    HARMODT_REQUIRE(c > 0,
                    "task '{}' has no transition with a next state (every training episode has one step and "
                    "is not terminal): MTIQL cannot learn from it",
                    ds_.tasks[i].name);
    if (reward_norm == "per_task") scale_[i] = ReturnSpanScale(returns);
    all_returns.insert(all_returns.end(), returns.begin(), returns.end());
  }
  if (reward_norm == "global") scale_.assign(N, ReturnSpanScale(all_returns));
}

void TransitionSampler::Normalise(int task, const float* in, float* out) const {
  const int S = ds_.obs_dim;
  if (seg_.config().normalization == "none") {
    std::copy(in, in + S, out);
    return;
  }
  const data::StateStats& st = seg_.stats(task);
  for (int d = 0; d < S; ++d) out[d] = (in[d] - st.mean[d]) / st.std[d];
}

void TransitionSampler::Sample(int task, int B, std::mt19937_64& rng, TransitionBatch* out) const {
  const int S = ds_.obs_dim, A = ds_.act_dim;
  out->Resize(B, S, A);
  const auto& cum = cum_[task];
  const auto& eps = seg_.train_episodes(task);
  const float scale = static_cast<float>(scale_[task]);
  for (int b = 0; b < B; ++b) {
    const int64_t pick = std::uniform_int_distribution<int64_t>(0, cum.back() - 1)(rng);
    const size_t ei = std::upper_bound(cum.begin(), cum.end(), pick) - cum.begin();
    const int t = static_cast<int>(pick - (ei == 0 ? 0 : cum[ei - 1]));
    const data::Episode& e = ds_.tasks[task].episodes[eps[ei]];
    const bool last = t + 1 >= e.length;  // only when terminal: s' is not used
    Normalise(task, &e.obs[static_cast<size_t>(t) * S], &out->states[static_cast<size_t>(b) * S]);
    Normalise(task, &e.obs[static_cast<size_t>(last ? t : t + 1) * S],
              &out->next_states[static_cast<size_t>(b) * S]);
    for (int k = 0; k < A; ++k)
      out->actions[static_cast<size_t>(b) * A + k] =
          std::clamp(e.actions[static_cast<size_t>(t) * A + k], -kActionLimit, kActionLimit);
    out->rewards[b] = e.rewards[t] * scale;
    out->dones[b] = e.terminals[t] ? 1.0f : 0.0f;
    out->task_ids[b] = task;
  }
}

}  // namespace harmodt::iql
