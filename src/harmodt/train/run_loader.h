// Loads a finished (or in-progress) training run from its checkpoint for inference tools:
// the model weights, the task masks, the config, task names and normalisation statistics.
// The optimiser state is skipped.
#pragma once
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/masks/masked_params.h"
#include "harmodt/masks/task_masks.h"
#include "harmodt/model/prompt_dt.h"
#include "harmodt/train/config.h"
#include "harmodt/train/method.h"

namespace harmodt::train {

struct LoadedRun {
  nlohmann::json header;
  RunConfig cfg;  // as resolved by the trainer (method conditioning applied)
  MethodSpec method;
  model::PromptDT model{nullptr};
  std::unique_ptr<masks::MaskedParamSet> set;  // null for unmasked methods
  masks::TaskMasks masks;                      // empty for unmasked methods
  std::vector<std::string> task_names;
  std::vector<data::StateStats> stats;  // per task
};

// `path` is a run folder (reads path/checkpoint) or a checkpoint file. UsageError naming the file.
LoadedRun LoadRun(const std::string& path);

}  // namespace harmodt::train
