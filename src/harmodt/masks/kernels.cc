#include "harmodt/masks/kernels.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <cmath>
#include <cstring>

#include "harmodt/masks/bits.h"

namespace harmodt::masks {
namespace {

constexpr int64_t kGrain = 1 << 15;  // a multiple of 64

// Each loop below handles one block of <= 64 entries and one mask word, branch-free (a select per
// entry), so the compiler vectorises it; target_clones builds AVX-512, AVX2 and baseline versions
// picked at load time. kernels.cc is compiled with -ffp-contract=off, so every version rounds
// exactly like the scalar formula and the result does not depend on the CPU.
HARMODT_CLONES void MaskBlock(const float* __restrict__ s, const int32_t* __restrict__ on, int cnt,
                              float* __restrict__ d) {
  for (int i = 0; i < cnt; ++i) d[i] = on[i] ? s[i] : 0.0f;
}

HARMODT_CLONES void SoftBlock(const float* __restrict__ s, const float* __restrict__ v,
                              const int32_t* __restrict__ on, int cnt, float* __restrict__ d) {
  for (int i = 0; i < cnt; ++i) d[i] = on[i] ? s[i] * v[i] : 0.0f;
}

HARMODT_CLONES void ScaleBlock(float* __restrict__ d, const float* __restrict__ v,
                               const int32_t* __restrict__ on, int cnt) {
  for (int i = 0; i < cnt; ++i) d[i] = on[i] ? d[i] * v[i] : 0.0f;
}

HARMODT_CLONES void KeepBlock(float* __restrict__ d, const int32_t* __restrict__ on, int cnt) {
  for (int i = 0; i < cnt; ++i) d[i] = on[i] ? d[i] : 0.0f;
}

HARMODT_CLONES void AddMaskedBlock(const float* __restrict__ s, const int32_t* __restrict__ on, int cnt,
                                   float* __restrict__ d) {
  for (int i = 0; i < cnt; ++i) d[i] = on[i] ? d[i] + s[i] : d[i];
}

// Sum of x^2 over set bits, in 8 double lanes (a fixed order, so the same for any thread count and
// every clone). Written with vector types: the plain loop stayed scalar, with a branch per entry.
typedef double V8d __attribute__((vector_size(64)));
typedef float V8f __attribute__((vector_size(32)));
typedef int32_t V8i __attribute__((vector_size(32)));

HARMODT_CLONES void SumSquaresBlock(const float* __restrict__ x, const int32_t* __restrict__ on, int cnt,
                                    double* __restrict__ lanes) {
  V8d acc;
  std::memcpy(&acc, lanes, sizeof acc);
  int b = 0;
  for (; b + 8 <= cnt; b += 8) {
    V8i bits, keep;
    std::memcpy(&bits, x + b, sizeof bits);
    std::memcpy(&keep, on + b, sizeof keep);
    const V8d v = __builtin_convertvector((V8f)(bits & keep), V8d);  // x or +0 where the bit is clear
    acc += v * v;
  }
  std::memcpy(lanes, &acc, sizeof acc);
  for (; b < cnt; ++b) {
    const double v = static_cast<double>(on[b] ? x[b] : 0.0f);
    lanes[b & 7] += v * v;
  }
}

struct AdamWConst {
  float decay, b1, b2, c1, c2, step_size, inv_sqrt_bc2, eps, gs;
};

HARMODT_CLONES void AdamWBlock(float* __restrict__ P, const float* __restrict__ G, float* __restrict__ M,
                               float* __restrict__ V, const int32_t* __restrict__ on, int cnt,
                               const AdamWConst& kc) {
  const AdamWConst k = kc;  // a local copy: no aliasing with the arrays
  for (int i = 0; i < cnt; ++i) {
    const float g = G[i] * k.gs;
    const float m = k.b1 * M[i] + k.c1 * g;
    const float v = k.b2 * V[i] + k.c2 * g * g;
    const float p = P[i] * k.decay - k.step_size * m / (__builtin_sqrtf(v) * k.inv_sqrt_bc2 + k.eps);
    M[i] = on[i] ? m : M[i];
    V[i] = on[i] ? v : V[i];
    P[i] = on[i] ? p : P[i];
  }
}

// Calls f(j, on, cnt) for consecutive blocks of <= 64 entries of [b, e), on = the block's lane masks.
template <typename F>
inline void ForBlocks(const uint64_t* row, int64_t off, int64_t b, int64_t e, F f) {
  alignas(64) int32_t on[64];
  for (int64_t j = b; j < e; j += 64) {
    const int cnt = static_cast<int>(std::min<int64_t>(64, e - j));
    ExpandBits(Window(row, off + j, cnt), on);
    f(j, on, cnt);
  }
}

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
    ForBlocks(row, off, b, e,
              [&](int64_t j, const int32_t* on, int cnt) { MaskBlock(s + j, on, cnt, d + j); });
  });
}

void ApplySoftRaw(const float* s, const uint64_t* row, const float* val, int64_t off, int64_t n, float* d) {
  if (val == nullptr) return ApplyMaskRaw(s, row, off, n, d);
  at::parallel_for(0, n, kGrain, [&](int64_t b, int64_t e) {
    ForBlocks(row, off, b, e, [&](int64_t j, const int32_t* on, int cnt) {
      SoftBlock(s + j, val + off + j, on, cnt, d + j);
    });
  });
}

void ScaleMaskedRaw(float* d, const uint64_t* row, const float* val, int64_t off, int64_t n) {
  if (row == nullptr) return;
  at::parallel_for(0, n, kGrain, [&](int64_t b, int64_t e) {
    ForBlocks(row, off, b, e, [&](int64_t j, const int32_t* on, int cnt) {
      if (val)
        ScaleBlock(d + j, val + off + j, on, cnt);
      else
        KeepBlock(d + j, on, cnt);
    });
  });
}

void AddMasked(const torch::Tensor& src, const uint64_t* row, int64_t off, torch::Tensor& dst) {
  const float* s = src.data_ptr<float>();
  float* d = dst.data_ptr<float>();
  at::parallel_for(0, src.numel(), kGrain, [&](int64_t b, int64_t e) {
    ForBlocks(row, off, b, e,
              [&](int64_t j, const int32_t* on, int cnt) { AddMaskedBlock(s + j, on, cnt, d + j); });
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
      double lanes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      ForBlocks(row, off, c * kGrain, std::min(n, (c + 1) * kGrain),
                [&](int64_t j, const int32_t* on, int cnt) { SumSquaresBlock(x + j, on, cnt, lanes); });
      double acc = 0;
      for (double v : lanes) acc += v;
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
  AdamWConst k;
  k.decay = static_cast<float>(1.0 - s.lr * s.weight_decay);
  k.b1 = static_cast<float>(s.beta1), k.b2 = static_cast<float>(s.beta2);
  k.c1 = static_cast<float>(1.0 - s.beta1), k.c2 = static_cast<float>(1.0 - s.beta2);
  k.step_size = static_cast<float>(s.lr / (1.0 - std::pow(s.beta1, static_cast<double>(s.step))));
  k.inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(1.0 - std::pow(s.beta2, static_cast<double>(s.step))));
  k.eps = static_cast<float>(s.eps), k.gs = static_cast<float>(s.grad_scale);
  at::parallel_for(0, n, kGrain, [&](int64_t b, int64_t e) {
    ForBlocks(row, off, b, e, [&](int64_t j, const int32_t* on, int cnt) {
      AdamWBlock(P + j, G + j, M + j, V + j, on, cnt, k);
    });
  });
}

torch::Tensor UnpackMask(const uint64_t* row, int64_t off, int64_t numel, torch::Device device) {
  auto out = torch::empty({numel}, torch::kFloat);
  float* o = out.data_ptr<float>();
  for (int64_t j = 0; j < numel; ++j) o[j] = (row == nullptr || TestBit(row, off + j)) ? 1.0f : 0.0f;
  return out.to(device);
}

torch::Tensor UploadBits(const uint64_t* row, int64_t nbits, torch::Device device) {
  const int64_t words = (nbits + 63) / 64;
  // int64 and uint64 share their bits; the unpacking below only reads single bits.
  auto host = torch::from_blob(const_cast<uint64_t*>(row), {words}, torch::kLong);
  return device.is_cpu() ? host.clone() : host.to(device);
}

torch::Tensor UnpackBits(const torch::Tensor& words, int64_t off, int64_t numel) {
  torch::NoGradGuard ng;
  auto j = torch::arange(off, off + numel, words.options());
  // (w >> b) & 1 reads bit b whatever the sign fill of the arithmetic shift.
  auto w = words.index_select(0, j.bitwise_right_shift(6));
  return w.bitwise_right_shift(j.bitwise_and(63)).bitwise_and(1).to(torch::kFloat);
}

namespace {
bool g_torch_ops_on_cpu = false;
}

bool UsesCpuKernels(const torch::Tensor& t) {
  return t.device().is_cpu() && t.scalar_type() == torch::kFloat && !g_torch_ops_on_cpu;
}

void SetTorchOpsOnCpu(bool on) { g_torch_ops_on_cpu = on; }

void AdamWKernelTorch(torch::Tensor& p, const torch::Tensor& g, torch::Tensor& m, torch::Tensor& v,
                      const torch::Tensor& mask01, const AdamWScalars& s) {
  torch::NoGradGuard ng;
  auto gj = g * s.grad_scale;
  auto m_new = m * s.beta1 + gj * (1.0 - s.beta1);
  auto v_new = v * s.beta2 + gj * gj * (1.0 - s.beta2);
  const double step_size = s.lr / (1.0 - std::pow(s.beta1, static_cast<double>(s.step)));
  const double bc2 = std::sqrt(1.0 - std::pow(s.beta2, static_cast<double>(s.step)));
  auto p_new = p * (1.0 - s.lr * s.weight_decay);
  p_new = p_new - step_size * m_new / (v_new.sqrt() / bc2 + s.eps);
  if (!mask01.defined()) {
    p.copy_(p_new);
    m.copy_(m_new);
    v.copy_(v_new);
    return;
  }
  auto on = mask01.view(p.sizes()).to(torch::kBool);
  p.copy_(torch::where(on, p_new, p));
  m.copy_(torch::where(on, m_new, m));
  v.copy_(torch::where(on, v_new, v));
}

}  // namespace harmodt::masks
