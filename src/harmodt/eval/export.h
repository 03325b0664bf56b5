// `harmodt export`: one task's policy of a trained run as a self-contained file for harmodt_infer
// (infer/policy_file.h, docs/export.md): the body theta * M_i (whole masked rows and columns of the
// block matrices dropped), the dense embeddings and head, the task's state statistics, return scale
// and target, and the prompt's keys and values per layer computed once here.
#pragma once
#include <string>

#include "harmodt/data/dataset.h"
#include "harmodt/eval/conditioning.h"
#include "harmodt/infer/policy_file.h"
#include "harmodt/run/snapshot.h"

namespace harmodt::eval {

// The policy of `task` (trained: its own mask; unseen test task: the voted mask of eq. 14, or with
// unseen_mask "prompt" the prompt-chosen trained task's mask or id, prompt_choice.h) with its prompt
// from `prompt_data`. `source` names the checkpoint in the file. UsageError for an unknown task.
// `chosen`, when given, receives the task's conditioning (the prompt choice and its losses).
infer::PolicyFile ExportPolicy(const run::Snapshot& v, const data::Dataset& prompt_data,
                               const std::string& task, const std::string& source,
                               const std::string& unseen_mask = "voted", TaskConditioning* chosen = nullptr);

// The two halves of ExportPolicy, which the evaluator's packed engine (evaluator.h) also builds
// its infer::Model and infer::Conditioning from:
// - the header (model shape, return scale and target) and the arrays of `body` (theta * M_g, or
//   theta when empty; whole masked rows and columns dropped), the dense embeddings and the head;
// - the task's arrays into `p`: its state statistics, its MTDT task row and the prompt's keys and
//   values, computed once with `body` (PromptDTImpl::EncodePrompt).
infer::PolicyFile ExportModel(const run::Snapshot& v, const std::vector<torch::Tensor>& body);
infer::PolicyFile ExportHeader(const run::Snapshot& v);  // ExportModel's header alone
void ExportTask(const run::Snapshot& v, TaskConditioning& c, const std::vector<torch::Tensor>& body,
                infer::PolicyFile* p);

// The largest |a_infer - a_torch| over `steps` steps of `batch` episodes of `file`'s task: the run's
// LibTorch policy (eval::Policy) acts in the environment from the evaluator's episode seeds, and
// harmodt_infer acts on the same observations and rewards (an episode that ends restarts; both
// policies keep their window). The LibTorch policy conditions an unseen task as the file says (a
// "prompt-" conditioning: the prompt choice). What `harmodt export --verify` reports.
double VerifyExport(const run::Snapshot& v, const data::Dataset& prompt_data, const infer::PolicyFile& file,
                    int steps, int batch = 1);

}  // namespace harmodt::eval
