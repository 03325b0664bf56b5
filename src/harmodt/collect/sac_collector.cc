// Locomotion collector: trains one SAC on one task over `num_envs` instances of an envs::VectorEnv
// (one batched actor call per step) and records every trajectory of the run (random -> converged) plus
// final-policy rollouts.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "harmodt/collect/collect_internal.h"
#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/envs/vector_env.h"

namespace harmodt::collect::internal {

namespace {

// The episode in progress of one VectorEnv instance.
struct Slot {
  EpisodeBuilder episode;
  bool running = false;  // inside an episode of the run (false once the budget is spent)
};

// Learning-curve writer: one JSON line per finished training episode. A task's SAC run always starts
// from scratch (a collection resumes per finished task), so the lines an earlier, interrupted attempt
// left for the task are dropped first: the curve holds each task's episodes once. With a parts
// folder the task has a file of its own there (started afresh), from which the collection writes
// the curve file at its end; without one the lines go to the curve file itself.
class CurveLog {
 public:
  explicit CurveLog(const CollectConfig& cfg, const std::string& task) {
    if (cfg.log_path.empty()) return;
    if (cfg.parts_dir.empty()) {
      DropTask(cfg.log_path, task);
      out_.open(cfg.log_path, std::ios::app);
      HARMODT_REQUIRE(out_.good(), "--log {}: cannot open for writing", cfg.log_path);
      return;
    }
    std::filesystem::create_directories(cfg.parts_dir);
    const std::string path = PartCurvePath(cfg.parts_dir, task);
    out_.open(path, std::ios::trunc);
    HARMODT_REQUIRE(out_.good(), "{}: cannot open for writing", path);
  }
  void Write(const nlohmann::json& j) {
    if (out_.is_open()) out_ << j.dump() << '\n' << std::flush;
  }

  static void DropTask(const std::string& path, const std::string& task) {
    std::ifstream in(path);
    if (!in) return;
    std::ostringstream kept;
    bool dropped = false;
    for (std::string line; std::getline(in, line);) {
      const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
      if (j.is_object() && j.value("task", "") == task)
        dropped = true;
      else
        kept << line << '\n';
    }
    in.close();
    if (dropped) core::WriteFileAtomic(path, [&](std::ostream& o) { o << kept.str(); });
  }

 private:
  std::ofstream out_;
};

// The state of one task's SAC run.
class SacRun {
 public:
  SacRun(const envs::Family& family, int task, const CollectConfig& cfg);
  TaskCollection Run(const TaskProgress& progress);

 private:
  bool StartEpisode(int i);
  void Step();  // one step of every running env, the replay insert and the gradient updates
  void FinishEpisode(int i);
  torch::Tensor Actions();  // [N, A] in [-1, 1]
  nlohmann::json Metrics() const;

  const envs::Family& family_;
  int task_;
  const CollectConfig& cfg_;
  uint64_t task_seed_;
  torch::Device device_;
  std::unique_ptr<envs::VectorEnv> venv_;  // N instances of the task, manual resets
  std::vector<Slot> slots_;                // [N]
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
      device_(core::ParseDevice(cfg.device)),
      len_(ResolveRunLength(family, CollectorKind::kSac, cfg)),
      rng_(core::DeriveSeed(task_seed_, kNoise)),
      curve_(cfg, family.tasks[task].name) {
  venv_ = envs::VectorEnv::Make(family, std::vector<int>(cfg.num_envs, task),
                                {/*num_threads=*/1, /*auto_reset=*/false});
  slots_.resize(cfg.num_envs);
  obs_dim_ = venv_->obs_dim();
  act_dim_ = venv_->act_dim();
  horizon_ = venv_->env(0).MaxEpisodeSteps();
  int64_t capacity =
      len_.steps > 0 ? len_.steps + int64_t{cfg.num_envs} * horizon_ : len_.episodes * horizon_;
  buffer_ = std::make_unique<ReplayBuffer>(capacity, obs_dim_, act_dim_, device_,
                                           core::DeriveSeed(task_seed_, kLearner, 1));
  sac_ =
      std::make_unique<Sac>(obs_dim_, act_dim_, cfg.sac, device_, core::DeriveSeed(task_seed_, kLearner, 0));
}

bool SacRun::StartEpisode(int i) {
  bool more = len_.episodes > 0 ? started_ < len_.episodes : steps_ < len_.steps;
  slots_[i].running = more;
  if (more) venv_->ResetOne(i, core::DeriveSeed(task_seed_, kRunEpisode, started_++));
  return more;
}

torch::Tensor SacRun::Actions() {
  const int n = venv_->size();
  if (steps_ < cfg_.sac.random_steps) {
    auto a = torch::empty({n, act_dim_});  // [N, A]
    float* p = a.data_ptr<float>();
    for (int64_t i = 0; i < int64_t{n} * act_dim_; ++i) p[i] = 2.0f * rng_.Uniform() - 1.0f;
    return a;
  }
  auto obs = torch::from_blob(const_cast<float*>(venv_->observations()), {n, obs_dim_}, torch::kFloat32);
  return sac_->Act(obs, /*deterministic=*/false).contiguous();  // [N, A]
}

void SacRun::Step() {
  const int n = venv_->size();
  torch::Tensor a = Actions();                                                                   // [N, A]
  std::vector<float> obs(venv_->observations(), venv_->observations() + int64_t{n} * obs_dim_);  // [N, S]
  const envs::Box& box = venv_->env(0).ActionSpace();
  for (int i = 0; i < n; ++i) {
    auto env_a = ScaleToBox(a.data_ptr<float>() + int64_t{i} * act_dim_, box);
    std::copy(env_a.begin(), env_a.end(), venv_->actions() + int64_t{i} * act_dim_);
  }
  venv_->Step();
  // Replay rows of the running instances: obs [m, S], a [m, A], r [m], next [m, S], terminated [m].
  std::vector<float> r_obs, r_act, r_rew, r_next, r_term;
  std::vector<int> ended;
  for (int i = 0; i < n; ++i) {
    Slot& s = slots_[i];
    if (!s.running) continue;
    const bool term = venv_->terminated()[i], trunc = venv_->truncated()[i];
    const float* o = obs.data() + int64_t{i} * obs_dim_;
    const float* ai = a.data_ptr<float>() + int64_t{i} * act_dim_;
    const float* next =
        (term || trunc ? venv_->final_observations() : venv_->observations()) + int64_t{i} * obs_dim_;
    s.episode.Add(o, obs_dim_, venv_->actions() + int64_t{i} * act_dim_, act_dim_, venv_->rewards()[i], term,
                  trunc, venv_->info(i));
    r_obs.insert(r_obs.end(), o, o + obs_dim_);
    r_act.insert(r_act.end(), ai, ai + act_dim_);
    r_rew.push_back(static_cast<float>(venv_->rewards()[i]));
    r_next.insert(r_next.end(), next, next + obs_dim_);
    r_term.push_back(term ? 1.0f : 0.0f);
    if (term || trunc || s.episode.Length() >= horizon_) ended.push_back(i);
  }
  const int m = static_cast<int>(r_rew.size());
  buffer_->Add(m, r_obs.data(), r_act.data(), r_rew.data(), r_next.data(), r_term.data());
  steps_ += m;
  if (steps_ >= cfg_.sac.update_after) {
    for (update_credit_ += m * cfg_.sac.updates_per_step; update_credit_ >= 1.0; update_credit_ -= 1.0) {
      last_ = sac_->Update(buffer_->Sample(cfg_.sac.batch_size));
    }
  }
  for (int i : ended) FinishEpisode(i);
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

void SacRun::FinishEpisode(int i) {
  auto terms = slots_[i].episode.TermSums();
  data::Episode ep = slots_[i].episode.Take();
  nlohmann::json j = Metrics();
  j["episode"] = out_.run.episodes.size();
  j["charts/episode_return"] = ep.Return();
  j["charts/episode_length"] = ep.length;
  j["charts/success"] = ep.AnySuccess();
  for (const auto& [k, v] : terms) j["terms/" + k] = v / std::max(1, ep.length);  // per-step means
  curve_.Write(j);
  out_.run.episodes.push_back(std::move(ep));
  StartEpisode(i);
}

TaskCollection SacRun::Run(const TaskProgress& progress) {
  t0_ = std::chrono::steady_clock::now();
  const int64_t total = len_.steps > 0 ? len_.steps : len_.episodes * horizon_;
  for (int i = 0; i < venv_->size(); ++i) StartEpisode(i);
  while (std::any_of(slots_.begin(), slots_.end(), [](const Slot& s) { return s.running; })) {
    Step();
    if (progress) {
      const auto& eps = out_.run.episodes;
      double ret = eps.empty() ? 0.0 : eps.back().Return();
      progress(std::min(steps_, total), fmt::format("return={:.1f} alpha={:.3f}", ret, last_.alpha));
    }
  }

  // Final policy: deterministic (tanh of the mean) rollouts with their own seeds.
  ActFn greedy = [&](const std::vector<float>& o) {
    auto t = torch::from_blob(const_cast<float*>(o.data()), {1, obs_dim_}, torch::kFloat32);
    auto a = sac_->Act(t, /*deterministic=*/true).contiguous();  // [1, A]
    return ScaleToBox(a.data_ptr<float>(), venv_->env(0).ActionSpace());
  };
  envs::Env& env = venv_->env(0);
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

TaskCollection CollectSacTask(const envs::Family& family, int task, const CollectConfig& cfg,
                              const TaskProgress& progress) {
  SacRun run(family, task, cfg);
  return run.Run(progress);
}

}  // namespace harmodt::collect::internal
