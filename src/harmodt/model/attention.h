// The attention core of a GPT-2 block on the fused q|k|v projection, for training and inference:
//   y = (softmax(q k^T / sqrt(hd) + bias) * drop) v, heads concatenated.
// On CPU a custom autograd function runs one (batch, head) pair per task with BLAS calls that read
// q, k, v in place from the [B, T, 3, H, hd] projection and write y and dqkv in place (no
// permute/reshape copies, no per-matrix dispatch of bmm); the softmax and its backward are single
// vectorised torch ops over all pairs. Other devices use the same formula in plain torch ops
// (AttentionReference), which the tests compare against.
#pragma once
#include <torch/types.h>

#include <cstdint>

namespace harmodt::model {

// qkv: [B, T, 3D] (q | k | v, each [H, hd]); bias: [B, 1, T, T] additive (causal and padding);
// drop: [B*H, T, T] dropout scale mask (0 or 1/(1-p)), or undefined for none. Returns [B, T, D].
torch::Tensor Attention(const torch::Tensor& qkv, const torch::Tensor& bias, const torch::Tensor& drop,
                        int64_t heads);
// The same in plain torch ops (any device).
torch::Tensor AttentionReference(const torch::Tensor& qkv, const torch::Tensor& bias,
                                 const torch::Tensor& drop, int64_t heads);

}  // namespace harmodt::model
