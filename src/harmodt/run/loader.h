// Loads a finished (or in-progress) training run from its checkpoint for inference tools: the
// model weights (MTIQL: its networks), the task masks, the config, task names and normalisation
// statistics. The optimiser state is skipped.
#pragma once
#include <memory>
#include <string>

#include "harmodt/masks/masked_params.h"
#include "harmodt/masks/task_masks.h"
#include "harmodt/model/prompt_dt.h"
#include "harmodt/run/checkpoint.h"
#include "harmodt/run/method.h"
#include "harmodt/run/snapshot.h"

namespace harmodt::run {

struct LoadedRun {
  Checkpoint header;  // header.cfg is resolved (method conditioning applied)
  MethodSpec method;
  model::PromptDT model{nullptr};              // null for mtiql
  std::unique_ptr<iql::Agent> iql;             // mtiql only
  std::unique_ptr<masks::MaskedParamSet> set;  // null for unmasked methods
  masks::TaskMasks masks;                      // empty for unmasked methods

  const RunConfig& cfg() const { return header.cfg; }
  const std::vector<std::string>& task_names() const { return header.task_names; }
  // Valid while this LoadedRun lives (it points at model, set and masks).
  run::Snapshot Snapshot();
};

// The Snapshot of weights held elsewhere (a LoadedRun, a live trainer) described by header `h`:
// config, method, task names and statistics, family, return scale, target and step from `h`.
Snapshot SnapshotOf(const Checkpoint& h, model::PromptDTImpl* model, const masks::MaskedParamSet* set,
                    const masks::TaskMasks* masks, const iql::Agent* agent = nullptr);

// `path` is a run folder (reads path/checkpoint) or a checkpoint file. UsageError naming the file.
LoadedRun LoadRun(const std::string& path);
// For tools that act with the transformer (export, rendering, the stateful policy): UsageError naming
// `what` for an mtiql run, whose policy is an MLP actor (`harmodt eval` evaluates it).
void RequireTransformer(const Snapshot& v, const std::string& what);

// The task masks of a masked run and its header, without building the model when the checkpoint
// records its mask layout (older checkpoints are loaded whole). `path` is as for LoadRun, a masks-only
// file, or a folder with no checkpoint but a masks-only file (kMasksFile: a published run).
masks::TaskMasks LoadMasks(const std::string& path, Checkpoint* header = nullptr);

// Writes the task masks of the run at `path` (as for LoadMasks) to `out` as a masks-only file
// (Checkpoint::SaveMasks), atomically. Returns false, writing nothing, for an unmasked run.
bool ExportMasks(const std::string& path, const std::string& out);

}  // namespace harmodt::run
