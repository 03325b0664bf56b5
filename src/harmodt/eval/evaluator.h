// Online evaluation of a trained run (method-facts "Evaluation protocol"): per task, episodes from
// seeded goals, RTG starting at target/scale and decreasing by r/scale, the last K steps as
// context, the task's held-out best-return prompt episode, success at any step (manipulation) or
// the episode return (locomotion). Unseen tasks use the voted mask (paper eq. 14), or with
// eval.unseen_mask = prompt the trained task's mask (or MTDT id) chosen from their prompt episode
// (prompt_choice.h).
//
// Batched: the episodes of several tasks step together through one envs::VectorEnv; per step there
// is one batched forward per mask group (one group per task for masked methods, one shared group
// for all voted-mask tasks, a single group for unmasked methods), each reusing the prompt K/V
// computed once per episode (PromptDTImpl::EncodePrompt, model/prompt_dt.h).
//
// Two engines run that forward: `libtorch` (PromptDTImpl::ActLast, the reference) and `packed`
// (infer::Policy, infer/policy.h: the weights of each mask group packed once per evaluation through
// the exporter's ExportModel, each task's prompt keys and values through its ExportTask). `auto`
// picks packed where harmodt_infer's AVX-512 kernel runs (infer::AutoGemmKernel) and the prompt is
// cached; the two agree within 1e-5 in the actions.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/run/snapshot.h"

namespace harmodt::dist {
class Group;
}

namespace harmodt::eval {

struct EvalOptions {
  std::string split = "train";
  int episodes = 10;
  int max_steps = 0;
  int wave_tasks = 10;
  bool prompt_cache = true;
  bool batched = true;
  bool pad_context = false;
  std::string engine = "auto";
  std::string unseen_mask = "voted";
  // The `eval` config group (--config FILE, --set eval.KEY=VALUE); the fields below are not in it.
  template <class V>
  void Visit(V& v) {
    v("split", split, "train (trained tasks), test (unseen tasks, voted mask) or all");
    v("episodes", episodes, "episodes per task and seed");
    v("max_steps", max_steps, "steps per episode (0 = the family's horizon)");
    v("wave_tasks", wave_tasks, "tasks whose episodes step together");
    v("prompt_cache", prompt_cache, "prompt K/V once per episode (false: full forward every step)");
    v("batched", batched, "false: one episode at a time (the reference's way)");
    v("pad_context", pad_context, "plain path only: always K steps, left-padded (reference style)");
    v("engine", engine,
      "the forward: packed (harmodt_infer's kernels), libtorch (the reference) or auto (packed where the "
      "CPU has AVX-512)");
    v("unseen_mask", unseen_mask,
      "unseen tasks: voted (eq. 14's voted mask; MTDT/MTBC: the nearest trained task by the goal) or prompt "
      "(the trained task whose mask or id best predicts the task's prompt episode)");
  }

  std::vector<uint64_t> seeds = {0};  // evaluation seeds (goals and initial states derive from them)
  int threads = 1;                    // env stepping threads (torch threads are set by the caller)
  bool record_actions = false;        // keep every action of every episode (tests)
  bool progress = false;              // a progress bar on stderr (the CLI's; not during training)
  double target_return = 0;           // used when override_target is set (else the run's)
  bool override_target = false;
  // Several ranks (docs/distributed.md): each steps its consecutive share of the episodes, and the
  // results are gathered on every rank (record_actions is not gathered). Null: this process alone.
  dist::Group* group = nullptr;
  void Validate() const;
  // "packed" or "libtorch": what `engine` means with these options on this CPU.
  std::string ResolvedEngine() const;
};

// Evaluation settings from a JSON file (`--config`: {"eval": {...}, "masks": {"unseen_threshold": x}})
// and from `--set eval.KEY=VALUE` / `--set masks.unseen_threshold=VALUE`. masks.unseen_threshold
// (eq. 14) is the only run setting that evaluation may change; any other key is a UsageError
// naming it.
void ApplyEvalFile(const std::string& path, const std::string& flag, EvalOptions& opt,
                   masks::MaskConfig& masks);
void ApplyEvalOverrides(const std::vector<std::string>& sets, EvalOptions& opt, masks::MaskConfig& masks);

struct EpisodeResult {
  int task = 0;           // index into EvalResult::tasks
  uint64_t seed = 0;      // evaluation seed
  int episode = 0;        // index within (task, seed)
  uint64_t env_seed = 0;  // derived seed given to Env::Reset
  double ret = 0;
  bool success = false;  // success at any step
  int length = 0;
  std::vector<float> actions;  // [length, A] when record_actions
};

struct TaskResult {
  std::string name;
  int family_index = 0;
  std::string split;         // "train" (a trained task) or "test" (unseen)
  std::string conditioning;  // "own-mask", "voted-mask", "prompt-mask", "prompt-id" or "dense"
  int task_id = -1;          // MTDT id used (unseen tasks: nearest or prompt-chosen trained task), else -1
  int chosen = -1;           // prompt-chosen trained task (index into the run's tasks), else -1
  std::string chosen_name;   // its name
  std::vector<double> prompt_losses;  // each trained task's action loss on the prompt episode
  double metric = 0;                  // success rate or mean return, over all episodes
  double success_rate = 0, return_mean = 0, return_std = 0;
  std::vector<double> per_seed;  // metric per evaluation seed
  int episodes = 0;
};

struct EvalResult {
  std::string family, method, metric;  // metric: "success" or "return"
  std::string quality;                 // dataset quality of the prompt data ("near-optimal", ...)
  std::string split;
  int64_t step = 0;
  int episodes_per_seed = 0;
  std::vector<uint64_t> seeds;
  std::vector<TaskResult> tasks;
  std::vector<EpisodeResult> episodes;
  double voted_density = -1;    // density of the eq. 14 mask when used
  double voted_threshold = -1;  // its vote threshold (masks.unseen_threshold) when used
  double wall_s = 0;
  int64_t policy_steps = 0;  // actions computed for live episodes
  int64_t forwards = 0;      // batched forward calls
  std::string engine;        // the forward's engine: "packed" or "libtorch"
  // Mean over tasks of `split` ("train", "test" or "all") and its std over seeds; NaN if none.
  double SuiteMean(const std::string& split) const;
  double SuiteStd(const std::string& split) const;
};

// Evaluates `v` on the tasks of opt.split. Prompts (and unseen tasks' state statistics) come from
// `prompt_data`, matched by task name. Deterministic for fixed seeds, any batching or threads.
EvalResult Evaluate(const run::Snapshot& v, const data::Dataset& prompt_data, const EvalOptions& opt);

}  // namespace harmodt::eval
