// The training loop of --method mtiql (docs/mtiql.md): one task per iteration as train::Trainer
// (round robin or uniform), iql.batch_size transitions of it, one IQL update (iql::Agent::Update),
// metrics.jsonl (the IQL loss terms), atomic checkpoints in run::Checkpoint's format and exact
// resume, periodic evaluation through the same hook as the transformer methods.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/data/sampler.h"
#include "harmodt/iql/agent.h"
#include "harmodt/iql/transitions.h"
#include "harmodt/run/checkpoint.h"
#include "harmodt/run/config.h"
#include "harmodt/run/method.h"
#include "harmodt/run/snapshot.h"
#include "harmodt/train/run_state.h"

namespace harmodt::train {

class IqlTrainer : public RunState {
 public:
  // Resolves iql.hidden (0: MTBC's parameter count at the run's model.* settings, written back into
  // the config), builds the networks and the samplers; `ds` must outlive the trainer.
  IqlTrainer(run::RunConfig cfg, const data::Dataset& ds);

  // As train::Trainer::Run: trains to train.steps (or `stop_at`), resuming from out_dir/checkpoint,
  // under the folder's lock; a non-finite loss stops it (CommandFailed) with the last checkpoint intact.
  void Run(const std::string& out_dir, bool show_progress = true, int64_t stop_at = 0);
  using EvalHook = std::function<double(const run::Snapshot&)>;
  void SetEvalHook(EvalHook hook) { eval_hook_ = std::move(hook); }

  // One iteration (counted in step()) on `task`; stops the run (CommandFailed) at a non-finite loss.
  iql::UpdateInfo TrainStep(int task);
  // The next iteration's task: round robin (step mod N) or uniform from the sampler stream.
  int NextTask();
  // The actor's learning rate at iteration t (1-based): cosine from iql.actor_lr to 0 over
  // train.steps (IQL's schedule), or constant.
  double ActorLearningRate(int64_t t) const;

  run::Snapshot Snapshot();
  // The three networks, their targets and Adam moments.
  run::CheckpointTensors Tensors() override;

  iql::Agent& agent() { return *agent_; }
  const run::RunConfig& config() const override { return cfg_; }
  const iql::TransitionSampler& transitions() const { return *transitions_; }
  // MTBC's parameter count at this run's model.* settings (what iql.hidden = 0 matches).
  int64_t mtbc_params() const { return mtbc_params_; }
  static void RequestStop();

 private:
  const data::SegmentSampler& segments() const override { return *segments_; }
  void HeaderExtras(run::Checkpoint& c) const override;
  [[noreturn]] void Diverged(const std::string& what) const;

  run::RunConfig cfg_;
  run::MethodSpec method_;
  int64_t mtbc_params_ = 0;
  std::unique_ptr<data::SegmentSampler> segments_;  // MTBC's training episodes and statistics
  std::unique_ptr<iql::TransitionSampler> transitions_;
  std::unique_ptr<iql::Agent> agent_;
  iql::TransitionBatch batch_;
  EvalHook eval_hook_;
};

}  // namespace harmodt::train
