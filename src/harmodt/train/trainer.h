// The training loop of HarmoDT and its baselines (paper Algorithm 1). One task per iteration
// (round robin or uniform), a masked AdamW step for masked methods (eq. 9), the mask update of
// Algorithm 2 every t_m iterations with alpha_t from the cosine schedule, harmony metrics
// (Definitions 3.1-3.2), metrics.jsonl, atomic checkpoints and exact resume.
//
// train.tasks_per_iter = B > 1 takes B different tasks per iteration and sums their masked
// gradients into one step over the union of their masks; over W ranks (dist::Group) each rank
// computes B / W of them and one all-reduce sums them, and the mask update is sharded by task.
// docs/distributed.md states the rules.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/data/sampler.h"
#include "harmodt/dist/group.h"
#include "harmodt/masks/harmony.h"
#include "harmodt/masks/mask_updater.h"
#include "harmodt/masks/masked_params.h"
#include "harmodt/masks/soft_update.h"
#include "harmodt/masks/task_masks.h"
#include "harmodt/masks/update_inputs.h"
#include "harmodt/model/prompt_dt.h"
#include "harmodt/run/checkpoint.h"
#include "harmodt/run/config.h"
#include "harmodt/run/method.h"
#include "harmodt/run/snapshot.h"
#include "harmodt/train/run_state.h"

namespace harmodt::train {

class Trainer : public RunState {
 public:
  // Builds model, masks (ERK), optimiser and sampler; `ds` must outlive the trainer. `group` (not
  // owned; null: this process alone) is the job's ranks: train.tasks_per_iter must be a multiple of
  // its size. Only its rank 0 writes files.
  Trainer(run::RunConfig cfg, const data::Dataset& ds, dist::Group* group = nullptr);

  // Trains until `cfg.train.steps` (or until `stop_at` when 0 < stop_at < steps, e.g. to split a
  // long run into parts), writing into `out_dir` (config.json, metrics.jsonl, checkpoint).
  // Resumes from out_dir/checkpoint when present. `show_progress` draws a bar. Holds the folder's
  // lock (core/folder_lock.h) while it runs and first removes interrupted writes' temporaries.
  // A non-finite loss or gradient norm stops it (CommandFailed) with the last checkpoint intact.
  void Run(const std::string& out_dir, bool show_progress = true, int64_t stop_at = 0);
  // Periodic online evaluation (train.eval_every > 0), on every rank: Run calls `hook` with a Snapshot of
  // the live weights every eval_every steps and at the last step, before that step's mask update; it
  // logs {"step", "eval/mean"} with the returned suite mean into metrics.jsonl and shows it on the
  // progress bar. The hook (the CLI's, which owns the environments) writes DIR/eval_history.jsonl; Run
  // truncates that file with metrics.jsonl on resume.
  using EvalHook = std::function<double(const run::Snapshot&)>;
  void SetEvalHook(EvalHook hook) { eval_hook_ = std::move(hook); }
  // One training iteration (already counted in step()) on `task`; returns the loss.
  double TrainStep(int task) { return TrainIteration({task}); }
  // One iteration on B = tasks.size() different tasks (this rank computes its shard of them):
  // theta <- AdamW on sum_i g_bar_i over the union of the M_i. Returns the mean loss over the B.
  double TrainIteration(const std::vector<int>& tasks);
  // Algorithm 2 at iteration t with alpha_t; returns the stats and logs harmony into `harmony`.
  masks::MaskUpdateStats UpdateMasks(int64_t t, masks::HarmonyResult* harmony = nullptr);
  // harmodt-s: the soft mask update at iteration t (masks/soft_update.h); nothing moves at t = 0, E.
  masks::SoftUpdateStats UpdateSoftMasks(int64_t t, masks::HarmonyResult* harmony = nullptr);
  // Averaged harmony score of the current parameters (masked gradients for masked methods).
  masks::HarmonyResult Harmony();
  // Every t_m iterations, for every method on the same schedule and sampler draws: the mask update
  // (HarmoDT-F/M) or the harmony score alone (the others), plus the mask-update diagnostics
  // (parts of H, agreement share, mask movement, overlaps). Returns the metrics.jsonl record.
  nlohmann::json MaskInterval(int64_t t);

  // What a checkpoint holds: the parameters, their Adam moments, and the task masks (with their soft
  // values for harmodt-s).
  run::CheckpointTensors Tensors() override;

  // The live weights for inference (periodic evaluation); valid until the next step.
  run::Snapshot Snapshot();
  int NextTask() { return NextTasks(1)[0]; }
  // The B different tasks of the next iteration: round robin (slot j of iteration t takes task
  // (t * B + j) mod N) or uniform without replacement from the run's sampler stream.
  std::vector<int> NextTasks(int B);
  double LearningRate(int64_t t) const;
  model::PromptDT& model() { return model_; }
  masks::TaskMasks& task_masks() { return masks_; }
  const masks::MaskedParamSet* masked_set() const { return set_.get(); }
  const run::MethodSpec& method() const { return method_; }
  masks::MaskedAdamW& optimizer() { return *opt_; }
  const run::RunConfig& config() const override { return cfg_; }
  const data::SegmentSampler& sampler() const { return *sampler_; }
  // Requests a clean stop (checkpoint, then return) at the next iteration (e.g. from SIGINT).
  static void RequestStop();

 private:
  const data::SegmentSampler& segments() const override { return *sampler_; }
  void HeaderExtras(run::Checkpoint& c) const override;
  void Resumed(const run::Checkpoint& c) override;
  model::TensorBatch ToTensors(const data::Batch& b) const;
  // Forward and backward of one task's batch with theta * M_task bound (eq. 9); returns the loss.
  double Backward(int task, std::mt19937_64& rng, uint64_t dropout_seed);
  // Algorithm 1's iteration on one task on one process (B = 1): the step reads the bound buffers.
  double SingleTaskStep(int task);
  // g_hat = 1/N sum_i g_bar_i over every rank's shard of the bank (one all-reduce).
  std::vector<float> HarmonyGradient(const std::string& what);
  // The averaged harmony score of the bank's tasks against g_hat, gathered over the ranks.
  masks::HarmonyResult GatheredHarmony(const float* g_hat, const std::string& what);
  // Every rank's shard of the mask rows to every rank (after a sharded mask update).
  void ExchangeMaskRows(const std::string& what);
  // Task `task`'s gradient over `batches` into out [n]: masked by `row` (g_bar_i) or dense (g_i, row
  // null), without dropout; returns the mean loss.
  double TaskGradient(int task, const std::vector<data::Batch>& batches, const uint64_t* row, float* out);
  // One set of grad_batches batches per task from the sampler (shared by g_bar_i and g_i).
  std::vector<std::vector<data::Batch>> GradientBatches();
  // Stops training at a non-finite loss or gradient norm (CommandFailed, exit 1).
  [[noreturn]] void Diverged(const std::string& what) const;

  run::RunConfig cfg_;
  run::MethodSpec method_;
  dist::Group single_;  // used when no group is given
  dist::Group* group_;
  torch::Device device_;
  model::PromptDT model_{nullptr};
  std::unique_ptr<data::SegmentSampler> sampler_;
  std::unique_ptr<masks::MaskedParamSet> set_;          // masked methods
  std::unique_ptr<masks::MaskedParamSet> dense_set_;    // unmasked methods: the same tensors, for harmony
  std::unique_ptr<masks::UpdateInputsBuilder> inputs_;  // over set_ or dense_set_
  masks::TaskMasks masks_;
  masks::TaskMasks masks_init_;  // the ERK initialisation (for mask movement), rebuilt from the seed
  std::unique_ptr<masks::MaskedAdamW> opt_;
  data::Batch batch_;                  // reused sampling buffer
  torch::Tensor flat_;                 // B > 1: what the ranks sum, in one buffer
  std::vector<torch::Tensor> summed_;  // B > 1: sum of the B masked gradients, per masked layer (in flat_)
  std::vector<uint64_t> union_;        // B > 1: the union of the B masks
  bool stop_agreed_ = false;           // several ranks: a stop request reached every rank
  bool StopRequested() const;
  EvalHook eval_hook_;
};

}  // namespace harmodt::train
