// Offline dataset collectors. Locomotion: one Soft Actor-Critic per task, whose replay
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

// Noise curriculum of the scripted collector, one of two shapes (`shape`):
//   learning_curve (default): the run is a learning curve. Competence c(x) = 1 / (1 + exp(-k (x -
//     x0))) at x = e / (E - 1) rises like a SAC success curve (k = steepness, x0 = midpoint: about
//     half the episodes are competent a third of the way in). Episode e is competent with
//     probability c: the expert with Gaussian noise of std competent_noise * (1 - c); otherwise it
//     explores at noise scale s ~ U(1 - c, 1): random actions with probability random_prob * s,
//     else expert + N(0, (action_noise * s)^2). Returns span random to expert in both halves.
//   anneal (the earlier default, kept for comparison): s = max(0, 1 - e / (anneal_end * (E - 1))) for every
//     episode, so the first half is mostly noise and the last 20% clean expert.
// Every step takes a uniform random action with probability p_random, else the expert's action
// plus N(0, sigma^2) (in units of the box half-width), clipped to the box.
struct CurriculumConfig {
  std::string shape = "learning_curve";  // learning_curve | anneal
  double action_noise = 1.0;             // Gaussian action-noise std at noise scale 1
  double random_prob = 1.0;              // probability of a uniform random action at noise scale 1
  double anneal_end = 0.8;               // anneal: fraction of the episodes by which the noise is zero
  double midpoint = 1.0 / 3.0;           // learning_curve: x0, where competence crosses 1/2
  double steepness = 12;                 // learning_curve: k, slope of the logistic (per run)
  double competent_noise = 0.2;          // learning_curve: noise std of a competent episode at c = 0

  template <class V>
  void Visit(V& v) {
    v("shape", shape, "learning_curve (competence rises like a SAC success curve) or anneal");
    v("action_noise", action_noise, "Gaussian action-noise std at noise scale 1");
    v("random_prob", random_prob, "probability of a uniform random action at noise scale 1");
    v("anneal_end", anneal_end, "anneal: fraction of the episodes by which the noise reaches zero");
    v("midpoint", midpoint, "learning_curve: fraction of the run where competence crosses 1/2");
    v("steepness", steepness, "learning_curve: slope k of the logistic competence curve");
    v("competent_noise", competent_noise, "learning_curve: noise std of a competent episode (times 1 - c)");
  }
  void Validate() const;
  double Scale(int64_t episode, int64_t episodes) const;       // anneal: s in [0, 1]
  double Competence(int64_t episode, int64_t episodes) const;  // learning_curve: c in (0, 1)
  // The step noise of episode `episode` of `episodes`; u_competent and u_scale are the episode's
  // two uniform draws in [0, 1) (unused by anneal).
  struct StepNoise {
    double p_random = 0, sigma = 0;
    bool competent = false;
  };
  StepNoise Noise(int64_t episode, int64_t episodes, double u_competent, double u_scale) const;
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
  // SAC learning curve (jsonl, one line per training episode); "" = none. Without parts_dir the lines
  // are appended as they come (a task run again replaces its own lines). With parts_dir each task's
  // lines go to parts_dir/<task>.curve.jsonl, and a collection of the whole task list writes
  // log_path from them at the end, in task order (atomically).
  std::string log_path;
  bool progress = true;  // progress bar with ETA per task on stderr
  // Per-task checkpoints: each finished task is written (atomically) to parts_dir/<task>.*; with
  // `resume`, a task whose part exists and was made with the same settings is loaded, not rerun.
  std::string parts_dir;
  bool resume = false;
  // One shard of the task list: this process collects the tasks at positions p with
  // p % shards == shard into parts_dir, and nothing else (no curve file). Each task's data do not
  // depend on the others, so the shards' parts are the parts one process would have written; a
  // `resume` collection of the whole list then loads them all and writes the outputs.
  int shard = 0, shards = 1;
  SacConfig sac;
  CurriculumConfig curriculum;

  void Validate() const;
  // Applies `sac.KEY=VALUE` / `curriculum.KEY=VALUE` (--set); UsageError naming an unknown key.
  void ApplyOverrides(const std::vector<std::string>& sets);
  // expert_episodes < 0 means "as many as the run": episodes_per_task, else the run's env steps
  // over the family's horizon, when `want_expert`; 0 when no expert data is wanted.
  void ResolveExpertEpisodes(const envs::Family& family, CollectorKind kind, bool want_expert);
  // Run length in env steps when neither length is given: see docs/collect.md.
  static int64_t DefaultTransitions(const envs::Family& family, CollectorKind kind);
};

// The output of quality `q` for `pattern`: "FILE-{quality}.h5" names one file per quality; a plain
// name is allowed for a single quality (`n_qualities` == 1), else a UsageError naming --out.
std::string OutputPath(const std::string& pattern, Quality q, size_t n_qualities);

// Return and success of a slice of episodes.
struct SliceStats {
  int64_t episodes = 0, transitions = 0;
  double mean_return = 0, success_rate = 0;
  double min_return = 0, max_return = 0;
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

// Progress of one task: the units done so far (episodes for the scripted collector, env steps for
// SAC; TaskUnits gives a task's total) and the latest metrics.
using TaskProgress = std::function<void(int64_t done, const std::string& metrics)>;
int64_t TaskUnits(const envs::Family& family, CollectorKind kind, const CollectConfig& cfg);

// Collects task `task` of `family` (one SAC per task, or the scripted curriculum). `progress` sees
// its progress; when empty and cfg.progress is set, the task draws its own bar.
TaskCollection CollectTask(const envs::Family& family, int task, CollectorKind kind, const CollectConfig& cfg,
                           const TaskProgress& progress = {});

// Collects every task of cfg.tasks (all when empty) in order; `on_task` sees each as it finishes.
// With cfg.progress, one bar for the whole job (all tasks' units), so its ETA is the job's.
std::vector<TaskCollection> CollectFamily(const envs::Family& family, CollectorKind kind,
                                          const CollectConfig& cfg,
                                          const std::function<void(const TaskCollection&)>& on_task = {});

// FILE.h5.report.json: the resolved settings of the collection and every task's report.
nlohmann::json CollectionReport(const envs::Family& family, CollectorKind kind, const CollectConfig& cfg,
                                const std::vector<TaskCollection>& tasks);

// The dataset of quality `q`: near-optimal = whole run, sub-optimal = first half of its
// episodes, expert = the expert episodes; prompts are the expert prompts in every case.
data::Dataset AssembleDataset(const envs::Family& family, const std::vector<TaskCollection>& tasks, Quality q,
                              CollectorKind kind, uint64_t seed);

}  // namespace harmodt::collect
