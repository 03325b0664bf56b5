#include "harmodt/iql/agent.h"

#include <torch/torch.h>

#include <cmath>
#include <cstdlib>

#include "harmodt/core/error.h"
#include "harmodt/iql/losses.h"

namespace harmodt::iql {
namespace {

constexpr double kLogStdMin = -5.0, kLogStdMax = 2.0;        // IQL's locomotion actor
constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEps = 1e-8;  // Adam (optax defaults)

int64_t MlpParams(int in, int out, int hidden, int layers) {
  int64_t n = 0;
  int prev = in;
  for (int l = 0; l < layers; ++l) n += int64_t{prev} * hidden + hidden, prev = hidden;
  return n + int64_t{prev} * out + out;
}

torch::Tensor Wrap(const std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat);  // read only
}

}  // namespace

int64_t AgentParams(int S, int A, int N, int hidden, int layers) {
  const int64_t actor = MlpParams(S + N, A, hidden, layers) + A;  // + the log-std
  const int64_t q = MlpParams(S + N + A, N, hidden, layers);
  const int64_t v = MlpParams(S + N, N, hidden, layers);
  return actor + 2 * q + v;
}

int MatchedHidden(int64_t target, int S, int A, int N, int layers) {
  int best = 1;
  for (int h = 1; h <= 65536; ++h) {
    const int64_t n = AgentParams(S, A, N, h, layers);
    if (std::llabs(n - target) < std::llabs(AgentParams(S, A, N, best, layers) - target)) best = h;
    if (n > target) break;  // the count grows with the width
  }
  return best;
}

int64_t MtbcParams(const model::ModelConfig& m, int S, int A, int N) {
  model::ModelConfig c = m;
  c.prompt_length = 0;
  c.return_conditioning = false;
  return model::PromptDT(c, S, A, N)->NumParams();
}

int ResolveHidden(const IqlConfig& cfg, const model::ModelConfig& m, int S, int A, int N) {
  if (cfg.hidden > 0) return cfg.hidden;
  torch::NoGradGuard ng;
  return MatchedHidden(MtbcParams(m, S, A, N), S, A, N, cfg.hidden_layers);
}

Agent::Mlp Agent::AddMlp(std::vector<model::NamedParam>& into, const std::string& name, int in, int out) {
  Mlp net;
  net.first = static_cast<int>(into.size());
  int prev = in;
  for (int l = 0; l <= cfg_.hidden_layers; ++l) {
    const int width = l == cfg_.hidden_layers ? out : hidden_;
    torch::Tensor w = torch::empty({width, prev});
    torch::nn::init::orthogonal_(w, std::sqrt(2.0));
    into.push_back({name + ".l" + std::to_string(l) + ".weight", w.requires_grad_(), false});
    into.push_back(
        {name + ".l" + std::to_string(l) + ".bias", torch::zeros({width}).requires_grad_(), false});
    prev = width;
  }
  net.count = static_cast<int>(into.size()) - net.first;
  return net;
}

Agent::Agent(const IqlConfig& cfg, int S, int A, int N, int hidden)
    : cfg_(cfg), S_(S), A_(A), N_(N), hidden_(hidden) {
  HARMODT_REQUIRE(hidden >= 1, "iql.hidden: the width must be >= 1 (got {})", hidden);
  torch::NoGradGuard ng;
  actor_ = AddMlp(params_, "actor", S + N, A);
  log_std_ = static_cast<int>(params_.size());
  params_.push_back({"actor.log_std", torch::zeros({A}).requires_grad_(), false});
  q1_ = AddMlp(params_, "q1", S + N + A, N);
  q2_ = AddMlp(params_, "q2", S + N + A, N);
  value_ = AddMlp(params_, "value", S + N, N);
  for (const Mlp* q : {&q1_, &q2_})
    for (int k = q->first; k < q->first + q->count; ++k)
      targets_.push_back({"target." + params_[k].name, params_[k].tensor.detach().clone(), false});
  target_q1_ = {0, q1_.count};
  target_q2_ = {q1_.count, q2_.count};
  for (const auto& p : params_)
    m_.push_back(torch::zeros_like(p.tensor)), v_.push_back(torch::zeros_like(p.tensor));
}

int64_t Agent::NumParams() const {
  int64_t n = 0;
  for (const auto& p : params_) n += p.tensor.numel();
  return n;
}

torch::Tensor Agent::Forward(const std::vector<model::NamedParam>& from, const Mlp& net,
                             torch::Tensor x) const {
  const int layers = net.count / 2;
  for (int l = 0; l < layers; ++l) {
    x = torch::addmm(from[net.first + 2 * l + 1].tensor, x, from[net.first + 2 * l].tensor.t());
    if (l + 1 < layers) x = torch::relu(x);
  }
  return x;
}

torch::Tensor Agent::Head(const torch::Tensor& out, const torch::Tensor& task_ids) {
  return out.gather(1, task_ids.view({-1, 1})).view({-1});
}

torch::Tensor Agent::StateInput(const torch::Tensor& states, const torch::Tensor& task_ids) const {
  return torch::cat({states, torch::one_hot(task_ids, N_).to(torch::kFloat)}, 1);
}

torch::Tensor Agent::Act(const torch::Tensor& states, const torch::Tensor& task_ids) const {
  return torch::tanh(Forward(params_, actor_, StateInput(states, task_ids)));
}

torch::Tensor Agent::Value(const torch::Tensor& states, const torch::Tensor& task_ids) const {
  return Head(Forward(params_, value_, StateInput(states, task_ids)), task_ids);
}

torch::Tensor Agent::MinQ(const torch::Tensor& states, const torch::Tensor& task_ids,
                          const torch::Tensor& actions) const {
  const torch::Tensor x = torch::cat({StateInput(states, task_ids), actions}, 1);
  return torch::min(Head(Forward(params_, q1_, x), task_ids), Head(Forward(params_, q2_, x), task_ids));
}

void Agent::AdamStep(int first, int count, double lr, int64_t t) {
  torch::NoGradGuard ng;
  const double bc1 = 1.0 - std::pow(kBeta1, static_cast<double>(t));
  const double bc2 = 1.0 - std::pow(kBeta2, static_cast<double>(t));
  for (int k = first; k < first + count; ++k) {
    torch::Tensor p = params_[k].tensor;
    const torch::Tensor g = p.grad();
    if (!g.defined()) continue;
    m_[k].mul_(kBeta1).add_(g, 1.0 - kBeta1);
    v_[k].mul_(kBeta2).addcmul_(g, g, 1.0 - kBeta2);
    const torch::Tensor denom = (v_[k].sqrt() / std::sqrt(bc2)).add_(kEps);
    p.addcdiv_(m_[k], denom, -lr / bc1);
  }
}

UpdateInfo Agent::Update(const TransitionBatch& b, int64_t t, double actor_lr) {
  const int64_t B = b.B;
  const torch::Tensor s = Wrap(b.states, {B, S_}), s2 = Wrap(b.next_states, {B, S_});
  const torch::Tensor a = Wrap(b.actions, {B, A_}), r = Wrap(b.rewards, {B}), done = Wrap(b.dones, {B});
  const torch::Tensor ids = torch::from_blob(const_cast<int64_t*>(b.task_ids.data()), {B}, torch::kLong);
  const torch::Tensor xs = StateInput(s, ids), xs2 = StateInput(s2, ids), xsa = torch::cat({xs, a}, 1);
  const auto zero_grads = [&](int first, int count) {
    for (int k = first; k < first + count; ++k) params_[k].tensor.mutable_grad().reset();
  };
  UpdateInfo info;
  torch::Tensor q_target;
  {
    torch::NoGradGuard ng;
    q_target = torch::min(Head(Forward(targets_, target_q1_, xsa), ids),
                          Head(Forward(targets_, target_q2_, xsa), ids));
  }
  info.q_mean = q_target.mean().item<double>();

  // V: the expectile of the target critics' min.
  const torch::Tensor v = Head(Forward(params_, value_, xs), ids);
  const torch::Tensor value_loss = ExpectileLoss(q_target - v, cfg_.expectile);
  info.value_loss = value_loss.item<double>();
  info.v_mean = v.mean().item<double>();
  if (!std::isfinite(info.value_loss)) return info;
  zero_grads(value_.first, value_.count);
  value_loss.backward();
  AdamStep(value_.first, value_.count, cfg_.value_lr, t);

  // Actor: advantage-weighted log-likelihood of the data's actions, with the new V.
  torch::Tensor weights;
  {
    torch::NoGradGuard ng;
    const torch::Tensor adv = q_target - Head(Forward(params_, value_, xs), ids);
    weights = AdvantageWeights(adv, cfg_.beta, cfg_.max_weight);
    info.adv_mean = adv.mean().item<double>();
    info.weight_mean = weights.mean().item<double>();
  }
  const torch::Tensor mean = torch::tanh(Forward(params_, actor_, xs));
  const torch::Tensor log_std = torch::clamp(params_[log_std_].tensor, kLogStdMin, kLogStdMax);
  const torch::Tensor actor_loss = -(weights * GaussianLogProb(a, mean, log_std)).mean();
  info.actor_loss = actor_loss.item<double>();
  if (!std::isfinite(info.actor_loss)) return info;
  zero_grads(actor_.first, actor_.count + 1);
  actor_loss.backward();
  AdamStep(actor_.first, actor_.count + 1, actor_lr, t);

  // Q1, Q2: the TD target r + gamma (1 - done) V(s') with the new V.
  torch::Tensor td;
  {
    torch::NoGradGuard ng;
    td = r + cfg_.discount * (1.0 - done) * Head(Forward(params_, value_, xs2), ids);
  }
  const torch::Tensor q1 = Head(Forward(params_, q1_, xsa), ids), q2 = Head(Forward(params_, q2_, xsa), ids);
  const torch::Tensor critic_loss = ((q1 - td).pow(2) + (q2 - td).pow(2)).mean();
  info.critic_loss = critic_loss.item<double>();
  if (!std::isfinite(info.critic_loss)) return info;
  zero_grads(q1_.first, q1_.count + q2_.count);
  critic_loss.backward();
  AdamStep(q1_.first, q1_.count + q2_.count, cfg_.critic_lr, t);

  // Targets: theta' <- rate * theta + (1 - rate) * theta'.
  torch::NoGradGuard ng;
  for (int k = 0; k < q1_.count + q2_.count; ++k)
    targets_[k].tensor.mul_(1.0 - cfg_.polyak).add_(params_[q1_.first + k].tensor, cfg_.polyak);
  return info;
}

}  // namespace harmodt::iql
