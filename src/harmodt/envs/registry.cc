// The family registry (name -> Family) and the default allocation-free Env methods.
// Built-in families register lazily on first use (see builtin.h for why not static initialisers).
#include <algorithm>
#include <cstring>
#include <mutex>

#include "harmodt/core/error.h"
#include "harmodt/envs/builtin.h"
#include "harmodt/envs/env.h"

namespace harmodt::envs {
namespace {

std::vector<Family>& Storage() {
  static std::vector<Family> families;
  return families;
}

// Registers the built-in families once, before the first lookup.
void EnsureBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    RegisterLocomotionFamilies();
    RegisterManipulationFamilies();
  });
}

}  // namespace

void Env::ResetInto(uint64_t seed, float* obs) {
  std::vector<float> o = Reset(seed);
  std::copy(o.begin(), o.end(), obs);
}

void Env::StepInto(const float* action, float* obs, StepResult* out) {
  std::vector<float> a(action, action + ActionSpace().dim);
  StepResult r = Step(a);
  std::copy(r.obs.begin(), r.obs.end(), obs);
  r.obs.clear();
  *out = std::move(r);
}

int Family::TaskIndex(const std::string& task_name) const {
  for (size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i].name == task_name) return static_cast<int>(i);
  }
  std::string names;
  for (const auto& t : tasks) names += (names.empty() ? "" : ", ") + t.name;
  core::FailUsage("family '{}' has no task '{}' (its {} tasks: {})", name, task_name, tasks.size(), names);
}

void RegisterFamily(Family family) {
  auto& all = Storage();
  for (const Family& f : all) {
    if (f.name == family.name) throw std::logic_error("family registered twice: " + family.name);
  }
  all.push_back(std::move(family));
}

const std::vector<Family>& Families() {
  EnsureBuiltins();
  return Storage();
}

const Family* TryFindFamily(const std::string& name) {
  for (const Family& f : Families()) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

std::string FamilyNames() {
  std::string known, one_task;  // one-task families ("mt50/reach") are named once, by their form
  for (const Family& f : Families()) {
    const size_t slash = f.name.find('/');
    if (slash == std::string::npos)
      known += (known.empty() ? "" : ", ") + f.name;
    else if (one_task.empty())
      one_task = f.name.substr(0, slash) + "/TASK";
  }
  return one_task.empty() ? known : known + "; one task alone: " + one_task;
}

const Family* InferFamily(const std::vector<std::string>& task_names, int obs_dim, int act_dim) {
  const Family* best = nullptr;
  for (const Family& f : Families()) {
    if (f.obs_dim != obs_dim || f.act_dim != act_dim || task_names.empty()) continue;
    const bool all = std::all_of(task_names.begin(), task_names.end(), [&](const std::string& n) {
      return std::any_of(f.tasks.begin(), f.tasks.end(), [&](const TaskSpec& t) { return t.name == n; });
    });
    if (all && (best == nullptr || f.tasks.size() < best->tasks.size())) best = &f;
  }
  return best;
}

const Family& FindFamily(const std::string& name) {
  const Family* f = TryFindFamily(name);
  if (f != nullptr) return *f;
  const size_t slash = name.find('/');
  if (const Family* base = slash == std::string::npos ? nullptr : TryFindFamily(name.substr(0, slash)))
    base->TaskIndex(name.substr(slash + 1));  // UsageError listing that family's tasks
  core::FailUsage("unknown environment family '{}' (known: {})", name, FamilyNames());
}

}  // namespace harmodt::envs
