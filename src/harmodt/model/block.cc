#include "harmodt/model/block.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <vector>

#include "harmodt/model/attention.h"
#include "harmodt/model/bf16_gemm.h"
#include "harmodt/model/dropout.h"

namespace harmodt::model {
namespace {

enum P { kLn1W, kLn1B, kAttnW, kAttnB, kProjW, kProjB, kLn2W, kLn2B, kFcW, kFcB, kFc2W, kFc2B, kNumParams };

// The batch in at most two fixed halves of whole segments: [Begin(h), Begin(h + 1)).
struct Halves {
  int64_t B, n;
  explicit Halves(int64_t batch) : B(batch), n(std::min<int64_t>(batch, 2)) {}
  int64_t Begin(int64_t h) const { return h * B / n; }
};

// Offsets of each parameter's gradient in one half's flat gradient buffer.
struct GradLayout {
  std::array<int64_t, kNumParams> off{}, numel{};
  int64_t total = 0;
  explicit GradLayout(const BlockParams& p) {
    for (int k = 0; k < kNumParams; ++k) {
      off[k] = total;
      numel[k] = p[k].numel();
      total += numel[k];
    }
  }
};

const float* F(const torch::Tensor& t) { return t.data_ptr<float>(); }
float* W(torch::Tensor& t) { return t.data_ptr<float>(); }

void Drop(const DropPattern& d, int64_t begin, int64_t n, const float* x, float* y) {
  if (d.active())
    DropApply(d, begin, n, x, y);
  else if (x != y)
    std::memcpy(y, x, sizeof(float) * n);
}

// The saved tensors, in save_for_backward's order after the 12 parameters.
enum S { kX = kNumParams, kH1, kMean1, kRstd1, kQkv, kProbs, kY, kXm, kH2, kMean2, kRstd2, kF, kA };

class BlockFn : public torch::autograd::Function<BlockFn> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x_in,
                               const torch::Tensor& bias_in, at::TensorList params, const BlockSpec& spec) {
    const torch::Tensor x = x_in.contiguous();
    const int64_t B = x.size(0), T = x.size(1), D = x.size(2), H = spec.heads;
    const torch::Tensor bias = bias_in.expand({B, 1, T, T}).contiguous();
    std::vector<torch::Tensor> p;
    for (const auto& t : params) p.push_back(t.contiguous());
    const bool gelu = spec.activation == Activation::kGelu, bf16 = spec.bf16;
    auto opts = x.options();
    auto h1 = torch::empty({B, T, D}, opts), mean1 = torch::empty({B * T}, opts),
         rstd1 = torch::empty_like(mean1);
    auto qkv = torch::empty({B, T, 3 * D}, opts), probs = torch::empty({B * H, T, T}, opts);
    auto y = torch::empty({B, T, D}, opts), xm = torch::empty({B, T, D}, opts),
         h2 = torch::empty({B, T, D}, opts);
    auto mean2 = torch::empty({B * T}, opts), rstd2 = torch::empty_like(mean2);
    auto a = torch::empty({B, T, 4 * D}, opts);
    torch::Tensor f = gelu ? torch::empty({B, T, 4 * D}, opts) : a;  // ReLU: in place, a > 0 marks f > 0
    auto out = torch::empty({B, T, D}, opts);
    const Halves halves(B);
    at::parallel_for(0, halves.n, 1, [&](int64_t hb, int64_t he) {
      for (int64_t h = hb; h < he; ++h) {
        const int64_t b0 = halves.Begin(h), b1 = halves.Begin(h + 1), r0 = b0 * T, R = (b1 - b0) * T;
        const float* X = F(x) + r0 * D;
        float *H1 = W(h1) + r0 * D, *QKV = W(qkv) + r0 * 3 * D, *Y = W(y) + r0 * D, *XM = W(xm) + r0 * D;
        float *H2 = W(h2) + r0 * D, *FF = W(f) + r0 * 4 * D, *A = W(a) + r0 * 4 * D, *O = W(out) + r0 * D;
        LayerNormRows(X, F(p[kLn1W]), F(p[kLn1B]), R, D, spec.eps, H1, W(mean1) + r0, W(rstd1) + r0);
        RowProduct(bf16, false, true, R, 3 * D, D, H1, D, F(p[kAttnW]), D, QKV, 3 * D);
        AddRowBias(QKV, F(p[kAttnB]), R, 3 * D);
        AttentionForwardPairs(F(qkv), F(bias), B, T, D, H, spec.attn, b0 * H, b1 * H, W(probs), W(y));
        RowProduct(bf16, false, true, R, D, D, Y, D, F(p[kProjW]), D, XM, D);
        AddRowBias(XM, F(p[kProjB]), R, D);
        Drop(spec.proj, r0 * D, R * D, XM, XM);
        AddTo(X, R * D, XM);  // xm = x + drop(proj(y))
        LayerNormRows(XM, F(p[kLn2W]), F(p[kLn2B]), R, D, spec.eps, H2, W(mean2) + r0, W(rstd2) + r0);
        RowProduct(bf16, false, true, R, 4 * D, D, H2, D, F(p[kFcW]), D, FF, 4 * D);
        AddRowBias(FF, F(p[kFcB]), R, 4 * D);
        ActivationForward(spec.activation, FF, R * 4 * D, A);
        RowProduct(bf16, false, true, R, D, 4 * D, A, 4 * D, F(p[kFc2W]), 4 * D, O, D);
        AddRowBias(O, F(p[kFc2B]), R, D);
        Drop(spec.mlp, r0 * D, R * D, O, O);
        AddTo(XM, R * D, O);  // out = xm + drop(mlp)
      }
    });
    std::vector<torch::Tensor> saved = p;
    for (const auto& t : {x, h1, mean1, rstd1, qkv, probs, y, xm, h2, mean2, rstd2, f, a}) saved.push_back(t);
    ctx->save_for_backward(saved);
    ctx->saved_data["heads"] = H;
    ctx->saved_data["gelu"] = gelu;
    ctx->saved_data["bf16"] = bf16;
    SavePattern(ctx, spec.attn, "attn");
    SavePattern(ctx, spec.proj, "proj");
    SavePattern(ctx, spec.mlp, "mlp");
    return out;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto s = ctx->get_saved_variables();
    const BlockParams p = {s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11]};
    const int64_t H = ctx->saved_data["heads"].toInt();
    const Activation act = ctx->saved_data["gelu"].toBool() ? Activation::kGelu : Activation::kRelu;
    const bool bf16 = ctx->saved_data["bf16"].toBool();
    const DropPattern attn = SavedPattern(ctx, "attn"), proj = SavedPattern(ctx, "proj"),
                      mlp = SavedPattern(ctx, "mlp");
    const torch::Tensor& x = s[kX];
    const int64_t B = x.size(0), T = x.size(1), D = x.size(2);
    const torch::Tensor dout = grads[0].contiguous();
    auto dx = torch::empty_like(x), dy = torch::empty_like(x), dqkv = torch::empty_like(s[kQkv]);
    const Halves halves(B);
    const GradLayout layout(p);
    auto parts = torch::empty({halves.n, layout.total}, x.options());  // each half's parameter gradients
    for (int64_t h = 0; h < halves.n; ++h)  // the sums start at 0; the products overwrite the weights' parts
      for (int k : {kLn1W, kLn1B, kAttnB, kProjB, kLn2W, kLn2B, kFcB, kFc2B})
        std::memset(W(parts) + h * layout.total + layout.off[k], 0, sizeof(float) * layout.numel[k]);
    at::parallel_for(0, halves.n, 1, [&](int64_t hb, int64_t he) {
      for (int64_t h = hb; h < he; ++h) {
        const int64_t b0 = halves.Begin(h), b1 = halves.Begin(h + 1), r0 = b0 * T, R = (b1 - b0) * T;
        float* g = W(parts) + h * layout.total;
        auto grad = [&](int k) { return g + layout.off[k]; };
        const float* G = F(dout) + r0 * D;
        const std::unique_ptr<float[]> scratch(
            new float[7 * R * D]);  // uninitialised: every use writes first
        float *DM = scratch.get(), *DA = DM + R * D, *DH = DA + 4 * R * D, *DXM = DH + R * D;
        // MLP branch: out = xm + drop(fc2(a) + b), a = act(fc(h2) + b), h2 = LN2(xm)
        Drop(mlp, r0 * D, R * D, G, DM);
        RowProduct(bf16, false, false, R, 4 * D, D, DM, D, F(p[kFc2W]), 4 * D, DA, 4 * D);
        RowProduct(bf16, true, false, D, 4 * D, R, DM, D, F(s[kA]) + r0 * 4 * D, 4 * D, grad(kFc2W), 4 * D);
        ColumnSumsAdd(DM, R, D, grad(kFc2B));
        ActivationBackward(act, F(s[kF]) + r0 * 4 * D, F(s[kA]) + r0 * 4 * D, R * 4 * D, DA);
        RowProduct(bf16, false, false, R, D, 4 * D, DA, 4 * D, F(p[kFcW]), D, DH, D);
        RowProduct(bf16, true, false, 4 * D, D, R, DA, 4 * D, F(s[kH2]) + r0 * D, D, grad(kFcW), D);
        ColumnSumsAdd(DA, R, 4 * D, grad(kFcB));
        std::memcpy(DXM, G, sizeof(float) * R * D);  // the residual path
        LayerNormBackwardRows(DH, F(s[kXm]) + r0 * D, F(s[kMean2]) + r0, F(s[kRstd2]) + r0, F(p[kLn2W]), R, D,
                              true, DXM, grad(kLn2W), grad(kLn2B));
        // Attention branch: xm = x + drop(proj(y) + b), y = attention(qkv), qkv = c_attn(LN1(x))
        float* DO = DM;  // reused: drop(dxm)
        Drop(proj, r0 * D, R * D, DXM, DO);
        RowProduct(bf16, false, false, R, D, D, DO, D, F(p[kProjW]), D, W(dy) + r0 * D, D);
        RowProduct(bf16, true, false, D, D, R, DO, D, F(s[kY]) + r0 * D, D, grad(kProjW), D);
        ColumnSumsAdd(DO, R, D, grad(kProjB));
        AttentionBackwardPairs(F(s[kQkv]), F(s[kProbs]), F(dy), B, T, D, H, attn, b0 * H, b1 * H, W(dqkv));
        const float* DQKV = F(dqkv) + r0 * 3 * D;
        RowProduct(bf16, false, false, R, D, 3 * D, DQKV, 3 * D, F(p[kAttnW]), D, DH, D);
        RowProduct(bf16, true, false, 3 * D, D, R, DQKV, 3 * D, F(s[kH1]) + r0 * D, D, grad(kAttnW), D);
        ColumnSumsAdd(DQKV, R, 3 * D, grad(kAttnB));
        float* DX = W(dx) + r0 * D;
        std::memcpy(DX, DXM, sizeof(float) * R * D);
        LayerNormBackwardRows(DH, F(x) + r0 * D, F(s[kMean1]) + r0, F(s[kRstd1]) + r0, F(p[kLn1W]), R, D,
                              true, DX, grad(kLn1W), grad(kLn1B));
      }
    });
    float* g0 = W(parts);
    for (int64_t h = 1; h < halves.n; ++h) AddTo(g0 + h * layout.total, layout.total, g0);  // fixed order
    torch::autograd::tensor_list result = {dx, torch::Tensor()};
    for (int k = 0; k < kNumParams; ++k)
      result.push_back(parts[0].narrow(0, layout.off[k], layout.numel[k]).view(p[k].sizes()));
    result.push_back(torch::Tensor());  // spec
    return result;
  }
};

}  // namespace

torch::Tensor FusedBlock(const torch::Tensor& x, const torch::Tensor& bias, const BlockParams& p,
                         const BlockSpec& spec) {
  TORCH_CHECK(x.device().is_cpu() && x.scalar_type() == torch::kFloat && x.dim() == 3,
              "FusedBlock: x must be a float CPU tensor [B, T, D]");
  TORCH_CHECK(bias.dim() == 4 && bias.size(1) == 1, "FusedBlock: bias must be [B, 1, T, T]");
  const int64_t D = x.size(2);
  TORCH_CHECK(p[kAttnW].sizes() == at::IntArrayRef({3 * D, D}) &&
                  p[kFcW].sizes() == at::IntArrayRef({4 * D, D}) &&
                  p[kFc2W].sizes() == at::IntArrayRef({D, 4 * D}) && D % spec.heads == 0,
              "FusedBlock: parameter shapes do not match D = ", D);
  return BlockFn::apply(x, bias, at::TensorList(p.data(), p.size()), spec);
}

}  // namespace harmodt::model
