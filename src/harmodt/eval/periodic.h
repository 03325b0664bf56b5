// Periodic evaluation during training (Trainer::SetEvalHook, train.eval_every): the same batched
// evaluator as `harmodt eval`, run on the trainer's live weights.
#pragma once
#include <functional>
#include <string>

#include "harmodt/data/dataset.h"
#include "harmodt/eval/evaluator.h"
#include "harmodt/run/snapshot.h"

namespace harmodt::eval {

// A hook that evaluates the train split of the live weights (a run::Snapshot) with `opt`, prompts
// from `prompt_data` (which must outlive the hook), appends one line to run_dir/eval_history.jsonl
// and returns the suite mean. Training is unaffected: no gradients, and neither the trainer's RNG
// nor its dropout counters are touched. With opt.group (several ranks) the hook runs on every rank:
// each evaluates its share of the episodes, and rank 0 writes the line.
std::function<double(const run::Snapshot&)> PeriodicEval(const data::Dataset& prompt_data,
                                                         const EvalOptions& opt, const std::string& run_dir);

}  // namespace harmodt::eval
