// Manipulation collector: the family's scripted expert with a noise curriculum (random -> expert
// across a task's episodes, collector.h CurriculumConfig), so the success rate rises over the file
// as in a SAC replay.
#include <algorithm>
#include <chrono>

#include "harmodt/collect/collect_internal.h"
#include "harmodt/core/error.h"

namespace harmodt::collect::internal {

namespace {

// Stream of the per-episode curriculum draws (competent or not, noise scale); separate from the
// step noise so the anneal shape draws exactly what it drew before the learning-curve shape.
constexpr uint64_t kCurriculumDraws = 6;

// Perturbs the expert's action `a` (env space): a uniform random action with probability
// `p_random`, else Gaussian noise of std `sigma` (in units of the box half-width), then clipped.
void Perturb(std::vector<float>& a, const envs::Box& box, double p_random, double sigma, CounterRng& rng) {
  bool random = rng.Uniform() < p_random;
  for (int i = 0; i < box.dim; ++i) {
    float half = 0.5f * (box.high[i] - box.low[i]);
    float noise = rng.Normal();  // drawn either way so the stream position depends only on the step
    float u = rng.Uniform();
    a[i] = random ? box.low[i] + u * (box.high[i] - box.low[i])
                  : a[i] + static_cast<float>(sigma) * half * noise;
    a[i] = std::clamp(a[i], box.low[i], box.high[i]);
  }
}

}  // namespace

TaskCollection CollectScriptedTask(const envs::Family& family, int task, const CollectConfig& cfg,
                                   const TaskProgress& progress) {
  HARMODT_REQUIRE(static_cast<bool>(family.expert), "family {} has no scripted expert", family.name);
  auto t0 = std::chrono::steady_clock::now();
  auto env = family.make(task);
  auto expert = family.expert(task);
  const envs::Box& box = env->ActionSpace();
  const int horizon = env->MaxEpisodeSteps();
  RunLength len = ResolveRunLength(family, CollectorKind::kScripted, cfg);
  const int64_t episodes = ScriptedEpisodes(len, horizon);
  const uint64_t ts = TaskSeed(cfg.seed, task);
  CounterRng rng(core::DeriveSeed(ts, kNoise));

  TaskCollection c;
  int64_t steps = 0, successes = 0;
  for (int64_t e = 0; e < episodes; ++e) {
    CounterRng draws(core::DeriveSeed(ts, kCurriculumDraws, e));
    const double u_competent = draws.Uniform(), u_scale = draws.Uniform();
    const auto noise = cfg.curriculum.Noise(e, episodes, u_competent, u_scale);
    uint64_t seed = core::DeriveSeed(ts, kRunEpisode, e);
    auto obs = env->Reset(seed);
    expert->Reset(seed);
    EpisodeBuilder b;
    for (int t = 0; t < horizon; ++t) {
      auto a = expert->Act(obs);
      Perturb(a, box, noise.p_random, noise.sigma, rng);
      auto r = env->Step(a);
      b.Add(obs, a, r);
      obs = std::move(r.obs);
      if (r.terminated || r.truncated) break;
    }
    c.run.episodes.push_back(b.Take());
    steps += c.run.episodes.back().length;
    successes += c.run.episodes.back().AnySuccess() ? 1 : 0;
    if (progress)
      progress(e + 1, fmt::format("noise={:.2f} success={:.2f}", noise.sigma, double(successes) / (e + 1)));
  }

  ActFn clean = [&](const std::vector<float>& o) { return expert->Act(o); };
  auto on_reset = [&](uint64_t seed) { expert->Reset(seed); };
  std::map<std::string, double> prompt_terms;
  c.run.prompts = Rollouts(*env, clean, cfg.prompt_episodes, ts, kPromptEpisode, &prompt_terms, on_reset);
  c.expert = Rollouts(*env, clean, cfg.expert_episodes, ts, kExpertEpisode, &c.report.final_terms, on_reset);
  const auto& fin = c.expert.empty() ? c.run.prompts : c.expert;
  if (c.expert.empty()) c.report.final_terms = prompt_terms;
  c.report.final_policy = ComputeSliceStats(fin, 0, fin.size());
  c.report.env_steps = steps;
  c.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace harmodt::collect::internal
