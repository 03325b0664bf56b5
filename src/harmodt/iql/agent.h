// MTIQL's networks and its update (docs/mtiql.md): IQL (Kostrikov et al., ICLR 2022) with a task id.
//   inputs: the normalised state s and the task's one-hot e_i, concatenated (the critics also take a);
//   actor:  a Gaussian N(tanh(f(s, e_i)), exp(log_std)^2) with a state-independent log-std clipped to
//           [-5, 2], as IQL's locomotion actor; it acts with its mean;
//   critics: Q1, Q2 and V, MLP trunks with one output head per task (the "multi-head critics" of the
//           paper's MTIQL), the head of the sample's task read out; target copies of Q1 and Q2.
// One Update is IQL's step in the authors' order: V on the expectile loss against the target
// critics' min, the actor on the advantage-weighted log-likelihood with the new V, the Q networks on
// r + gamma (1 - done) V(s'), then the Polyak average of the targets. Adam for each network.
#pragma once
#include <torch/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "harmodt/iql/config.h"
#include "harmodt/iql/transitions.h"
#include "harmodt/model/config.h"
#include "harmodt/model/prompt_dt.h"

namespace harmodt::iql {

// Parameters of the actor, Q1, Q2 and V together (the targets are copies, not counted) at hidden
// width `hidden`.
int64_t AgentParams(int S, int A, int N, int hidden, int hidden_layers);
// The hidden width whose AgentParams is nearest to `target` (ties: the smaller width).
int MatchedHidden(int64_t target, int S, int A, int N, int hidden_layers);
// MTBC's parameter count at model settings `m` (resolved for MTBC: no prompt, a task-ID embedding,
// no return input), counted on the model itself.
int64_t MtbcParams(const model::ModelConfig& m, int S, int A, int N);
// `cfg.hidden`, or when 0 the width matching MTBC's count at `m` (MethodSpec::Apply resolved `m`).
int ResolveHidden(const IqlConfig& cfg, const model::ModelConfig& m, int S, int A, int N);

// The losses and statistics of one Update (means over the batch).
struct UpdateInfo {
  double value_loss = 0, actor_loss = 0, critic_loss = 0;
  double v_mean = 0, q_mean = 0, adv_mean = 0, weight_mean = 0;
};

class Agent {
 public:
  // The networks at width `hidden` (cfg.hidden is not read), initialised from torch's global
  // generator: orthogonal weights (gain sqrt 2, IQL's default_init), zero biases, log-std 0.
  Agent(const IqlConfig& cfg, int S, int A, int N, int hidden);

  // Trainable tensors: actor.*, q1.*, q2.*, value.* (checkpoint order), and the target critics.
  const std::vector<model::NamedParam>& params() const { return params_; }
  const std::vector<model::NamedParam>& targets() const { return targets_; }
  // Adam's first and second moments, one per params() entry.
  std::vector<torch::Tensor>& adam_m() { return m_; }
  std::vector<torch::Tensor>& adam_v() { return v_; }
  int64_t NumParams() const;
  int hidden() const { return hidden_; }

  // The actor's mean action tanh(f(s, e_i)) for normalised states [n, S] and task ids [n] -> [n, A].
  // Reads the weights only (concurrent calls are safe under torch::NoGradGuard).
  torch::Tensor Act(const torch::Tensor& states, const torch::Tensor& task_ids) const;
  // V(s) [n] and min(Q1, Q2)(s, a) [n] of the trained networks (tests, diagnostics).
  torch::Tensor Value(const torch::Tensor& states, const torch::Tensor& task_ids) const;
  torch::Tensor MinQ(const torch::Tensor& states, const torch::Tensor& task_ids,
                     const torch::Tensor& actions) const;

  // One IQL step on `b` at Adam step `t` (1-based; its bias correction) with the actor's learning
  // rate `actor_lr` (the schedule is the caller's). A non-finite loss stops the step before that
  // network's update and is reported in the returned info (the caller stops the run).
  UpdateInfo Update(const TransitionBatch& b, int64_t t, double actor_lr);

 private:
  struct Mlp {
    int first = 0, count = 0;  // its tensors: params_[first, first + count) (or targets_)
  };
  Mlp AddMlp(std::vector<model::NamedParam>& into, const std::string& name, int in, int out);
  torch::Tensor Forward(const std::vector<model::NamedParam>& from, const Mlp& net, torch::Tensor x) const;
  // The task's head of a multi-head critic's outputs [n, N] -> [n].
  static torch::Tensor Head(const torch::Tensor& out, const torch::Tensor& task_ids);
  torch::Tensor StateInput(const torch::Tensor& states, const torch::Tensor& task_ids) const;
  void AdamStep(int first, int count, double lr, int64_t t);

  IqlConfig cfg_;
  int S_, A_, N_, hidden_;
  std::vector<model::NamedParam> params_, targets_;
  Mlp actor_, q1_, q2_, value_, target_q1_, target_q2_;
  int log_std_ = 0;  // index of actor.log_std in params_
  std::vector<torch::Tensor> m_, v_;
};

}  // namespace harmodt::iql
