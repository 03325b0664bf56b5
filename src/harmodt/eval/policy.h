// A stateful policy on the LibTorch model: one task of a run (trained, or unseen with the voted
// mask or, with unseen_mask "prompt", the prompt-chosen trained task's mask or id: prompt_choice.h), `batch`
// episodes stepping together, acting exactly as the evaluator does (evaluator.h: the prompt K/V once per
// episode batch, the last K steps as context, the RTG starting at target / scale and falling by reward /
// scale). What the Python `harmodt.Policy` and the export's agreement check and benchmark use; infer::Policy
// (infer/policy.h) is its LibTorch-free counterpart.
#pragma once
#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/eval/conditioning.h"
#include "harmodt/model/prompt_dt.h"
#include "harmodt/run/snapshot.h"

namespace harmodt::eval {

class Policy {
 public:
  // `v` (and what it points at) must outlive the policy. Prompts and unseen tasks' statistics come
  // from `prompt_data`. UsageError for a task the run neither trained nor has as a test task, and for
  // an unseen_mask other than voted or prompt.
  Policy(const run::Snapshot& v, const data::Dataset& prompt_data, const std::string& task, int batch = 1,
         const std::string& unseen_mask = "voted");

  // Starts new episodes for `batch` rows (0 keeps the current count).
  void Reset(int batch = 0);
  // obs [batch, obs_dim] raw; reward [batch] of each row's previous action (ignored on the first
  // call after Reset; null = 0); action [batch, act_dim] out.
  void Act(const float* obs, const double* reward, float* action);

  int batch() const { return B_; }
  int obs_dim() const { return S_; }
  int act_dim() const { return A_; }
  int steps() const { return t_; }
  void set_target_return(double target) { target_ = target; }
  const TaskConditioning& conditioning() const { return c_; }

 private:
  run::Snapshot v_;
  TaskConditioning c_;
  std::vector<torch::Tensor> body_;  // theta * M (empty: theta)
  model::TensorBatch prompt_;        // [B, P, .]
  model::KVCache cache_;
  int B_ = 0, S_ = 0, A_ = 0, K_ = 0, P_ = 0, t_ = 0, L_ = 0;
  double target_ = 0;
  std::vector<float> s_, a_, r_;  // the window [B, K, S] [B, K, A] [B, K]
  std::vector<int64_t> tau_;      // [K]
};

}  // namespace harmodt::eval
