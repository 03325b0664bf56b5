// What both training loops (train::Trainer for the transformer methods, train::IqlTrainer for
// mtiql) keep between iterations besides their networks, and how it goes into and out of a
// checkpoint (run::Checkpoint): the iteration counter, the step of the last checkpoint, the best
// periodic evaluation, the run's sampling stream and the config keys a resume may change. Each
// trainer says what its checkpoint holds (Tensors) and adds its own header facts (HeaderExtras).
#pragma once
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/data/sampler.h"
#include "harmodt/run/checkpoint.h"
#include "harmodt/run/config.h"

namespace harmodt::train {

class RunState {
 public:
  RunState(const RunState&) = delete;
  RunState& operator=(const RunState&) = delete;
  virtual ~RunState() = default;

  int64_t step() const { return step_; }
  // Config keys ("train.steps", "train.lr") a resume may change. A resume whose config differs
  // from its checkpoint's in any other key (besides the operational ones, run::IsOperationalKey)
  // is refused with a UsageError listing them.
  void AllowChanges(std::vector<std::string> keys) { allowed_changes_ = std::move(keys); }

  // What a checkpoint written now would say about the run (config, step, RNG, tasks, statistics,
  // the best evaluation, and the trainer's own facts).
  run::Checkpoint Header() const;
  // What a checkpoint holds: the parameters, their optimiser moments, and the trainer's state.
  virtual run::CheckpointTensors Tensors() = 0;
  void SaveCheckpoint(const std::string& path);
  // Resumes from `path` (run::Checkpoint::RequireResumable first): tensors, step, best, RNG.
  void LoadCheckpoint(const std::string& path);
  // Writes the checkpoint to `path` when `score` (the periodic evaluation at step t) beats the
  // best so far; ties keep the earlier one.
  void KeepIfBest(int64_t t, double score, const std::string& path);

  virtual const run::RunConfig& config() const = 0;
  const data::Dataset& dataset() const { return ds_; }

 protected:
  explicit RunState(const data::Dataset& ds) : ds_(ds) {}
  // The sampler whose per-task statistics the checkpoint records.
  virtual const data::SegmentSampler& segments() const = 0;
  // The trainer's own header facts (its optimiser's step, its masks' layout).
  virtual void HeaderExtras(run::Checkpoint& c) const = 0;
  // Called after a resume has loaded the checkpoint `c`.
  virtual void Resumed(const run::Checkpoint& c) { (void)c; }

  const data::Dataset& ds_;
  std::mt19937_64 rng_;      // the run's sampling stream
  int64_t step_ = 0;         // iterations done
  int64_t saved_step_ = -1;  // step of the checkpoint last written or loaded (-1: none)
  int64_t best_step_ = -1;   // step of the best periodic evaluation (-1: none), in checkpoint.best
  double best_score_ = 0;
  std::vector<std::string> allowed_changes_;
};

}  // namespace harmodt::train
