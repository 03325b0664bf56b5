#include "harmodt/model/dropout.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include "harmodt/core/rng.h"

namespace harmodt::model {
namespace {

constexpr int64_t kGrain = 1 << 14;

torch::Tensor Apply(const DropPattern& d, const torch::Tensor& x_in) {
  const torch::Tensor x = x_in.contiguous();
  auto y = torch::empty_like(x);
  const float* xs = x.data_ptr<float>();
  float* ys = y.data_ptr<float>();
  at::parallel_for(0, x.numel(), kGrain,
                   [&](int64_t b, int64_t e) { DropApply(d, b, e - b, xs + b, ys + b); });
  return y;
}

// y = x * scale(i); the backward regenerates the same scales from the pattern.
class DropoutFn : public torch::autograd::Function<DropoutFn> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, int64_t seed,
                               int64_t threshold, double keep) {
    DropPattern d;
    d.seed = static_cast<uint64_t>(seed);
    d.threshold = static_cast<uint32_t>(threshold);
    d.keep_scale = static_cast<float>(keep);
    SavePattern(ctx, d);
    return Apply(d, x);
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    return {Apply(SavedPattern(ctx), grads[0]), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

void SavePattern(torch::autograd::AutogradContext* ctx, const DropPattern& d, const std::string& name) {
  ctx->saved_data[name + "_seed"] = static_cast<int64_t>(d.seed);
  ctx->saved_data[name + "_threshold"] = static_cast<int64_t>(d.threshold);
  ctx->saved_data[name + "_keep"] = static_cast<double>(d.keep_scale);
}

DropPattern SavedPattern(torch::autograd::AutogradContext* ctx, const std::string& name) {
  DropPattern d;
  d.seed = static_cast<uint64_t>(ctx->saved_data[name + "_seed"].toInt());
  d.threshold = static_cast<uint32_t>(ctx->saved_data[name + "_threshold"].toInt());
  d.keep_scale = static_cast<float>(ctx->saved_data[name + "_keep"].toDouble());
  return d;
}

DropPattern HashDropout::Next(bool training) {
  if (!training || p_ <= 0.0) return {};
  DropPattern d;
  d.seed = core::DeriveSeed(stream_, site_++);
  d.threshold = static_cast<uint32_t>(p_ * 65536.0 + 0.5);  // drop if the 16-bit draw < threshold
  d.keep_scale = static_cast<float>(1.0 / (1.0 - d.threshold / 65536.0));
  return d;
}

torch::Tensor HashDropout::operator()(const torch::Tensor& x, bool training) {
  if (!training || p_ <= 0.0) return x;
  if (!x.device().is_cpu() || x.scalar_type() != torch::kFloat) {
    ++site_;
    return torch::dropout(x, p_, /*train=*/true);
  }
  const DropPattern d = Next(training);
  return DropoutFn::apply(x, static_cast<int64_t>(d.seed), static_cast<int64_t>(d.threshold),
                          static_cast<double>(d.keep_scale));
}

torch::Tensor HashDropout::ScaleMask(at::IntArrayRef sizes, const torch::TensorOptions& options,
                                     bool training) {
  if (!training || p_ <= 0.0) return torch::Tensor();
  const DropPattern d = Next(training);
  if (!options.device().is_cpu())
    return torch::empty(sizes, options.dtype(torch::kFloat)).bernoulli_(1.0 - p_).div_(1.0 - p_);
  return Materialise(d, sizes);
}

torch::Tensor HashDropout::Materialise(const DropPattern& d, at::IntArrayRef sizes) {
  auto mask = torch::empty(sizes, torch::kFloat);
  float* m = mask.data_ptr<float>();
  at::parallel_for(0, mask.numel(), kGrain, [&](int64_t b, int64_t e) { DropScales(d, b, e - b, m + b); });
  return mask;
}

}  // namespace harmodt::model
