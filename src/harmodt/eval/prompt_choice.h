// The task-id-free conditioning of an unseen task (eval.unseen_mask = prompt, docs/eval.md "Unseen
// tasks"): of the trained tasks' conditionings (theta * M_i for masked methods, task id i for MTDT
// and MTBC), the one whose policy best predicts the actions of the unseen task's own prompt episode.
// The choice reads the prompt data only, never the task's goal, so it is not an oracle.
//
// The prompt episode is the task's held-out best-return episode of the prompt data, the one its
// prompt is cut from (SegmentSampler::prompt_episodes(task)[0]). It is cut into consecutive K-step
// windows from its first step (the last one shorter, left-padded as a training window: states 0,
// actions -10, RTG 0, mask 0), each with the episode's own returns-to-go / the run's return scale,
// timesteps clipped at max_ep_len - 1, states normalised with the task's statistics, and the task's
// evaluation prompt (TaskConditioning::p_*). Candidate i's loss is the training loss on those
// windows: the mean squared action error over every valid step and action dimension, from
// PromptDTImpl::Forward in eval mode (no dropout, no gradient), summed in double in a fixed order.
// Every step of the episode is predicted once, as in training. Lowest loss wins; ties go to the
// first trained task.
#pragma once
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/data/sampler.h"
#include "harmodt/eval/conditioning.h"
#include "harmodt/run/snapshot.h"

namespace harmodt::eval {

// UsageError naming `flag` unless `value` is "voted" or "prompt".
void CheckUnseenMask(const std::string& value, const std::string& flag = "--unseen-mask (eval.unseen_mask)");

// Whether the rule changes anything for this method: masked methods and methods with a task id.
bool PromptChoiceApplies(const run::Snapshot& v);

// The windows the choice scores for task `c` (statistics and prompt filled: PreparePrompts), as a
// batch of ceil(T / K) rows (task_ids left 0). UsageError when the prompt data lacks the task.
data::Batch PromptEpisodeWindows(const run::Snapshot& v, const data::Dataset& prompt_data,
                                 const TaskConditioning& c);

// The actions [W, K, A] that trained task `candidate`'s conditioning (theta * M_i and/or id i)
// predicts on `windows`: PromptDTImpl::Forward in eval mode, without gradient.
std::vector<float> PromptActions(const run::Snapshot& v, const data::Batch& windows, int candidate);

// The action loss on `windows` of each trained task's conditioning, in task-id order: the mean of
// (PromptActions - actions)^2 over the valid steps (mask 1) and action dimensions.
std::vector<double> PromptLosses(const run::Snapshot& v, const data::Batch& windows);

// For every unseen task of `tasks` (trained < 0) when PromptChoiceApplies: the trained task with the
// lowest PromptLosses becomes its mask group (masked methods) and task id, its conditioning
// "prompt-mask" (masked) or "prompt-id" (task id only), with `chosen` and `prompt_losses` set. Other
// tasks and methods (Prompt-DT: "dense") are left as they are. Needs PreparePrompts first.
void ChooseFromPrompts(const run::Snapshot& v, const data::Dataset& prompt_data,
                       std::vector<TaskConditioning>& tasks);

}  // namespace harmodt::eval
