// Locomotion collector: trains one SAC on one task over `num_envs` environments stepped together
// and records every trajectory of the run (random -> converged) plus final-policy rollouts.
#include <fstream>
#include <nlohmann/json.hpp>

#include "harmodt/collect/collect_internal.h"
#include "harmodt/core/error.h"
#include "harmodt/core/progress.h"
#include "harmodt/train/torch_setup.h"

namespace harmodt::collect::internal {

namespace {

// One environment of the run and its episode in progress.
struct Slot {
  std::unique_ptr<envs::Env> env;
  std::vector<float> obs;  // [S]
  EpisodeBuilder episode;
  bool active = false;
};

// Learning-curve writer: one JSON line per finished training episode.
class CurveLog {
 public:
  explicit CurveLog(const std::string& path) {
    if (path.empty()) return;
    out_.open(path, std::ios::app);
    HARMODT_REQUIRE(out_.good(), "--log {}: cannot open for writing", path);
  }
  void Write(const nlohmann::json& j) {
    if (out_.is_open()) out_ << j.dump() << '\n' << std::flush;
  }

 private:
  std::ofstream out_;
};

// The state of one task's SAC run.
class SacRun {
 public:
  SacRun(const envs::Family& family, int task, const CollectConfig& cfg);
  TaskCollection Run();

 private:
  bool StartEpisode(Slot& s);
  void Step();  // one step of every active env, the replay insert and the gradient updates
  void FinishEpisode(Slot& s);
  torch::Tensor Actions(const std::vector<Slot*>& active);  // [n, A] in [-1, 1]
  nlohmann::json Metrics() const;

  const envs::Family& family_;
  int task_;
  const CollectConfig& cfg_;
  uint64_t task_seed_;
  torch::Device device_;
  std::vector<Slot> slots_;
  int obs_dim_ = 0, act_dim_ = 0, horizon_ = 0;
  RunLength len_;
  std::unique_ptr<ReplayBuffer> buffer_;
  std::unique_ptr<Sac> sac_;
  CounterRng rng_;
  CurveLog curve_;
  TaskCollection out_;
  int64_t steps_ = 0, started_ = 0;
  double update_credit_ = 0;
  SacStats last_;
  std::chrono::steady_clock::time_point t0_;
};

SacRun::SacRun(const envs::Family& family, int task, const CollectConfig& cfg)
    : family_(family),
      task_(task),
      cfg_(cfg),
      task_seed_(TaskSeed(cfg.seed, task)),
      device_(train::ParseDevice(cfg.device)),
      len_(ResolveRunLength(family, CollectorKind::kSac, cfg)),
      rng_(core::DeriveSeed(task_seed_, kNoise)),
      curve_(cfg.log_path) {
  slots_.resize(cfg.num_envs);
  for (auto& s : slots_) s.env = family.make(task);
  const auto& env = *slots_[0].env;
  obs_dim_ = env.ObservationSpace().dim;
  act_dim_ = env.ActionSpace().dim;
  horizon_ = env.MaxEpisodeSteps();
  int64_t capacity =
      len_.steps > 0 ? len_.steps + int64_t{cfg.num_envs} * horizon_ : len_.episodes * horizon_;
  buffer_ = std::make_unique<ReplayBuffer>(capacity, obs_dim_, act_dim_, device_,
                                           core::DeriveSeed(task_seed_, kLearner, 1));
  sac_ =
      std::make_unique<Sac>(obs_dim_, act_dim_, cfg.sac, device_, core::DeriveSeed(task_seed_, kLearner, 0));
}

bool SacRun::StartEpisode(Slot& s) {
  bool more = len_.episodes > 0 ? started_ < len_.episodes : steps_ < len_.steps;
  s.active = more;
  if (more) s.obs = s.env->Reset(core::DeriveSeed(task_seed_, kRunEpisode, started_++));
  return more;
}

torch::Tensor SacRun::Actions(const std::vector<Slot*>& active) {
  const int n = static_cast<int>(active.size());
  if (steps_ < cfg_.sac.random_steps) {
    auto a = torch::empty({n, act_dim_});  // [n, A]
    float* p = a.data_ptr<float>();
    for (int64_t i = 0; i < int64_t{n} * act_dim_; ++i) p[i] = 2.0f * rng_.Uniform() - 1.0f;
    return a;
  }
  auto obs = torch::empty({n, obs_dim_});  // [n, S]
  for (int i = 0; i < n; ++i)
    std::copy(active[i]->obs.begin(), active[i]->obs.end(), obs[i].data_ptr<float>());
  return sac_->Act(obs, /*deterministic=*/false).contiguous();
}

void SacRun::Step() {
  std::vector<Slot*> active;
  for (auto& s : slots_) {
    if (s.active) active.push_back(&s);
  }
  const int n = static_cast<int>(active.size());
  torch::Tensor a = Actions(active);                                                            // [n, A]
  std::vector<float> obs(int64_t{n} * obs_dim_), next(int64_t{n} * obs_dim_), rew(n), term(n);  // [n, S], [n]
  const envs::Box& box = active[0]->env->ActionSpace();
  for (int i = 0; i < n; ++i) {
    Slot& s = *active[i];
    const float* ai = a.data_ptr<float>() + int64_t{i} * act_dim_;
    auto env_a = ScaleToBox(ai, box);
    auto r = s.env->Step(env_a);
    s.episode.Add(s.obs, env_a, r);
    std::copy(s.obs.begin(), s.obs.end(), obs.begin() + int64_t{i} * obs_dim_);
    std::copy(r.obs.begin(), r.obs.end(), next.begin() + int64_t{i} * obs_dim_);
    rew[i] = static_cast<float>(r.reward);
    term[i] = r.terminated ? 1.0f : 0.0f;
    s.obs = std::move(r.obs);
    if (r.terminated || r.truncated || s.episode.Length() >= horizon_) s.active = false;  // finished below
  }
  buffer_->Add(n, obs.data(), a.data_ptr<float>(), rew.data(), next.data(), term.data());
  steps_ += n;
  if (steps_ >= cfg_.sac.update_after) {
    for (update_credit_ += n * cfg_.sac.updates_per_step; update_credit_ >= 1.0; update_credit_ -= 1.0) {
      last_ = sac_->Update(buffer_->Sample(cfg_.sac.batch_size));
    }
  }
  for (Slot* s : active) {
    if (!s->active) FinishEpisode(*s);
  }
}

nlohmann::json SacRun::Metrics() const {
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  return {{"task", family_.tasks[task_].name},
          {"env_steps", steps_},
          {"updates", sac_->Updates()},
          {"losses/q", last_.q_loss},
          {"losses/actor", last_.actor_loss},
          {"charts/alpha", last_.alpha},
          {"charts/entropy", last_.entropy},
          {"charts/q_mean", last_.q_mean},
          {"perf/SPS", secs > 0 ? steps_ / secs : 0.0},
          {"time_s", secs}};
}

void SacRun::FinishEpisode(Slot& s) {
  auto terms = s.episode.TermSums();
  data::Episode ep = s.episode.Take();
  nlohmann::json j = Metrics();
  j["episode"] = out_.run.episodes.size();
  j["charts/episode_return"] = ep.Return();
  j["charts/episode_length"] = ep.length;
  j["charts/success"] = ep.AnySuccess();
  for (const auto& [k, v] : terms) j["terms/" + k] = v / std::max(1, ep.length);  // per-step means
  curve_.Write(j);
  out_.run.episodes.push_back(std::move(ep));
  StartEpisode(s);
}

TaskCollection SacRun::Run() {
  t0_ = std::chrono::steady_clock::now();
  const int64_t total = len_.steps > 0 ? len_.steps : len_.episodes * horizon_;
  std::unique_ptr<core::Progress> bar;
  if (cfg_.progress) bar = std::make_unique<core::Progress>("collect " + family_.tasks[task_].name, total);
  for (auto& s : slots_) StartEpisode(s);
  while (std::any_of(slots_.begin(), slots_.end(), [](const Slot& s) { return s.active; })) {
    Step();
    if (bar) {
      const auto& eps = out_.run.episodes;
      double ret = eps.empty() ? 0.0 : eps.back().Return();
      bar->Update(std::min(steps_, total), fmt::format("return={:.1f} alpha={:.3f}", ret, last_.alpha));
    }
  }
  if (bar) bar->Finish();

  // Final policy: deterministic (tanh of the mean) rollouts with their own seeds.
  ActFn greedy = [&](const std::vector<float>& o) {
    auto t = torch::from_blob(const_cast<float*>(o.data()), {1, obs_dim_}, torch::kFloat32);
    auto a = sac_->Act(t, /*deterministic=*/true).contiguous();  // [1, A]
    return ScaleToBox(a.data_ptr<float>(), slots_[0].env->ActionSpace());
  };
  envs::Env& env = *slots_[0].env;
  std::map<std::string, double> prompt_terms;
  out_.run.prompts = Rollouts(env, greedy, cfg_.prompt_episodes, task_seed_, kPromptEpisode, &prompt_terms);
  out_.expert =
      Rollouts(env, greedy, cfg_.expert_episodes, task_seed_, kExpertEpisode, &out_.report.final_terms);
  const auto& fin = out_.expert.empty() ? out_.run.prompts : out_.expert;
  if (out_.expert.empty()) out_.report.final_terms = prompt_terms;
  out_.report.final_policy = ComputeSliceStats(fin, 0, fin.size());
  out_.report.env_steps = steps_;
  out_.report.updates = sac_->Updates();
  out_.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  return std::move(out_);
}

}  // namespace

TaskCollection CollectSacTask(const envs::Family& family, int task, const CollectConfig& cfg) {
  SacRun run(family, task, cfg);
  return run.Run();
}

}  // namespace harmodt::collect::internal
