// Element kernels of masked training over packed mask bits (CPU, parallel, memory-bound), plus
// the same operations in plain torch ops for other devices. `row` is a task's packed mask and
// `off` the bit offset of the tensor's first entry; row == nullptr means "all entries active".
#pragma once
#include <torch/types.h>

#include <cstdint>

namespace harmodt::masks {

struct AdamWScalars {
  double lr = 1e-4, beta1 = 0.9, beta2 = 0.999, eps = 1e-8, weight_decay = 1e-4;
  int64_t step = 1;         // bias correction uses this (1-based) step count
  double grad_scale = 1.0;  // gradient-norm clipping coefficient
};

// d[j] = s[j] where bit (off + j) of row is set, 0 elsewhere, for j in [0, n).
void ApplyMaskRaw(const float* s, const uint64_t* row, int64_t off, int64_t n, float* d);
// dst = src where the bit is set, 0 elsewhere (theta * M_i). Tensors contiguous float32 CPU.
void ApplyMask(const torch::Tensor& src, const uint64_t* row, int64_t off, torch::Tensor& dst);
// Sum of g^2 over active entries.
double MaskedSumSquares(const torch::Tensor& g, const uint64_t* row, int64_t off);
// AdamW (torch semantics, decoupled weight decay) on active entries only: p, m, v at inactive
// entries are left bit-identical.
void AdamWKernel(torch::Tensor& p, const torch::Tensor& g, torch::Tensor& m, torch::Tensor& v,
                 const uint64_t* row, int64_t off, const AdamWScalars& s);
// The mask of a tensor as 0/1 float on `device` (used by the torch-op path).
torch::Tensor UnpackMask(const uint64_t* row, int64_t off, int64_t numel, torch::Device device);
// Reference / non-CPU versions of AdamWKernel in torch ops, given the unpacked mask.
void AdamWKernelTorch(torch::Tensor& p, const torch::Tensor& g, torch::Tensor& m, torch::Tensor& v,
                      const torch::Tensor& mask01, const AdamWScalars& s);

}  // namespace harmodt::masks
