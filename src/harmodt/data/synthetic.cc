#include "harmodt/data/synthetic.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "harmodt/core/rng.h"

namespace harmodt::data {

Dataset MakeSyntheticDataset(const SyntheticConfig& cfg) {
  const int S = cfg.obs_dim, A = cfg.act_dim;
  std::mt19937_64 rng(core::DeriveSeed(cfg.seed, core::kTagSynthetic));
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<float> shared(static_cast<size_t>(A) * S);
  for (auto& w : shared) w = normal(rng) / std::sqrt(static_cast<float>(S));

  Dataset ds;
  ds.family = "synthetic";
  ds.obs_dim = S;
  ds.act_dim = A;
  ds.collector = "synthetic";
  ds.quality = "near-optimal";
  ds.seed = cfg.seed;
  ds.horizon = cfg.horizon;
  ds.return_scale = cfg.horizon;
  ds.target_return = cfg.horizon;
  for (int i = 0; i < cfg.tasks; ++i) {
    TaskData task;
    task.name = "task" + std::to_string(i);
    const float sigma = (i % 2 == 0) ? 1.0f : -1.0f;
    task.params["sigma"] = sigma;
    std::vector<float> W(shared.size());
    for (size_t k = 0; k < W.size(); ++k)
      W[k] = sigma * (shared[k] +
                      static_cast<float>(cfg.task_noise) * normal(rng) / std::sqrt(static_cast<float>(S)));
    for (int e = 0; e < cfg.episodes; ++e) {
      const float noise = cfg.episodes > 1 ? static_cast<float>(e) / (cfg.episodes - 1) : 0.0f;  // 0 = expert
      Episode ep;
      ep.length = cfg.horizon;
      std::vector<float> s(S);
      for (auto& x : s) x = normal(rng);
      for (int t = 0; t < cfg.horizon; ++t) {
        ep.obs.insert(ep.obs.end(), s.begin(), s.end());
        double err = 0;
        std::vector<float> a(A);
        for (int r = 0; r < A; ++r) {
          float z = 0;
          for (int c = 0; c < S; ++c) z += W[static_cast<size_t>(r) * S + c] * s[c];
          const float expert = std::tanh(z);
          a[r] = std::clamp(expert + noise * normal(rng), -1.0f, 1.0f);
          err += (a[r] - expert) * (a[r] - expert);
        }
        ep.actions.insert(ep.actions.end(), a.begin(), a.end());
        ep.rewards.push_back(static_cast<float>(1.0 - err / A));
        ep.terminals.push_back(0);
        ep.truncations.push_back(t + 1 == cfg.horizon ? 1 : 0);
        ep.success.push_back(err / A < 0.01 ? 1 : 0);
        for (int c = 0; c < S; ++c) s[c] = 0.9f * s[c] + 0.3f * a[c % A] + 0.1f * normal(rng);
      }
      task.episodes.push_back(std::move(ep));
    }
    ds.tasks.push_back(std::move(task));
  }
  return ds;
}

}  // namespace harmodt::data
