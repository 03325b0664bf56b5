#include "harmodt/masks/kernels.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <cmath>

namespace harmodt::masks {
namespace {

constexpr int64_t kGrain = 1 << 15;

inline bool Bit(const uint64_t* row, int64_t j) { return (row[j >> 6] >> (j & 63)) & 1ull; }

}  // namespace

void ApplyMask(const torch::Tensor& src, const uint64_t* row, int64_t off, torch::Tensor& dst) {
  ApplyMaskRaw(src.data_ptr<float>(), row, off, src.numel(), dst.data_ptr<float>());
}

void ApplyMaskRaw(const float* s, const uint64_t* row, int64_t off, int64_t n, float* d) {
  if (row == nullptr) {
    std::copy(s, s + n, d);
    return;
  }
  at::parallel_for(0, n, kGrain, [&](int64_t b, int64_t e) {
    for (int64_t j = b; j < e; ++j) d[j] = Bit(row, off + j) ? s[j] : 0.0f;
  });
}

double MaskedSumSquares(const torch::Tensor& g, const uint64_t* row, int64_t off) {
  const float* x = g.data_ptr<float>();
  const int64_t n = g.numel();
  // Fixed chunking so the sum is identical for any thread count.
  const int64_t chunks = (n + kGrain - 1) / kGrain;
  std::vector<double> part(chunks, 0.0);
  at::parallel_for(0, chunks, 1, [&](int64_t cb, int64_t ce) {
    for (int64_t c = cb; c < ce; ++c) {
      double acc = 0;
      const int64_t e = std::min(n, (c + 1) * kGrain);
      for (int64_t j = c * kGrain; j < e; ++j)
        if (row == nullptr || Bit(row, off + j)) acc += static_cast<double>(x[j]) * x[j];
      part[c] = acc;
    }
  });
  double total = 0;
  for (double v : part) total += v;
  return total;
}

void AdamWKernel(torch::Tensor& p, const torch::Tensor& g, torch::Tensor& m, torch::Tensor& v,
                 const uint64_t* row, int64_t off, const AdamWScalars& s) {
  float* P = p.data_ptr<float>();
  const float* G = g.data_ptr<float>();
  float* M = m.data_ptr<float>();
  float* V = v.data_ptr<float>();
  const int64_t n = p.numel();
  const float decay = static_cast<float>(1.0 - s.lr * s.weight_decay);
  const float b1 = static_cast<float>(s.beta1), b2 = static_cast<float>(s.beta2);
  const float c1 = static_cast<float>(1.0 - s.beta1), c2 = static_cast<float>(1.0 - s.beta2);
  const float step_size = static_cast<float>(s.lr / (1.0 - std::pow(s.beta1, static_cast<double>(s.step))));
  const float inv_sqrt_bc2 =
      static_cast<float>(1.0 / std::sqrt(1.0 - std::pow(s.beta2, static_cast<double>(s.step))));
  const float eps = static_cast<float>(s.eps), gs = static_cast<float>(s.grad_scale);
  at::parallel_for(0, n, kGrain, [&](int64_t b, int64_t e) {
    for (int64_t j = b; j < e; ++j) {
      if (row != nullptr && !Bit(row, off + j)) continue;
      const float gj = G[j] * gs;
      P[j] *= decay;
      M[j] = b1 * M[j] + c1 * gj;
      V[j] = b2 * V[j] + c2 * gj * gj;
      P[j] -= step_size * M[j] / (std::sqrt(V[j]) * inv_sqrt_bc2 + eps);
    }
  });
}

torch::Tensor UnpackMask(const uint64_t* row, int64_t off, int64_t numel, torch::Device device) {
  auto out = torch::empty({numel}, torch::kFloat);
  float* o = out.data_ptr<float>();
  for (int64_t j = 0; j < numel; ++j) o[j] = (row == nullptr || Bit(row, off + j)) ? 1.0f : 0.0f;
  return out.to(device);
}

void AdamWKernelTorch(torch::Tensor& p, const torch::Tensor& g, torch::Tensor& m, torch::Tensor& v,
                      const torch::Tensor& mask01, const AdamWScalars& s) {
  torch::NoGradGuard ng;
  auto on = mask01.view(p.sizes()).to(torch::kBool);
  auto gj = g * s.grad_scale;
  auto m_new = m * s.beta1 + gj * (1.0 - s.beta1);
  auto v_new = v * s.beta2 + gj * gj * (1.0 - s.beta2);
  const double step_size = s.lr / (1.0 - std::pow(s.beta1, static_cast<double>(s.step)));
  const double bc2 = std::sqrt(1.0 - std::pow(s.beta2, static_cast<double>(s.step)));
  auto p_new = p * (1.0 - s.lr * s.weight_decay);
  p_new = p_new - step_size * m_new / (v_new.sqrt() / bc2 + s.eps);
  p.copy_(torch::where(on, p_new, p));
  m.copy_(torch::where(on, m_new, m));
  v.copy_(torch::where(on, v_new, v));
}

}  // namespace harmodt::masks
