#include "harmodt/model/attention.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "harmodt/model/dropout.h"
#include "harmodt/model/row_kernels.h"

namespace harmodt::model {
namespace {

struct Shape {
  int64_t B, T, D, H, hd;
  Shape(int64_t b, int64_t t, int64_t d, int64_t h) : B(b), T(t), D(d), H(h), hd(d / h) {}
  // Start of q (part 0), k (1) or v (2) of pair bh in a [B, T, 3D] buffer; rows are 3D apart.
  int64_t Qkv(int64_t bh, int part) const { return (bh / H) * T * 3 * D + part * D + (bh % H) * hd; }
  int64_t Y(int64_t bh) const { return (bh / H) * T * D + (bh % H) * hd; }  // in [B, T, D]; rows D apart
  float Scale() const { return static_cast<float>(1.0 / std::sqrt(static_cast<double>(hd))); }
};

// Everything for one (batch, head) pair happens in one task on [T, T] blocks that stay in cache:
// the two BLAS products, the softmax with the bias, and the dropout pattern (applied inline and
// regenerated in the backward pass). Only the probabilities are kept for the backward pass.
class AttentionFn : public torch::autograd::Function<AttentionFn> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& qkv_in,
                               const torch::Tensor& bias_in, int64_t heads, int64_t seed, int64_t threshold,
                               double keep) {
    const torch::Tensor qkv = qkv_in.contiguous(), bias = bias_in.contiguous();
    DropPattern drop;
    drop.seed = static_cast<uint64_t>(seed);
    drop.threshold = static_cast<uint32_t>(threshold);
    drop.keep_scale = static_cast<float>(keep);
    ctx->saved_data["heads"] = heads;
    SavePattern(ctx, drop);
    const int64_t B = qkv.size(0), T = qkv.size(1), D = qkv.size(2) / 3;
    auto probs = torch::empty({B * heads, T, T}, qkv.options());
    auto y = torch::empty({B, T, D}, qkv.options());
    at::parallel_for(0, B * heads, 1, [&](int64_t b0, int64_t b1) {
      AttentionForwardPairs(qkv.data_ptr<float>(), bias.data_ptr<float>(), B, T, D, heads, drop, b0, b1,
                            probs.data_ptr<float>(), y.data_ptr<float>());
    });
    ctx->save_for_backward({qkv, probs});
    return y;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &qkv = saved[0], &probs = saved[1];
    const DropPattern drop = SavedPattern(ctx);
    const int64_t heads = ctx->saved_data["heads"].toInt();
    const int64_t B = qkv.size(0), T = qkv.size(1), D = qkv.size(2) / 3;
    const torch::Tensor dy = grads[0].contiguous();
    auto dqkv = torch::empty_like(qkv);
    at::parallel_for(0, B * heads, 1, [&](int64_t b0, int64_t b1) {
      AttentionBackwardPairs(qkv.data_ptr<float>(), probs.data_ptr<float>(), dy.data_ptr<float>(), B, T, D,
                             heads, drop, b0, b1, dqkv.data_ptr<float>());
    });
    return {dqkv, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

void AttentionForwardPairs(const float* qkv, const float* bias, int64_t B, int64_t T, int64_t D,
                           int64_t heads, const DropPattern& drop, int64_t bh0, int64_t bh1, float* probs,
                           float* y) {
  const Shape s(B, T, D, heads);
  const int64_t TT = T * T;
  const float scale = s.Scale();
  std::vector<float> dropped(drop.active() ? TT : 0);
  for (int64_t bh = bh0; bh < bh1; ++bh) {
    float* P = probs + bh * TT;
    // P = softmax(scale q k^T + bias); y = (P * drop) v
    RowGemm(false, true, T, T, s.hd, scale, qkv + s.Qkv(bh, 0), 3 * D, qkv + s.Qkv(bh, 1), 3 * D, 0.0f, P, T);
    SoftmaxRows(P, bias + (bh / heads) * TT, T, T);
    const float* A = P;
    if (drop.active()) {
      DropApply(drop, bh * TT, TT, P, dropped.data());
      A = dropped.data();
    }
    RowGemm(false, false, T, s.hd, T, 1.0f, A, T, qkv + s.Qkv(bh, 2), 3 * D, 0.0f, y + s.Y(bh), D);
  }
}

void AttentionBackwardPairs(const float* qkv, const float* probs, const float* dy, int64_t B, int64_t T,
                            int64_t D, int64_t heads, const DropPattern& drop, int64_t bh0, int64_t bh1,
                            float* dqkv) {
  const Shape s(B, T, D, heads);
  const int64_t TT = T * T;
  const float scale = s.Scale();
  std::vector<float> dp(TT), dropped(drop.active() ? TT : 0);
  for (int64_t bh = bh0; bh < bh1; ++bh) {
    const float* P = probs + bh * TT;
    const float* A = P;  // the probabilities after dropout
    if (drop.active()) {
      DropApply(drop, bh * TT, TT, P, dropped.data());
      A = dropped.data();
    }
    // d(P * drop) = dy v^T; dv = (P * drop)^T dy
    RowGemm(false, true, T, T, s.hd, 1.0f, dy + s.Y(bh), D, qkv + s.Qkv(bh, 2), 3 * D, 0.0f, dp.data(), T);
    RowGemm(true, false, T, s.hd, T, 1.0f, A, T, dy + s.Y(bh), D, 0.0f, dqkv + s.Qkv(bh, 2), 3 * D);
    // dP = d(P * drop) * drop; d scores = P (dP - rowsum(dP P))
    if (drop.active()) DropApply(drop, bh * TT, TT, dp.data(), dp.data());
    SoftmaxBackwardRows(P, dp.data(), T, T);
    // dq = scale dS k; dk = scale dS^T q
    RowGemm(false, false, T, s.hd, T, scale, dp.data(), T, qkv + s.Qkv(bh, 1), 3 * D, 0.0f,
            dqkv + s.Qkv(bh, 0), 3 * D);
    RowGemm(true, false, T, s.hd, T, scale, dp.data(), T, qkv + s.Qkv(bh, 0), 3 * D, 0.0f,
            dqkv + s.Qkv(bh, 1), 3 * D);
  }
}

torch::Tensor AttendHeads(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                          const torch::Tensor& bias, const torch::Tensor& drop) {
  const int64_t B = q.size(0), H = q.size(1), Tq = q.size(2), Tk = k.size(2), hd = q.size(3);
  auto att = torch::baddbmm(bias.expand({B, H, Tq, Tk}).reshape({B * H, Tq, Tk}), q.reshape({B * H, Tq, hd}),
                            k.reshape({B * H, Tk, hd}).transpose(1, 2),
                            /*beta=*/1.0, /*alpha=*/1.0 / std::sqrt(static_cast<double>(hd)));
  att = torch::softmax(att, -1);
  if (drop.defined()) att = att * drop;
  return torch::bmm(att, v.reshape({B * H, Tk, hd}))
      .view({B, H, Tq, hd})
      .transpose(1, 2)
      .reshape({B, Tq, H * hd});
}

torch::Tensor AttentionReference(const torch::Tensor& qkv, const torch::Tensor& bias,
                                 const torch::Tensor& drop, int64_t heads) {
  const int64_t B = qkv.size(0), T = qkv.size(1), D = qkv.size(2) / 3, hd = D / heads;
  auto parts = qkv.view({B, T, 3, heads, hd}).permute({2, 0, 3, 1, 4});  // [3, B, H, T, hd]
  return AttendHeads(parts[0], parts[1], parts[2], bias, drop);
}

torch::Tensor Attention(const torch::Tensor& qkv, const torch::Tensor& bias, const DropPattern& drop,
                        int64_t heads) {
  TORCH_CHECK(qkv.device().is_cpu() && qkv.scalar_type() == torch::kFloat,
              "Attention: the fused kernel is for float CPU tensors (use AttentionReference)");
  TORCH_CHECK(bias.dim() == 4 && bias.size(1) == 1, "Attention: bias must be [B, 1, T, T]");
  return AttentionFn::apply(qkv, bias.expand({qkv.size(0), 1, qkv.size(1), qkv.size(1)}), heads,
                            static_cast<int64_t>(drop.seed), static_cast<int64_t>(drop.threshold),
                            static_cast<double>(drop.keep_scale));
}

}  // namespace harmodt::model
