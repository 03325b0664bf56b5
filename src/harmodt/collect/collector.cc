// Collector front end: configuration, run lengths, shared episode helpers and dataset assembly.
#include "harmodt/collect/collector.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "harmodt/collect/collect_internal.h"
#include "harmodt/core/config.h"
#include "harmodt/core/error.h"
#include "harmodt/core/progress.h"
#include "harmodt/core/text.h"
#include "harmodt/core/torch_setup.h"

namespace harmodt::collect {

Quality ParseQuality(const std::string& text, const std::string& flag) {
  if (text == "near-optimal") return Quality::kNearOptimal;
  if (text == "sub-optimal") return Quality::kSubOptimal;
  if (text == "expert") return Quality::kExpert;
  core::FailUsage("{} {}: expected near-optimal, sub-optimal or expert", flag, text);
}

std::string QualityName(Quality q) {
  switch (q) {
    case Quality::kNearOptimal:
      return "near-optimal";
    case Quality::kSubOptimal:
      return "sub-optimal";
    case Quality::kExpert:
      return "expert";
  }
  return "?";
}

CollectorKind ResolveCollector(const std::string& text, const envs::Family& family, const std::string& flag) {
  if (text == "sac") return CollectorKind::kSac;
  if (text == "scripted") {
    HARMODT_REQUIRE(static_cast<bool>(family.expert), "{} scripted: family {} has no scripted expert", flag,
                    family.name);
    return CollectorKind::kScripted;
  }
  HARMODT_REQUIRE(text == "auto", "{} {}: expected auto, sac or scripted", flag, text);
  if (family.eval.has_success && family.expert) return CollectorKind::kScripted;
  return CollectorKind::kSac;
}

std::string CollectorName(CollectorKind k) { return k == CollectorKind::kSac ? "sac" : "scripted-expert"; }

void CurriculumConfig::Validate() const {
  HARMODT_REQUIRE(shape == "learning_curve" || shape == "anneal",
                  "curriculum.shape '{}': expected learning_curve or anneal", shape);
  HARMODT_REQUIRE(midpoint > 0 && midpoint < 1, "curriculum.midpoint must be in (0, 1) (got {})", midpoint);
  HARMODT_REQUIRE(steepness > 0, "curriculum.steepness must be > 0 (got {})", steepness);
  HARMODT_REQUIRE(competent_noise >= 0, "curriculum.competent_noise must be >= 0 (got {})", competent_noise);
  HARMODT_REQUIRE(action_noise >= 0, "curriculum.action_noise must be >= 0 (got {})", action_noise);
  HARMODT_REQUIRE(random_prob >= 0 && random_prob <= 1, "curriculum.random_prob must be in [0, 1] (got {})",
                  random_prob);
  HARMODT_REQUIRE(anneal_end > 0 && anneal_end <= 1, "curriculum.anneal_end must be in (0, 1] (got {})",
                  anneal_end);
}

double CurriculumConfig::Scale(int64_t episode, int64_t episodes) const {
  if (episodes <= 1) return 0.0;
  double span = anneal_end * static_cast<double>(episodes - 1);
  return std::max(0.0, 1.0 - static_cast<double>(episode) / span);
}

double CurriculumConfig::Competence(int64_t episode, int64_t episodes) const {
  const double x = episodes > 1 ? static_cast<double>(episode) / static_cast<double>(episodes - 1) : 1.0;
  return 1.0 / (1.0 + std::exp(-steepness * (x - midpoint)));
}

CurriculumConfig::StepNoise CurriculumConfig::Noise(int64_t episode, int64_t episodes, double u_competent,
                                                    double u_scale) const {
  StepNoise n;
  if (shape == "anneal") {
    const double s = Scale(episode, episodes);
    n.p_random = random_prob * s, n.sigma = action_noise * s;
    return n;
  }
  const double c = Competence(episode, episodes);
  n.competent = u_competent < c;
  if (n.competent) {
    n.sigma = competent_noise * (1.0 - c);
  } else {
    const double s = 1.0 - c * u_scale;  // in (1 - c, 1]
    n.p_random = random_prob * s, n.sigma = action_noise * s;
  }
  return n;
}

void CollectConfig::Validate() const {
  HARMODT_REQUIRE(episodes_per_task >= 0, "--episodes-per-task must be >= 0 (got {})", episodes_per_task);
  HARMODT_REQUIRE(transitions_per_task >= 0, "--transitions-per-task must be >= 0 (got {})",
                  transitions_per_task);
  HARMODT_REQUIRE(expert_episodes >= 0, "expert_episodes must be >= 0 (got {})", expert_episodes);
  HARMODT_REQUIRE(prompt_episodes >= 1, "--prompt-episodes must be >= 1 (got {})", prompt_episodes);
  HARMODT_REQUIRE(num_envs >= 1, "--num-envs must be >= 1 (got {})", num_envs);
  HARMODT_REQUIRE(shards >= 1 && shard >= 0 && shard < shards, "--shard {}/{}: expected K/N with 1 <= K <= N",
                  shard + 1, shards);
  HARMODT_REQUIRE(shards == 1 || !parts_dir.empty(),
                  "--shard: a shard writes parts only, so it needs a parts folder");
  sac.Validate();
  curriculum.Validate();
}

void CollectConfig::ApplyOverrides(const std::vector<std::string>& sets) {
  for (const auto& s : sets) {
    const core::Override o = core::ParseOverride(s);
    const bool ok = (o.group == "sac" && core::GroupSet("sac", sac, o.name, o.value)) ||
                    (o.group == "curriculum" && core::GroupSet("curriculum", curriculum, o.name, o.value));
    HARMODT_REQUIRE(ok, "--set {}: unknown key '{}.{}' (groups: sac, curriculum)", s, o.group, o.name);
  }
}

void CollectConfig::ResolveExpertEpisodes(const envs::Family& family, CollectorKind kind, bool want_expert) {
  if (expert_episodes >= 0) return;
  if (!want_expert) {
    expert_episodes = 0;
    return;
  }
  const int h = family.eval.horizon > 0 ? family.eval.horizon : 200;
  const int64_t steps = transitions_per_task > 0 ? transitions_per_task : DefaultTransitions(family, kind);
  expert_episodes = episodes_per_task > 0 ? episodes_per_task : (steps + h - 1) / h;
}

std::string OutputPath(const std::string& pattern, Quality q, size_t n_qualities) {
  const size_t at = pattern.find("{quality}");
  if (at == std::string::npos) {
    HARMODT_REQUIRE(n_qualities == 1, "--out {}: with several qualities, put {{quality}} in the file name",
                    pattern);
    return pattern;
  }
  return pattern.substr(0, at) + QualityName(q) + pattern.substr(at + 9);
}

nlohmann::json CollectionReport(const envs::Family& family, CollectorKind kind, const CollectConfig& cfg,
                                const std::vector<TaskCollection>& tasks) {
  nlohmann::json report = internal::Fingerprint(family, kind, cfg);  // the settings that define the data
  report["threads"] = cfg.threads;
  report["tasks"] = nlohmann::json::object();
  for (const auto& t : tasks) report["tasks"][t.report.task] = ToJson(t.report);
  return report;
}

int64_t CollectConfig::DefaultTransitions(const envs::Family& family, CollectorKind kind) {
  // Sized so a whole family collects in about an hour on the 2-core machine (docs/collect.md);
  // the paper's 1 M transitions per task are a flag away.
  int horizon = family.eval.horizon > 0 ? family.eval.horizon : 200;
  return kind == CollectorKind::kSac ? int64_t{200} * horizon : int64_t{100} * horizon;
}

SliceStats ComputeSliceStats(const std::vector<data::Episode>& eps, size_t begin, size_t end) {
  SliceStats s;
  end = std::min(end, eps.size());
  for (size_t i = begin; i < end; ++i) {
    const double r = eps[i].Return();
    s.min_return = s.episodes == 0 ? r : std::min(s.min_return, r);
    s.max_return = s.episodes == 0 ? r : std::max(s.max_return, r);
    ++s.episodes;
    s.transitions += eps[i].length;
    s.mean_return += r;
    s.success_rate += eps[i].AnySuccess() ? 1.0 : 0.0;
  }
  if (s.episodes > 0) {
    s.mean_return /= s.episodes;
    s.success_rate /= s.episodes;
  }
  return s;
}

int64_t TaskUnits(const envs::Family& family, CollectorKind kind, const CollectConfig& cfg) {
  const internal::RunLength len = internal::ResolveRunLength(family, kind, cfg);
  const int horizon = family.eval.horizon;
  if (kind == CollectorKind::kScripted) return internal::ScriptedEpisodes(len, horizon);
  return len.steps > 0 ? len.steps : len.episodes * horizon;
}

TaskCollection CollectTask(const envs::Family& family, int task, CollectorKind kind, const CollectConfig& cfg,
                           const TaskProgress& progress) {
  HARMODT_REQUIRE(task >= 0 && task < static_cast<int>(family.tasks.size()),
                  "task index {} out of range for {}", task, family.name);
  cfg.Validate();
  std::optional<core::Progress> bar;  // a task on its own: its own bar
  TaskProgress report = progress;
  if (!report && cfg.progress) {
    bar.emplace("collect " + family.tasks[task].name, TaskUnits(family, kind, cfg));
    report = [&](int64_t done, const std::string& metrics) { bar->Update(done, metrics); };
  }
  TaskCollection c = kind == CollectorKind::kSac ? internal::CollectSacTask(family, task, cfg, report)
                                                 : internal::CollectScriptedTask(family, task, cfg, report);
  if (bar) bar->Finish();
  c.run.name = family.tasks[task].name;
  c.run.params = family.tasks[task].params;
  const auto& eps = c.run.episodes;
  c.report.task = c.run.name;
  c.report.first_half = ComputeSliceStats(eps, 0, eps.size() / 2);
  c.report.second_half = ComputeSliceStats(eps, eps.size() / 2, eps.size());
  return c;
}

std::vector<TaskCollection> CollectFamily(const envs::Family& family, CollectorKind kind,
                                          const CollectConfig& cfg,
                                          const std::function<void(const TaskCollection&)>& on_task) {
  cfg.Validate();
  core::ConfigureTorch(cfg.threads);
  std::vector<int> all, ids;
  for (const auto& name : cfg.tasks) all.push_back(family.TaskIndex(name));
  if (cfg.tasks.empty()) {
    for (int i = 0; i < static_cast<int>(family.tasks.size()); ++i) all.push_back(i);
  }
  for (size_t p = 0; p < all.size(); ++p)
    if (static_cast<int>(p % cfg.shards) == cfg.shard) ids.push_back(all[p]);
  const bool curve = kind == CollectorKind::kSac && !cfg.log_path.empty();
  // Without parts, the lines go straight to the curve file: a new collection starts it afresh.
  if (curve && cfg.parts_dir.empty() && !cfg.resume) std::filesystem::remove(cfg.log_path);
  const nlohmann::json fp = internal::Fingerprint(family, kind, cfg);
  const int64_t units = TaskUnits(family, kind, cfg), n = static_cast<int64_t>(ids.size());
  std::optional<core::Progress> bar;  // the whole job, in task units, so its ETA is the job's
  if (cfg.progress)
    bar.emplace(fmt::format("collect {} ({})", family.name, core::Count(n, "task")), n * units);
  std::vector<TaskCollection> out;
  for (int id : ids) {
    TaskCollection c;
    bool loaded =
        cfg.resume && !cfg.parts_dir.empty() && internal::LoadPart(cfg.parts_dir, family, id, fp, &c);
    const int64_t before = static_cast<int64_t>(out.size()) * units;
    const std::string task = fmt::format("task {}/{} {}", out.size() + 1, n, family.tasks[id].name);
    if (!loaded) {
      TaskProgress progress;
      if (bar)
        progress = [&](int64_t done, const std::string& metrics) {
          bar->Update(before + std::min(done, units), task + " " + metrics);
        };
      c = CollectTask(family, id, kind, cfg, progress);
      if (!cfg.parts_dir.empty()) internal::SavePart(cfg.parts_dir, family, c, fp);
    }
    out.push_back(std::move(c));
    if (bar) bar->Update(before + units, task + (loaded ? " (resumed)" : " done"));
    if (on_task) on_task(out.back());
  }
  if (bar) bar->Finish();
  if (curve && !cfg.parts_dir.empty() && cfg.shards == 1)
    internal::WriteCurve(cfg.parts_dir, family, ids, cfg.log_path);
  return out;
}

data::Dataset AssembleDataset(const envs::Family& family, const std::vector<TaskCollection>& tasks, Quality q,
                              CollectorKind kind, uint64_t seed) {
  data::Dataset ds;
  ds.family = family.name;
  ds.obs_dim = family.obs_dim;
  ds.act_dim = family.act_dim;
  ds.collector = CollectorName(kind);
  ds.quality = QualityName(q);
  ds.seed = seed;
  ds.horizon = family.eval.horizon;
  ds.return_scale = family.eval.return_scale;
  ds.target_return = family.eval.target_return;
  for (const auto& c : tasks) {
    data::TaskData t;
    t.name = c.run.name;
    t.params = c.run.params;
    t.prompts = c.run.prompts;
    const auto& eps = c.run.episodes;
    if (q == Quality::kNearOptimal) t.episodes = eps;
    if (q == Quality::kSubOptimal) t.episodes.assign(eps.begin(), eps.begin() + eps.size() / 2);
    if (q == Quality::kExpert) t.episodes = c.expert;
    HARMODT_REQUIRE(!t.episodes.empty(), "task {}: no episodes for quality {} (run too short?)", t.name,
                    QualityName(q));
    ds.tasks.push_back(std::move(t));
  }
  return ds;
}

namespace internal {

float CounterRng::Normal() {
  float u1 = std::max(Uniform(), 1e-7f), u2 = Uniform();
  return std::sqrt(-2.0f * std::log(u1)) * std::cos(6.2831853f * u2);
}

void EpisodeBuilder::Add(const std::vector<float>& obs, const std::vector<float>& action,
                         const envs::StepResult& r) {
  Add(obs.data(), static_cast<int>(obs.size()), action.data(), static_cast<int>(action.size()), r.reward,
      r.terminated, r.truncated, r.info);
}

void EpisodeBuilder::Add(const float* obs, int obs_dim, const float* action, int act_dim, double reward,
                         bool terminated, bool truncated, const envs::StepInfo& info) {
  ep_.obs.insert(ep_.obs.end(), obs, obs + obs_dim);
  ep_.actions.insert(ep_.actions.end(), action, action + act_dim);
  ep_.rewards.push_back(static_cast<float>(reward));
  ep_.terminals.push_back(terminated ? 1 : 0);
  ep_.truncations.push_back(!terminated && truncated ? 1 : 0);
  ep_.success.push_back(info.success ? 1 : 0);
  ++ep_.length;
  for (const auto& [k, v] : info.terms) term_sums_[k] += v;
}

data::Episode EpisodeBuilder::Take() {
  // An episode cut at the horizon by the caller still ends with a truncation flag.
  if (ep_.length > 0 && !ep_.terminals.back()) ep_.truncations.back() = 1;
  data::Episode e = std::move(ep_);
  ep_ = data::Episode();
  term_sums_.clear();
  return e;
}

std::vector<float> ScaleToBox(const float* a, const envs::Box& box) {
  std::vector<float> out(box.dim);
  for (int i = 0; i < box.dim; ++i) {
    float c = std::clamp(a[i], -1.0f, 1.0f);
    out[i] = box.low[i] + 0.5f * (c + 1.0f) * (box.high[i] - box.low[i]);
  }
  return out;
}

std::vector<float> ScaleFromBox(const std::vector<float>& a, const envs::Box& box) {
  std::vector<float> out(box.dim);
  for (int i = 0; i < box.dim; ++i) {
    float w = box.high[i] - box.low[i];
    out[i] = w > 0 ? std::clamp(2.0f * (a[i] - box.low[i]) / w - 1.0f, -1.0f, 1.0f) : 0.0f;
  }
  return out;
}

std::vector<data::Episode> Rollouts(envs::Env& env, const ActFn& act, int64_t episodes, uint64_t task_seed,
                                    uint64_t stream, std::map<std::string, double>* terms,
                                    const std::function<void(uint64_t)>& on_reset) {
  std::vector<data::Episode> out;
  std::map<std::string, double> sums;
  for (int64_t e = 0; e < episodes; ++e) {
    uint64_t seed = core::DeriveSeed(task_seed, stream, e);
    auto obs = env.Reset(seed);
    if (on_reset) on_reset(seed);
    EpisodeBuilder b;
    for (int t = 0; t < env.MaxEpisodeSteps(); ++t) {
      auto a = act(obs);
      auto r = env.Step(a);
      b.Add(obs, a, r);
      obs = std::move(r.obs);
      if (r.terminated || r.truncated) break;
    }
    for (const auto& [k, v] : b.TermSums()) sums[k] += v;
    out.push_back(b.Take());
  }
  if (terms) {
    int64_t n = 0;
    for (const auto& e : out) n += e.length;
    for (const auto& [k, v] : sums) (*terms)[k] = n > 0 ? v / n : 0.0;
  }
  return out;
}

int64_t ScriptedEpisodes(const RunLength& len, int horizon) {
  return len.episodes > 0 ? len.episodes : (len.steps + horizon - 1) / horizon;
}

RunLength ResolveRunLength(const envs::Family& family, CollectorKind kind, const CollectConfig& cfg) {
  if (cfg.episodes_per_task > 0) return {0, cfg.episodes_per_task};
  if (cfg.transitions_per_task > 0) return {cfg.transitions_per_task, 0};
  return {CollectConfig::DefaultTransitions(family, kind), 0};
}

}  // namespace internal
}  // namespace harmodt::collect
