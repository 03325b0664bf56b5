// Soft Actor-Critic networks and update (see sac.h).
#include "harmodt/collect/sac.h"

#include <ATen/CPUGeneratorImpl.h>

#include <cmath>

namespace harmodt::collect {

namespace {
constexpr double kLogStdMin = -5.0, kLogStdMax = 2.0;
const double kHalfLog2Pi = 0.5 * std::log(2.0 * M_PI);
}  // namespace

void SacConfig::Validate() const {
  HARMODT_REQUIRE(hidden > 0, "sac.hidden must be > 0 (got {})", hidden);
  HARMODT_REQUIRE(layers > 0, "sac.layers must be > 0 (got {})", layers);
  HARMODT_REQUIRE(gamma >= 0 && gamma < 1, "sac.gamma must be in [0, 1) (got {})", gamma);
  HARMODT_REQUIRE(tau > 0 && tau <= 1, "sac.tau must be in (0, 1] (got {})", tau);
  HARMODT_REQUIRE(actor_lr > 0 && critic_lr > 0 && alpha_lr > 0, "sac.*_lr must be > 0");
  HARMODT_REQUIRE(init_alpha > 0, "sac.init_alpha must be > 0 (got {})", init_alpha);
  HARMODT_REQUIRE(batch_size > 0, "sac.batch_size must be > 0 (got {})", batch_size);
  HARMODT_REQUIRE(random_steps >= 0, "sac.random_steps must be >= 0 (got {})", random_steps);
  HARMODT_REQUIRE(update_after >= 1, "sac.update_after must be >= 1 (got {})", update_after);
  HARMODT_REQUIRE(updates_per_step > 0, "sac.updates_per_step must be > 0 (got {})", updates_per_step);
}

GaussianActorImpl::GaussianActorImpl(int obs_dim, int act_dim, int hidden, int layers) {
  trunk_ = torch::nn::Sequential();
  int in = obs_dim;
  for (int l = 0; l < layers; ++l) {
    trunk_->push_back(torch::nn::Linear(in, hidden));
    trunk_->push_back(torch::nn::ReLU());
    in = hidden;
  }
  register_module("trunk", trunk_);
  mean_ = register_module("mean", torch::nn::Linear(hidden, act_dim));
  log_std_ = register_module("log_std", torch::nn::Linear(hidden, act_dim));
}

std::pair<torch::Tensor, torch::Tensor> GaussianActorImpl::forward(const torch::Tensor& obs) {
  auto h = trunk_->forward(obs);  // [B, H]
  // Soft clamp of log_std into [min, max] (keeps gradients, unlike a hard clamp).
  auto ls = torch::tanh(log_std_->forward(h));                   // [B, A] in (-1, 1)
  ls = kLogStdMin + 0.5 * (kLogStdMax - kLogStdMin) * (ls + 1);  // [B, A]
  return {mean_->forward(h), ls};
}

TwinCriticImpl::TwinCriticImpl(int obs_dim, int act_dim, int hidden, int layers) {
  // Same initialisation as torch::nn::Linear: U(-1/sqrt(in), 1/sqrt(in)) for weight and bias.
  int in = obs_dim + act_dim;
  for (int l = 0; l <= layers; ++l) {
    int out = l == layers ? 1 : hidden;
    double bound = 1.0 / std::sqrt(static_cast<double>(in));
    weights_.push_back(
        register_parameter("w" + std::to_string(l), torch::empty({2, in, out}).uniform_(-bound, bound)));
    biases_.push_back(
        register_parameter("b" + std::to_string(l), torch::empty({2, 1, out}).uniform_(-bound, bound)));
    in = out;
  }
}

torch::Tensor TwinCriticImpl::forward(const torch::Tensor& obs, const torch::Tensor& act, bool frozen) {
  auto x = torch::cat({obs, act}, 1).unsqueeze(0).expand({2, -1, -1});  // [E, B, S + A]
  for (size_t l = 0; l < weights_.size(); ++l) {
    auto w = frozen ? weights_[l].detach() : weights_[l];
    auto b = frozen ? biases_[l].detach() : biases_[l];
    x = torch::baddbmm(b, x, w);  // [E, B, out]
    if (l + 1 < weights_.size()) x = torch::relu(x);
  }
  return x;  // [E, B, 1]
}

Sac::Sac(int obs_dim, int act_dim, const SacConfig& config, torch::Device device, uint64_t seed)
    : obs_dim_(obs_dim),
      act_dim_(act_dim),
      config_(config),
      device_(device),
      target_entropy_(config.target_entropy != 0 ? config.target_entropy : -static_cast<double>(act_dim)),
      gen_(at::make_generator<at::CPUGeneratorImpl>(seed)) {
  config_.Validate();
  {
    // Initialisation draws from the global generator; seed it here so a Sac is a function of seed.
    torch::NoGradGuard no_grad;
    torch::manual_seed(seed);
    actor_ = GaussianActor(obs_dim, act_dim, config.hidden, config.layers);
    critic_ = TwinCritic(obs_dim, act_dim, config.hidden, config.layers);
    critic_target_ = TwinCritic(obs_dim, act_dim, config.hidden, config.layers);
    auto src = critic_->parameters(), dst = critic_target_->parameters();
    for (size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
  }
  actor_->to(device);
  critic_->to(device);
  critic_target_->to(device);
  for (auto& p : critic_target_->parameters()) p.set_requires_grad(false);
  log_alpha_ = torch::full({1}, std::log(config.init_alpha), torch::TensorOptions().device(device))
                   .set_requires_grad(true);
  actor_opt_ =
      std::make_unique<torch::optim::Adam>(actor_->parameters(), torch::optim::AdamOptions(config.actor_lr));
  critic_opt_ = std::make_unique<torch::optim::Adam>(critic_->parameters(),
                                                     torch::optim::AdamOptions(config.critic_lr));
  alpha_opt_ = std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{log_alpha_},
                                                    torch::optim::AdamOptions(config.alpha_lr));
}

double Sac::Alpha() const { return std::exp(log_alpha_.item<double>()); }

torch::Tensor Sac::Noise(int64_t rows) {
  return at::randn({rows, act_dim_}, gen_, torch::kFloat32).to(device_);  // [rows, A]
}

std::pair<torch::Tensor, torch::Tensor> Sac::SampleAction(const torch::Tensor& obs) {
  auto [mean, log_std] = actor_->forward(obs);  // [B, A] each
  auto eps = Noise(obs.size(0));                // [B, A]
  auto u = mean + log_std.exp() * eps;          // [B, A] pre-tanh sample
  // log N(u; mean, std) - log |d tanh(u)/du|, with log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)).
  auto log_normal = -0.5 * eps.pow(2) - log_std - kHalfLog2Pi;                           // [B, A]
  auto log_jac = 2.0 * (std::log(2.0) - u - torch::nn::functional::softplus(-2.0 * u));  // [B, A]
  auto logp = (log_normal - log_jac).sum(1, /*keepdim=*/true);                           // [B, 1]
  return {torch::tanh(u), logp};
}

torch::Tensor Sac::Act(const torch::Tensor& obs, bool deterministic) {
  torch::NoGradGuard no_grad;
  auto o = obs.to(device_);  // [N, S]
  if (deterministic) return torch::tanh(actor_->forward(o).first).cpu();
  return SampleAction(o).first.cpu();  // [N, A]
}

SacStats Sac::Update(const TransitionBatch& b) {
  SacStats st;
  auto alpha = log_alpha_.exp().detach();  // [1]
  // Critics: y = r + gamma * (1 - done) * (min_j Q'_j(s', a') - alpha log pi(a'|s')), a' ~ pi(s').
  torch::Tensor y;  // [B, 1]
  {
    torch::NoGradGuard no_grad;
    auto [next_a, next_logp] = SampleAction(b.next_obs);
    auto q_next = std::get<0>(critic_target_->forward(b.next_obs, next_a).min(0));  // [B, 1]
    y = b.rewards + config_.gamma * b.not_done * (q_next - alpha * next_logp);
  }
  auto q = critic_->forward(b.obs, b.actions);           // [E, B, 1]
  auto q_loss = (q - y.unsqueeze(0)).pow(2).mean() * 2;  // sum over the two critics of their MSE
  critic_opt_->zero_grad();
  q_loss.backward();
  critic_opt_->step();

  // Actor: minimise alpha log pi(a|s) - min_j Q_j(s, a), a ~ pi(s) (critic weights frozen).
  auto [a, logp] = SampleAction(b.obs);                                         // [B, A], [B, 1]
  auto q_pi = std::get<0>(critic_->forward(b.obs, a, /*frozen=*/true).min(0));  // [B, 1]
  auto actor_loss = (alpha * logp - q_pi).mean();
  actor_opt_->zero_grad();
  actor_loss.backward();
  actor_opt_->step();

  // Temperature: minimise -log(alpha) (log pi + target entropy).
  auto alpha_loss = -(log_alpha_ * (logp.detach() + target_entropy_)).mean();
  alpha_opt_->zero_grad();
  alpha_loss.backward();
  alpha_opt_->step();

  PolyakUpdate();
  ++updates_;
  st.q_loss = q_loss.item<double>();
  st.actor_loss = actor_loss.item<double>();
  st.alpha_loss = alpha_loss.item<double>();
  st.alpha = alpha.item<double>();
  st.entropy = -logp.detach().mean().item<double>();
  st.q_mean = q.detach().mean().item<double>();
  return st;
}

void Sac::PolyakUpdate() {
  torch::NoGradGuard no_grad;
  auto src = critic_->parameters(), dst = critic_target_->parameters();
  for (size_t i = 0; i < src.size(); ++i) dst[i].lerp_(src[i], config_.tau);  // (1 - tau) dst + tau src
}

void Sac::Save(torch::serialize::OutputArchive& ar) const {
  torch::serialize::OutputArchive actor, critic, target, aopt, copt, lopt;
  actor_->save(actor);
  critic_->save(critic);
  critic_target_->save(target);
  actor_opt_->save(aopt);
  critic_opt_->save(copt);
  alpha_opt_->save(lopt);
  ar.write("actor", actor);
  ar.write("critic", critic);
  ar.write("critic_target", target);
  ar.write("actor_opt", aopt);
  ar.write("critic_opt", copt);
  ar.write("alpha_opt", lopt);
  ar.write("log_alpha", log_alpha_.detach());
  ar.write("updates", torch::tensor(updates_));
  ar.write("generator", gen_.get_state());
}

void Sac::Load(torch::serialize::InputArchive& ar) {
  torch::serialize::InputArchive actor, critic, target, aopt, copt, lopt;
  ar.read("actor", actor);
  ar.read("critic", critic);
  ar.read("critic_target", target);
  ar.read("actor_opt", aopt);
  ar.read("critic_opt", copt);
  ar.read("alpha_opt", lopt);
  actor_->load(actor);
  critic_->load(critic);
  critic_target_->load(target);
  actor_opt_->load(aopt);
  critic_opt_->load(copt);
  alpha_opt_->load(lopt);
  torch::Tensor la, up, g;
  ar.read("log_alpha", la);
  ar.read("updates", up);
  ar.read("generator", g);
  {
    torch::NoGradGuard no_grad;
    log_alpha_.copy_(la);
  }
  updates_ = up.item<int64_t>();
  gen_.set_state(g);
}

}  // namespace harmodt::collect
