#include "harmodt/model/dropout.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include "harmodt/core/rng.h"

namespace harmodt::model {

torch::Tensor HashDropout::operator()(const torch::Tensor& x, bool training) {
  if (!training || p_ <= 0.0) return x;
  if (!x.device().is_cpu()) {
    ++site_;
    return torch::dropout(x, p_, /*train=*/true);
  }
  return x * ScaleMask(x.sizes(), x.options(), training);
}

torch::Tensor HashDropout::ScaleMask(at::IntArrayRef sizes, const torch::TensorOptions& options,
                                     bool training) {
  if (!training || p_ <= 0.0) return torch::Tensor();
  const uint64_t site_seed = core::DeriveSeed(stream_, site_++);
  if (!options.device().is_cpu())
    return torch::empty(sizes, options.dtype(torch::kFloat)).bernoulli_(1.0 - p_).div_(1.0 - p_);
  auto scale_mask = torch::empty(sizes, options.dtype(torch::kFloat));
  float* m = scale_mask.data_ptr<float>();
  const int64_t n = scale_mask.numel();
  const uint32_t threshold = static_cast<uint32_t>(p_ * 65536.0 + 0.5);  // drop if 16-bit draw < threshold
  const float keep_scale = static_cast<float>(1.0 / (1.0 - threshold / 65536.0));
  // Each 64-bit hash yields four 16-bit draws; chunks of 4 elements are independent.
  const int64_t chunks = (n + 3) / 4;
  at::parallel_for(0, chunks, 4096, [&](int64_t b, int64_t e) {
    for (int64_t c = b; c < e; ++c) {
      uint64_t h = core::Mix64(site_seed ^ (static_cast<uint64_t>(c) * 0x9E3779B97F4A7C15ull));
      for (int k = 0; k < 4; ++k) {
        int64_t i = c * 4 + k;
        if (i >= n) break;
        uint32_t draw = static_cast<uint32_t>((h >> (16 * k)) & 0xFFFF);
        m[i] = draw < threshold ? 0.0f : keep_scale;
      }
    }
  });
  return scale_mask;
}

}  // namespace harmodt::model
