// The attention core of a GPT-2 block on the fused q|k|v projection, for training and inference:
//   y = (softmax(q k^T / sqrt(hd) + bias) * drop) v, heads concatenated.
// On CPU a custom autograd function runs one (batch, head) pair per task: BLAS calls that read
// q, k, v in place from the [B, T, 3, H, hd] projection and write y and dqkv in place (no
// permute/reshape copies, no per-matrix dispatch of bmm), with the bias, the softmax, its backward
// and the hashed dropout pattern applied to that pair's [T, T] block while it is in cache
// (row_kernels.h). Other devices use the same formula in plain torch ops (AttentionReference),
// which the tests compare against; its general form AttendHeads also serves the batched inference
// with a prompt K/V cache (PromptDTImpl::EncodePrompt, ActLast).
#pragma once
#include <torch/types.h>

#include <cstdint>

#include "harmodt/model/row_kernels.h"

namespace harmodt::model {

// qkv: [B, T, 3D] (q | k | v, each [H, hd]); bias: [B, 1, T, T] additive (causal and padding; batch
// 1 broadcasts); drop: the pattern over the [B*H, T, T] probabilities (inactive for none).
// Float CPU tensors only. Returns [B, T, D].
torch::Tensor Attention(const torch::Tensor& qkv, const torch::Tensor& bias, const DropPattern& drop,
                        int64_t heads);
// The fused kernel's loops on raw buffers, for (batch, head) pairs bh0 <= bh < bh1 (bh = b H + h):
// qkv [B, T, 3D], bias [B, T, T], probs [B H, T, T] (written forward, read backward), y and dy
// [B, T, D], dqkv [B, T, 3D] (its rows of those pairs written). The fused block (block.h) calls them
// on its share of the batch.
void AttentionForwardPairs(const float* qkv, const float* bias, int64_t B, int64_t T, int64_t D,
                           int64_t heads, const DropPattern& drop, int64_t bh0, int64_t bh1, float* probs,
                           float* y);
void AttentionBackwardPairs(const float* qkv, const float* probs, const float* dy, int64_t B, int64_t T,
                            int64_t D, int64_t heads, const DropPattern& drop, int64_t bh0, int64_t bh1,
                            float* dqkv);
// The same in plain torch ops (any device), with the dropout as a scale-mask tensor [B*H, T, T]
// (0 or 1/(1-p)) or undefined for none: AttendHeads on the three parts of qkv.
torch::Tensor AttentionReference(const torch::Tensor& qkv, const torch::Tensor& bias,
                                 const torch::Tensor& drop, int64_t heads);
// (softmax(q k^T / sqrt(hd) + bias) * drop) v in plain torch ops (any device) for q [B, H, Tq, hd]
// and k, v [B, H, Tk, hd] (the keys of a cached prompt, say, ahead of the queries' own); bias
// additive, broadcastable to [B, H, Tq, Tk]; drop a scale-mask [B*H, Tq, Tk] or undefined for none.
// Returns [B, Tq, H*hd], heads concatenated.
torch::Tensor AttendHeads(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                          const torch::Tensor& bias, const torch::Tensor& drop = {});

}  // namespace harmodt::model
