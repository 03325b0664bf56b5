// CheckTask: one VectorEnv of `episodes` instances of a task in manual-reset mode, one policy each.
#include "harmodt/envs/check.h"

#include <chrono>
#include <cmath>

#include "harmodt/core/error.h"
#include "harmodt/core/rng.h"
#include "harmodt/envs/policies.h"
#include "harmodt/envs/vector_env.h"

namespace harmodt::envs {

uint64_t EpisodeSeed(uint64_t seed, int task, int episode) {
  return core::DeriveSeed(seed, core::kTagEval, uint64_t(task) * 1000003ull + uint64_t(episode));
}

CheckStats CheckTask(const Family& family, int task, const CheckConfig& cfg) {
  HARMODT_REQUIRE(cfg.episodes >= 1, "--episodes must be >= 1 (got {})", cfg.episodes);
  const int n = cfg.episodes;
  auto vec_ptr =
      VectorEnv::Make(family, std::vector<int>(n, task), {/*num_threads=*/cfg.threads, /*auto_reset=*/false});
  VectorEnv& vec = *vec_ptr;
  std::vector<std::unique_ptr<Policy>> policies;
  std::vector<uint64_t> seeds;
  for (int e = 0; e < n; ++e) {
    seeds.push_back(EpisodeSeed(cfg.seed, task, e));
    policies.push_back(MakePolicy(family, task, cfg.policy, vec.env(e).ActionSpace()));
    policies.back()->Reset(seeds.back());
  }
  const int O = vec.obs_dim(), A = vec.act_dim();
  std::vector<double> returns(n, 0.0);
  std::vector<int> lengths(n, 0), success(n, 0);
  CheckStats s;
  auto t0 = std::chrono::steady_clock::now();
  vec.Reset(seeds);
  std::vector<float> obs(O);
  for (bool any = true; any;) {
    for (int i = 0; i < n; ++i) {
      if (!vec.active()[i]) continue;
      obs.assign(vec.observations() + i * O, vec.observations() + (i + 1) * O);
      std::vector<float> a = policies[i]->Act(obs);
      std::copy(a.begin(), a.end(), vec.actions() + i * A);
    }
    std::vector<uint8_t> was_active = vec.active();
    vec.Step();
    any = false;
    for (int i = 0; i < n; ++i) {
      if (!was_active[i]) continue;
      returns[i] += vec.rewards()[i];
      lengths[i] += 1;
      success[i] |= vec.info(i).success;
      s.warnings += !vec.info(i).warning.empty();
      any |= static_cast<bool>(vec.active()[i]);
    }
  }
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.episodes = n;
  for (int i = 0; i < n; ++i) {
    s.mean_return += returns[i] / n;
    s.mean_length += double(lengths[i]) / n;
    s.success_rate += double(success[i]) / n;
    s.steps += lengths[i];
  }
  for (int i = 0; i < n; ++i) s.std_return += (returns[i] - s.mean_return) * (returns[i] - s.mean_return) / n;
  s.std_return = std::sqrt(s.std_return);
  s.steps_per_s = secs > 0 ? s.steps / secs : 0.0;
  return s;
}

}  // namespace harmodt::envs
