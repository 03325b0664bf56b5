// What inference needs from a run, whoever holds the weights: a Snapshot of a live trainer
// (train::Trainer::Snapshot, for the periodic evaluation) or of a run loaded from its checkpoint
// (run::LoadedRun::Snapshot). It points at the holder's model and masks, and is valid until the
// holder changes them (the trainer's next step).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/iql/agent.h"
#include "harmodt/masks/masked_params.h"
#include "harmodt/masks/task_masks.h"
#include "harmodt/model/prompt_dt.h"
#include "harmodt/run/config.h"
#include "harmodt/run/method.h"

namespace harmodt::run {

struct Snapshot {
  model::PromptDTImpl* model = nullptr;        // the transformer methods; null for mtiql
  const iql::Agent* iql = nullptr;             // mtiql: its actor acts (null for the others)
  const masks::MaskedParamSet* set = nullptr;  // null for unmasked methods
  const masks::TaskMasks* masks = nullptr;     // null for unmasked methods
  MethodSpec method;
  RunConfig cfg;                        // resolved (MethodSpec::Apply done)
  std::vector<std::string> task_names;  // trained tasks, in task-id order
  std::vector<data::StateStats> stats;  // per trained task (as used in training)
  std::string family;                   // env family ("cheetah-vel", "mt10", "mt50/<task>")
  double return_scale = 1, target_return = 0;
  int64_t step = 0;  // training step of the weights
};

}  // namespace harmodt::run
