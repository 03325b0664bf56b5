// The fused CPU transformer block: one GPT-2 block (paper Section 3.1, method-facts "Model")
//   h = x + drop(proj(attention(LN1(x)))),  out = h + drop(fc2(act(fc(LN2(h)))))
// as one autograd function whose forward and backward each run in one parallel region. The batch is
// split into at most two fixed halves (whole segments, so attention stays inside a half); each half
// goes through every step of the block on one thread, with single-threaded BLAS products on its
// rows, the LayerNorms, bias, activation, dropout and residual kernels of row_kernels.h, and the
// fused attention's pair loops (attention.h). The weight gradients of the two halves are added in
// a fixed order, so the block's result does not depend on the thread count.
//
// Why: at the small preset a product has 600 rows and 128 columns, so LibTorch's per-op dispatch,
// autograd bookkeeping and the second thread's wake-up at each of the block's ~20 ops cost as much as
// the arithmetic (docs/performance.md). PromptDTImpl::Block uses this on float CPU tensors unless
// train.kernels = libtorch; the LibTorch ops remain the reference (and the CUDA path), and the tests
// compare the two. With BlockSpec::bf16 (train.precision = bf16) the linear layers' six products per
// half take bf16 operands with fp32 sums; attention, the LayerNorms and the rest stay fp32.
#pragma once
#include <torch/types.h>

#include <array>
#include <cstdint>

#include "harmodt/model/row_kernels.h"

namespace harmodt::model {

// The block's parameters in PromptDTImpl's order: ln1 w, b; c_attn W [3D, D], b; c_proj W [D, D], b;
// ln2 w, b; c_fc W [4D, D], b; mlp c_proj W [D, 4D], b.
using BlockParams = std::array<torch::Tensor, 12>;

struct BlockSpec {
  int64_t heads = 1;
  Activation activation = Activation::kRelu;
  float eps = 1e-5f;
  DropPattern attn, proj, mlp;  // attention probabilities, after c_proj, after the MLP
  bool bf16 = false;  // the four linear layers' products (forward and backward) in bf16 (bf16_gemm.h)
};

// x [B, T, D] float CPU; bias [B, 1, T, T] additive (batch 1 broadcasts). Returns [B, T, D].
torch::Tensor FusedBlock(const torch::Tensor& x, const torch::Tensor& bias, const BlockParams& p,
                         const BlockSpec& spec);

}  // namespace harmodt::model
