// The environment API (Gymnasium conventions in C++) and the family registry.
//
// Layers (EnvPool style): a Family is the spec (tasks, splits, dims, evaluation constants); an
// Env is one simulator instance; envs::VectorEnv (vector_env.h) batches many Envs over a thread
// pool. All spaces are flat boxes of floats. Same task + same seed => same trajectory, bit for bit.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace harmodt::envs {

// A flat box space: `low.size() == high.size() == dim`.
struct Box {
  int dim = 0;
  std::vector<float> low, high;
};

// Per-step extra information. `terms` exposes reward terms and task-specific values by name
// (e.g. "forward_vel", "ctrl_cost", "obj_to_target").
struct StepInfo {
  bool success = false;  // task solved at this step (manipulation); false where undefined
  std::string warning;   // non-empty when the episode ended abnormally (NaN action, divergence)
  std::map<std::string, double> terms;
};

struct StepResult {
  std::vector<float> obs;  // [obs_dim]
  double reward = 0.0;
  bool terminated = false;  // the MDP ended (e.g. ant fell)
  bool truncated = false;   // time limit reached
  StepInfo info;
};

// One task of a family: its name and parameters (goal velocity, direction, ...).
struct TaskSpec {
  std::string name;
  std::map<std::string, double> params;
};

class Env {
 public:
  virtual ~Env() = default;
  virtual const Box& ObservationSpace() const = 0;
  virtual const Box& ActionSpace() const = 0;
  virtual int MaxEpisodeSteps() const = 0;
  // Sets the task for the next Reset (index into the family's task list).
  virtual void SetTask(int task) = 0;
  virtual int Task() const = 0;
  // Starts an episode; all randomness of the episode (initial state, random goal) derives from seed.
  virtual std::vector<float> Reset(uint64_t seed) = 0;
  // Advances one control step. Actions outside the box are clipped; NaN/Inf actions or a diverging
  // simulation end the episode (terminated = true) with info.warning set, never a crash.
  virtual StepResult Step(const std::vector<float>& action) = 0;

  // Allocation-free variants for batched runners (envs::VectorEnv): `action` is [act_dim], `obs`
  // is [obs_dim]; StepInto fills reward/terminated/truncated/info of `out` and leaves out->obs
  // untouched. `out` is reused across steps, so keys in info.terms stay allocated. The defaults
  // wrap Reset/Step; MuJoCo envs override them.
  virtual void ResetInto(uint64_t seed, float* obs);
  virtual void StepInto(const float* action, float* obs, StepResult* out);
};

// A policy over observations that needs no learning: scripted experts (manipulation), a
// hand-tuned gait (locomotion), random or zero actions. Reset is called at every episode start.
class Policy {
 public:
  virtual ~Policy() = default;
  virtual void Reset(uint64_t seed) {}
  virtual std::vector<float> Act(const std::vector<float>& obs) = 0;
};

// Constants the offline pipeline needs for a family (method-facts "Data conventions").
struct EvalConstants {
  int horizon = 200;
  double target_return = 0.0;  // RTG at t = 0 before scaling
  double return_scale = 1.0;   // RTG and rewards are divided by this
  bool has_success = false;    // metric is success rate (manipulation) rather than return
};

// A family of tasks sharing one embodiment: "cheetah-vel", "ant-dir", "mt10", ...
struct Family {
  std::string name;
  std::string description;
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<TaskSpec> tasks;
  std::vector<int> train_tasks;  // indices into `tasks`
  std::vector<int> test_tasks;   // unseen tasks (may overlap train_tasks, e.g. cheetah-dir)
  EvalConstants eval;
  // Makes a new Env set to `task`.
  std::function<std::unique_ptr<Env>(int task)> make;
  // Scripted expert (or hand-tuned) policy for `task`; empty when the family has none.
  std::function<std::unique_ptr<Policy>(int task)> expert;
  // Distance between the goals of tasks `a` and `b` (indices into `tasks`): |velocity difference|,
  // the angle between two directions. The report asks with it whether the task masks of close
  // tasks overlap more. Empty when the tasks have no goal geometry (manipulation).
  std::function<double(int a, int b)> task_distance;

  // Index of the task named `name`; throws UsageError naming the family when absent.
  int TaskIndex(const std::string& name) const;
};

// Registers a family (called from each family's registration function at start-up).
void RegisterFamily(Family family);
// All registered families, in registration order.
const std::vector<Family>& Families();
// The family named `name`; UsageError listing the families when absent (and the tasks of the family
// when `name` is "family/task" with an unknown task).
const Family& FindFamily(const std::string& name);
// The family called `name`, or null.
const Family* TryFindFamily(const std::string& name);
// "cheetah-dir, cheetah-vel, ..., mt50; one task alone: mt50/TASK" (for messages).
std::string FamilyNames();
// The family a dataset's tasks belong to: among the families with these obs and action dims that
// have a task of every name, the one with the fewest tasks (registration order breaks ties), so
// MT10's task names give mt10, not mt50, and one MT50 task gives mt50/<task>. Null when none has.
const Family* InferFamily(const std::vector<std::string>& task_names, int obs_dim, int act_dim);

}  // namespace harmodt::envs
