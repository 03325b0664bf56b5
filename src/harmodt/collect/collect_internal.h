// Pieces shared by the SAC and scripted collectors: episode recording, seed streams, counter-based
// noise, running expert rollouts. Internal to src/harmodt/collect.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "harmodt/collect/collector.h"
#include "harmodt/core/rng.h"

namespace harmodt::collect::internal {

// Seed streams inside one task (DeriveSeed(task_seed, stream, index)).
enum Stream : uint64_t { kRunEpisode = 1, kExpertEpisode = 2, kPromptEpisode = 3, kLearner = 4, kNoise = 5 };

inline uint64_t TaskSeed(uint64_t seed, int task) { return core::DeriveSeed(seed, core::kTagCollect, task); }

// Counter-based noise: draw k of a stream, independent of call order elsewhere.
class CounterRng {
 public:
  explicit CounterRng(uint64_t seed) : seed_(seed) {}
  float Uniform() { return core::HashToUnit(core::Mix64(seed_ ^ core::Mix64(count_++))); }  // [0, 1)
  float Normal();                                                                           // Box-Muller
  uint64_t count() const { return count_; }

 private:
  uint64_t seed_;
  uint64_t count_ = 0;
};

// Appends steps to an Episode.
class EpisodeBuilder {
 public:
  EpisodeBuilder() = default;
  void Add(const std::vector<float>& obs, const std::vector<float>& action, const envs::StepResult& r);
  // Same from raw rows: obs [S], action [A] (batched runners).
  void Add(const float* obs, int obs_dim, const float* action, int act_dim, double reward, bool terminated,
           bool truncated, const envs::StepInfo& info);
  bool Empty() const { return ep_.length == 0; }
  int Length() const { return ep_.length; }
  data::Episode Take();  // returns the episode and starts a new one
  // Running sums of info.terms over the episode's steps.
  const std::map<std::string, double>& TermSums() const { return term_sums_; }

 private:
  data::Episode ep_;
  std::map<std::string, double> term_sums_;
};

// Maps a policy action in [-1, 1]^A onto the env's box.
std::vector<float> ScaleToBox(const float* a, const envs::Box& box);
// Maps an env action in the box to [-1, 1]^A (inverse of ScaleToBox, clipped).
std::vector<float> ScaleFromBox(const std::vector<float>& a, const envs::Box& box);

// Runs `episodes` episodes of `policy(obs) -> env action` on `env` with episode seeds
// DeriveSeed(task_seed, stream, i); returns them and accumulates mean step terms into `terms`
// (averaged over all steps) when non-null.
using ActFn = std::function<std::vector<float>(const std::vector<float>& obs)>;
std::vector<data::Episode> Rollouts(envs::Env& env, const ActFn& act, int64_t episodes, uint64_t task_seed,
                                    uint64_t stream, std::map<std::string, double>* terms,
                                    const std::function<void(uint64_t seed)>& on_reset = {});

// One task's collection; `progress` (may be empty) sees the units done (TaskUnits).
TaskCollection CollectSacTask(const envs::Family& family, int task, const CollectConfig& cfg,
                              const TaskProgress& progress);
TaskCollection CollectScriptedTask(const envs::Family& family, int task, const CollectConfig& cfg,
                                   const TaskProgress& progress);

// Run length of a task in env steps and in episodes (exactly one is > 0).
struct RunLength {
  int64_t steps = 0, episodes = 0;
};
// The settings a task's data depend on (not threads, progress, logging or the task list).
nlohmann::json Fingerprint(const envs::Family& family, CollectorKind kind, const CollectConfig& cfg);
// Writes dir/<task>.run.h5 (episodes + prompts), dir/<task>.expert.h5 (if any) and
// dir/<task>.json (report + fingerprint, written last, so its presence marks a complete part).
void SavePart(const std::string& dir, const envs::Family& family, const TaskCollection& c,
              const nlohmann::json& fingerprint);
// Loads the part of `task` if it is complete and has `fingerprint`; false otherwise.
bool LoadPart(const std::string& dir, const envs::Family& family, int task, const nlohmann::json& fingerprint,
              TaskCollection* out);

// dir/<task>.curve.jsonl: where a task's SAC learning curve goes while a collection with parts runs.
std::string PartCurvePath(const std::string& dir, const std::string& task);
// Writes `path` (atomically) from the curves of `tasks` (family indices) in dir, in that order. A
// task without a curve there (a part from before per-task curves) keeps its lines from the
// existing file at `path`, if any.
void WriteCurve(const std::string& dir, const envs::Family& family, const std::vector<int>& tasks,
                const std::string& path);

RunLength ResolveRunLength(const envs::Family& family, CollectorKind kind, const CollectConfig& cfg);
// Episodes of a scripted run: as given, or enough `horizon`-step episodes for its steps.
int64_t ScriptedEpisodes(const RunLength& len, int horizon);

}  // namespace harmodt::collect::internal
