// Soft Actor-Critic (Haarnoja et al. 2018, "SAC v2"): tanh-Gaussian actor, twin Q critics with
// Polyak-averaged targets, and automatic entropy temperature. The behaviour learner of the
// locomotion collectors (collector.h); one Sac per task (see docs/collect.md for why).
//
// Legend: B = batch, N = number of environments, S = obs_dim, A = act_dim, H = hidden width,
// E = 2 (the twin critics, stored as one batched ensemble so both run in one matmul).
#pragma once
#include <torch/torch.h>

#include <cstdint>
#include <string>

#include "harmodt/collect/replay_buffer.h"
#include "harmodt/core/error.h"

namespace harmodt::collect {

struct SacConfig {
  int hidden = 128;               // width of every hidden layer (actor and critics); paper: 256
  int layers = 2;                 // hidden layers per network
  double gamma = 0.99;            // discount
  double tau = 0.005;             // Polyak rate of the target critics
  double actor_lr = 3e-4;         // Adam learning rate of the actor
  double critic_lr = 3e-4;        // Adam learning rate of the critics
  double alpha_lr = 3e-4;         // Adam learning rate of log(alpha)
  double init_alpha = 0.1;        // initial entropy temperature (0.1: short runs, docs/collect.md)
  double target_entropy = 0.0;    // entropy target; 0 means -act_dim (the usual heuristic)
  int batch_size = 128;           // minibatch per gradient update; paper: 256
  int64_t random_steps = 2000;    // env steps (per task) with uniform random actions first
  int64_t update_after = 1000;    // env steps before the first gradient update
  double updates_per_step = 1.0;  // gradient updates per env step (fractions accumulate)

  template <class V>
  void Visit(V& v) {
    v("hidden", hidden, "width of every hidden layer (actor and critics)");
    v("layers", layers, "hidden layers per network");
    v("gamma", gamma, "discount");
    v("tau", tau, "Polyak rate of the target critics");
    v("actor_lr", actor_lr, "Adam learning rate of the actor");
    v("critic_lr", critic_lr, "Adam learning rate of the critics");
    v("alpha_lr", alpha_lr, "Adam learning rate of log(alpha)");
    v("init_alpha", init_alpha, "initial entropy temperature");
    v("target_entropy", target_entropy, "entropy target; 0 means -act_dim");
    v("batch_size", batch_size, "minibatch per gradient update");
    v("random_steps", random_steps, "env steps with uniform random actions first");
    v("update_after", update_after, "env steps before the first gradient update");
    v("updates_per_step", updates_per_step, "gradient updates per env step");
  }
  // Throws UsageError naming the bad key ("sac.<key>").
  void Validate() const;
};

// Diagnostics of one gradient update.
struct SacStats {
  double q_loss = 0, actor_loss = 0, alpha_loss = 0, alpha = 0, entropy = 0, q_mean = 0;
};

// Tanh-Gaussian policy: MLP trunk -> (mean, log_std), a = tanh(mean + std * eps).
class GaussianActorImpl : public torch::nn::Module {
 public:
  GaussianActorImpl(int obs_dim, int act_dim, int hidden, int layers);
  // Returns (mean [B, A], log_std [B, A]) of the pre-tanh Gaussian.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& obs);  // obs [B, S]

 private:
  torch::nn::Sequential trunk_{nullptr};
  torch::nn::Linear mean_{nullptr}, log_std_{nullptr};
};
TORCH_MODULE(GaussianActor);

// Two Q networks as one ensemble: weights [E, in, out], so one baddbmm evaluates both.
class TwinCriticImpl : public torch::nn::Module {
 public:
  TwinCriticImpl(int obs_dim, int act_dim, int hidden, int layers);
  // Returns Q [E, B, 1]. With `frozen` the weights are detached (the actor's loss must not
  // produce critic gradients).
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& act, bool frozen = false);

 private:
  std::vector<torch::Tensor> weights_, biases_;  // [E, in, out], [E, 1, out] per layer
};
TORCH_MODULE(TwinCritic);

class Sac {
 public:
  Sac(int obs_dim, int act_dim, const SacConfig& config, torch::Device device, uint64_t seed);

  // Actions in [-1, 1] for a batch of observations obs [N, S] (host or device). Stochastic
  // samples while training; the tanh of the mean when `deterministic`. Returns [N, A] on the CPU.
  torch::Tensor Act(const torch::Tensor& obs, bool deterministic);

  // One gradient step of critics, actor and temperature, then the Polyak target update.
  SacStats Update(const TransitionBatch& batch);

  double Alpha() const;
  int64_t Updates() const { return updates_; }

  // Saves / loads networks, optimisers, temperature, update count and RNG state.
  void Save(torch::serialize::OutputArchive& ar) const;
  void Load(torch::serialize::InputArchive& ar);

 private:
  // Samples a = tanh(u), u ~ N(mean, std); returns (a [B, A], log pi(a|s) [B, 1]).
  std::pair<torch::Tensor, torch::Tensor> SampleAction(const torch::Tensor& obs);
  torch::Tensor Noise(int64_t rows);  // [rows, A] standard normal from the Sac's own generator
  void PolyakUpdate();

  int obs_dim_, act_dim_;
  SacConfig config_;
  torch::Device device_;
  double target_entropy_;
  at::Generator gen_;
  GaussianActor actor_{nullptr};
  TwinCritic critic_{nullptr}, critic_target_{nullptr};
  torch::Tensor log_alpha_;  // [1]
  std::unique_ptr<torch::optim::Adam> actor_opt_, critic_opt_, alpha_opt_;
  int64_t updates_ = 0;
};

}  // namespace harmodt::collect
