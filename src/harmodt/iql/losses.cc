#include "harmodt/iql/losses.h"

#include <torch/torch.h>

#include <cmath>

namespace harmodt::iql {

torch::Tensor ExpectileLoss(const torch::Tensor& u, double tau) {
  const torch::Tensor weight = torch::where(u < 0, torch::full_like(u, 1.0 - tau), torch::full_like(u, tau));
  return (weight * u * u).mean();
}

torch::Tensor AdvantageWeights(const torch::Tensor& adv, double beta, double max_weight) {
  return torch::clamp_max(torch::exp(adv.detach() * beta), max_weight);
}

torch::Tensor GaussianLogProb(const torch::Tensor& a, const torch::Tensor& mean,
                              const torch::Tensor& log_std) {
  const torch::Tensor z = (a - mean) * torch::exp(-log_std);
  const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
  return (-0.5 * z * z - log_std - half_log_2pi).sum(-1);
}

}  // namespace harmodt::iql
