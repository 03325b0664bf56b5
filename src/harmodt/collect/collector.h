// Offline dataset collectors (issue 5). Locomotion: one Soft Actor-Critic per task, whose replay
// (random -> converged) is the near-optimal data, its first half the sub-optimal data and the
// final policy's rollouts the expert data. Manipulation: the scripted experts with a noise
// curriculum annealed to zero across a task's episodes. Prompts (TaskData::prompts) are always
// clean expert episodes with their own seeds. Each task is collected independently from
// DeriveSeed(seed, task index), so a subset of tasks yields exactly the same data per task.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harmodt/collect/sac.h"
#include "harmodt/data/dataset.h"
#include "harmodt/envs/env.h"

namespace harmodt::collect {

enum class Quality { kNearOptimal, kSubOptimal, kExpert };
// Parses "near-optimal", "sub-optimal" or "expert"; UsageError naming `flag` otherwise.
Quality ParseQuality(const std::string& text, const std::string& flag = "--quality");
std::string QualityName(Quality q);

// Behaviour learner / generator of a family's data.
enum class CollectorKind { kSac, kScripted };
// "sac" or "scripted"; "auto" picks scripted for families with a success metric (manipulation).
CollectorKind ResolveCollector(const std::string& text, const envs::Family& family,
                               const std::string& flag = "--collector");
std::string CollectorName(CollectorKind k);  // "sac" / "scripted-expert" (Dataset::collector)

// Noise curriculum of the scripted collector: at episode e of E the noise scale is
// s = max(0, 1 - e / (anneal_end * (E - 1))); each step takes a uniform random action with
// probability random_prob * s, else expert + N(0, (action_noise * s)^2), clipped to the box.
struct CurriculumConfig {
  double action_noise = 1.0;  // Gaussian action-noise std at the first episode
  double random_prob = 1.0;   // probability of a uniform random action at the first episode
  double anneal_end = 0.8;    // fraction of the episodes by which the noise reaches zero

  template <class V>
  void Visit(V& v) {
    v("action_noise", action_noise, "Gaussian action-noise std at the first episode");
    v("random_prob", random_prob, "probability of a uniform random action at the first episode");
    v("anneal_end", anneal_end, "fraction of the episodes by which the noise reaches zero");
  }
  void Validate() const;
  double Scale(int64_t episode, int64_t episodes) const;  // s in [0, 1]
};

struct CollectConfig {
  std::vector<std::string> tasks;    // task names; empty = every task of the family
  int64_t episodes_per_task = 0;     // run length in episodes (wins over transitions)
  int64_t transitions_per_task = 0;  // run length in env steps; both 0 = DefaultTransitions()
  int64_t expert_episodes = 0;       // final-policy / clean-expert episodes to roll out (quality expert)
  int prompt_episodes = 5;           // held-out expert episodes per task (TaskData::prompts)
  int num_envs = 4;                  // SAC: environments stepped together (one batched actor call)
  uint64_t seed = 0;                 // run seed; task i uses DeriveSeed(seed, kTagCollect, i)
  int threads = 1;                   // LibTorch / OpenMP threads
  std::string device = "cpu";        // SAC learner device: cpu, cuda, cuda:N
  std::string log_path;              // learning curve (jsonl, one line per episode); "" = none
  bool progress = true;              // progress bar with ETA per task on stderr
  // Per-task checkpoints: each finished task is written (atomically) to parts_dir/<task>.*; with
  // `resume`, a task whose part exists and was made with the same settings is loaded, not rerun.
  std::string parts_dir;
  bool resume = false;
  SacConfig sac;
  CurriculumConfig curriculum;

  void Validate() const;
  // Run length in env steps when neither length is given: see docs/collect.md.
  static int64_t DefaultTransitions(const envs::Family& family, CollectorKind kind);
};

// Return and success of a slice of episodes.
struct SliceStats {
  int64_t episodes = 0, transitions = 0;
  double mean_return = 0, success_rate = 0;
};
SliceStats ComputeSliceStats(const std::vector<data::Episode>& eps, size_t begin, size_t end);

struct TaskReport {
  std::string task;
  SliceStats first_half, second_half;         // of the run (sub-optimal = first half)
  SliceStats final_policy;                    // expert / prompt rollouts of the final policy
  std::map<std::string, double> final_terms;  // mean info.terms over the final rollouts
  int64_t env_steps = 0;                      // env steps of the run (training)
  int64_t updates = 0;                        // SAC gradient updates
  double seconds = 0;                         // wall time of the task
};

nlohmann::json ToJson(const TaskReport& r);
TaskReport TaskReportFromJson(const nlohmann::json& j);

// Everything collected for one task; AssembleDataset picks what a quality needs.
struct TaskCollection {
  data::TaskData run;                 // name, params, episodes = the whole run in order, prompts
  std::vector<data::Episode> expert;  // `expert_episodes` final-policy / clean-expert episodes
  TaskReport report;
};

// Collects task `task` of `family` (one SAC per task, or the scripted curriculum).
TaskCollection CollectTask(const envs::Family& family, int task, CollectorKind kind,
                           const CollectConfig& cfg);

// Collects every task of cfg.tasks (all when empty) in order; `on_task` sees each as it finishes.
std::vector<TaskCollection> CollectFamily(const envs::Family& family, CollectorKind kind,
                                          const CollectConfig& cfg,
                                          const std::function<void(const TaskCollection&)>& on_task = {});

// The dataset of quality `q`: near-optimal = whole run, sub-optimal = first half of its
// episodes, expert = the expert episodes; prompts are the expert prompts in every case.
data::Dataset AssembleDataset(const envs::Family& family, const std::vector<TaskCollection>& tasks, Quality q,
                              CollectorKind kind, uint64_t seed);

}  // namespace harmodt::collect
