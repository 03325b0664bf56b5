#include "harmodt/train/iql_trainer.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/folder_lock.h"
#include "harmodt/core/rng.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/run/loader.h"
#include "harmodt/train/metrics_log.h"

namespace harmodt::train {
namespace {

std::atomic<bool> g_stop{false};

// Sums of the update terms over the iterations since the last record.
struct Window {
  iql::UpdateInfo sum;
  int64_t n = 0;
  void Add(const iql::UpdateInfo& u) {
    sum.value_loss += u.value_loss, sum.actor_loss += u.actor_loss, sum.critic_loss += u.critic_loss;
    sum.v_mean += u.v_mean, sum.q_mean += u.q_mean, sum.adv_mean += u.adv_mean;
    sum.weight_mean += u.weight_mean;
    ++n;
  }
};

}  // namespace

void IqlTrainer::RequestStop() { g_stop = true; }

IqlTrainer::IqlTrainer(run::RunConfig cfg, const data::Dataset& ds)
    : RunState(ds), cfg_(std::move(cfg)), method_(run::ParseMethod(cfg_.method)) {
  HARMODT_REQUIRE(method_.iql, "--method {}: train::IqlTrainer trains mtiql only", cfg_.method);
  cfg_.Validate();
  core::ConfigureTorch(cfg_.train.threads);
  method_.Apply(cfg_);  // MTBC's model settings: the count the networks match
  const int N = static_cast<int>(ds_.tasks.size());
  segments_ = std::make_unique<data::SegmentSampler>(ds_, cfg_.sampler, cfg_.model.context, 0);
  transitions_ = std::make_unique<iql::TransitionSampler>(ds_, *segments_, cfg_.iql.reward_norm);
  {
    torch::NoGradGuard ng;
    mtbc_params_ = iql::MtbcParams(cfg_.model, ds_.obs_dim, ds_.act_dim, N);
  }
  if (cfg_.iql.hidden == 0)
    cfg_.iql.hidden = iql::MatchedHidden(mtbc_params_, ds_.obs_dim, ds_.act_dim, N, cfg_.iql.hidden_layers);
  torch::manual_seed(core::DeriveSeed(cfg_.train.seed, core::kTagInit));
  agent_ = std::make_unique<iql::Agent>(cfg_.iql, ds_.obs_dim, ds_.act_dim, N, cfg_.iql.hidden);
  rng_.seed(core::DeriveSeed(cfg_.train.seed, core::kTagSampler));
}

int IqlTrainer::NextTask() {
  const int N = transitions_->num_tasks();
  if (cfg_.train.task_order == "uniform") return std::uniform_int_distribution<int>(0, N - 1)(rng_);
  return static_cast<int>(step_ % N);
}

double IqlTrainer::ActorLearningRate(int64_t t) const {
  const double lr = cfg_.iql.actor_lr;
  if (cfg_.iql.actor_schedule == "constant") return lr;
  // optax.cosine_decay_schedule(lr, train.steps) at update count t - 1.
  const double x = std::min(1.0, static_cast<double>(t - 1) / static_cast<double>(cfg_.train.steps));
  return lr * 0.5 * (1.0 + std::cos(M_PI * x));
}

void IqlTrainer::Diverged(const std::string& what) const {
  const std::string kept = saved_step_ < 0 ? "no checkpoint was written yet"
                                           : fmt::format("its checkpoint of step {} is kept", saved_step_);
  throw core::CommandFailed(
      fmt::format("training diverged at step {}: {}. Nothing of this step was saved; {}. Resume with lower "
                  "learning rates: "
                  "--set iql.critic_lr=X --allow-change iql.critic_lr (and iql.value_lr, iql.actor_lr)",
                  step_, what, kept));
}

iql::UpdateInfo IqlTrainer::TrainStep(int task) {
  ++step_;
  transitions_->Sample(task, cfg_.iql.batch_size, rng_, &batch_);
  const iql::UpdateInfo u = agent_->Update(batch_, step_, ActorLearningRate(step_));
  if (!std::isfinite(u.value_loss)) Diverged("the value loss is " + std::to_string(u.value_loss));
  if (!std::isfinite(u.actor_loss)) Diverged("the actor loss is " + std::to_string(u.actor_loss));
  if (!std::isfinite(u.critic_loss)) Diverged("the critic loss is " + std::to_string(u.critic_loss));
  return u;
}

void IqlTrainer::HeaderExtras(run::Checkpoint& c) const {
  c.optimizer_step = step_;  // the three Adams step once per iteration
}

run::CheckpointTensors IqlTrainer::Tensors() {
  run::CheckpointTensors t;
  t.params = agent_->params();
  t.adam_m = &agent_->adam_m();
  t.adam_v = &agent_->adam_v();
  t.buffers = agent_->targets();
  return t;
}

run::Snapshot IqlTrainer::Snapshot() {
  return run::SnapshotOf(Header(), nullptr, nullptr, nullptr, agent_.get());
}

void IqlTrainer::Run(const std::string& out_dir, bool show_progress, int64_t stop_at) {
  const RunFiles files(out_dir);
  core::FolderLock lock(out_dir);  // one trainer per run folder
  core::RemoveStaleTemporaries(out_dir);
  if (std::ifstream(files.checkpoint).good()) {
    LoadCheckpoint(files.checkpoint);
    files.TruncateAfter(step_);
    std::fprintf(stderr, "resuming %s from step %lld\n", out_dir.c_str(), static_cast<long long>(step_));
  } else {
    files.RemoveLogs();
  }
  core::WriteFileAtomic(files.config, [&](std::ostream& o) { o << cfg_.ToJson().dump(2) << "\n"; });
  const int64_t E = cfg_.train.steps;
  const int64_t until = (stop_at > 0 && stop_at < E) ? stop_at : E;
  MetricsLog log(files.metrics, show_progress ? "train " + cfg_.method : "", until, step_);
  const auto due = [](int64_t t, int64_t every) { return every > 0 && t % every == 0; };
  g_stop = false;
  Window w;
  while (step_ < until && !g_stop) {
    const int task = NextTask();
    w.Add(TrainStep(task));
    const int64_t t = step_;
    log.Step(t);
    if (eval_hook_ && cfg_.train.eval_every > 0 && (due(t, cfg_.train.eval_every) || t == E)) {
      const double score = eval_hook_(Snapshot());
      log.Eval(t, score);
      KeepIfBest(t, score, files.best_checkpoint);
    }
    if (due(t, cfg_.train.log_every) || t == until) {
      const double n = static_cast<double>(std::max<int64_t>(1, w.n));
      const iql::UpdateInfo& s = w.sum;
      log.Terms(t, task,
                {{"iql/value_loss", s.value_loss / n},
                 {"iql/actor_loss", s.actor_loss / n},
                 {"iql/critic_loss", s.critic_loss / n},
                 {"iql/v_mean", s.v_mean / n},
                 {"iql/q_mean", s.q_mean / n},
                 {"iql/adv_mean", s.adv_mean / n},
                 {"iql/weight_mean", s.weight_mean / n},
                 {"train/actor_lr", ActorLearningRate(t)}},
                fmt::format("V {:.4f} Q {:.4f} actor {:.4f} adv {:+.3f}", s.value_loss / n, s.critic_loss / n,
                            s.actor_loss / n, s.adv_mean / n));
      w = Window{};
    }
    if (due(t, cfg_.train.checkpoint_every) && t < E) {
      log.Flush();
      SaveCheckpoint(files.checkpoint);
    }
  }
  log.Flush();
  SaveCheckpoint(files.checkpoint);
  log.Finish();
  if (g_stop)
    std::fprintf(stderr, "stopped at step %lld; checkpoint written, rerun to resume\n",
                 static_cast<long long>(step_));
}

}  // namespace harmodt::train
