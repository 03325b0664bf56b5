// IQL's three losses (Kostrikov et al. 2022, eqs. 5-7 and the authors' code), on tensors.
#pragma once
#include <torch/types.h>

namespace harmodt::iql {

// The expectile loss mean(|tau - 1(u < 0)| u^2) over the elements of u (u = Q_target - V).
// tau = 0.5 gives half the mean squared error.
torch::Tensor ExpectileLoss(const torch::Tensor& u, double tau);

// The advantage weights min(exp(beta * adv), max_weight) (no gradient flows through them).
torch::Tensor AdvantageWeights(const torch::Tensor& adv, double beta, double max_weight);

// log N(a; mean, diag(exp(log_std))^2) summed over the last dimension: [n, A] -> [n].
torch::Tensor GaussianLogProb(const torch::Tensor& a, const torch::Tensor& mean,
                              const torch::Tensor& log_std);

}  // namespace harmodt::iql
