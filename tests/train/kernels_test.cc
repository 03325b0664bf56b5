// The fused CPU block against LibTorch's ops inside training (train.kernels = fused | libtorch): 100
// steps of every method from the same start, with the masks fixed (no update in the run, so that a
// near-tie in a selection cannot branch the two runs). The parameters and both AdamW moments agree
// to float tolerance, and entries that no task's mask holds stay bit-identical to their start (and
// their moments 0) on the fused path. The same for the fused path in bf16 (train.precision = bf16)
// against fp32, to a wider tolerance.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstring>
#include <string>
#include <vector>

#include "harmodt/model/bf16_gemm.h"
#include "harmodt/train/trainer.h"
#include "support/cpu.h"
#include "support/tiny_run.h"

namespace harmodt::train {
namespace {

struct State {
  std::vector<torch::Tensor> params, m, v;
};

State Snapshot(Trainer& tr) {
  State s;
  for (const auto& p : tr.model()->AllParams()) s.params.push_back(p.tensor.detach().clone());
  for (const auto& m : tr.optimizer().exp_avg()) s.m.push_back(m.clone());
  for (const auto& v : tr.optimizer().exp_avg_sq()) s.v.push_back(v.clone());
  return s;
}

run::RunConfig Config(const std::string& method, const std::string& kernels,
                      const std::string& precision = "fp32") {
  run::RunConfig c = harmodt::testing::TinyRunConfig(method, 100);
  c.masks.interval = 1000;  // fixed masks over the 100 steps
  c.model.dropout = 0.1;
  c.train.kernels = kernels;
  c.train.precision = precision;
  return c;
}

// max |a - b| / (1 + max |b|) over a list of tensors.
double RelativeGap(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i)
    worst =
        std::max(worst, (a[i] - b[i]).abs().max().item<double>() / (1.0 + b[i].abs().max().item<double>()));
  return worst;
}

// On a masked method: every entry that no task's mask holds is bit-identical to its start, its moments 0.
void ExpectOutsideTheMasksUnchanged(Trainer& run, const State& start, const State& a) {
  const auto& set = *run.masked_set();
  const auto& masks = run.task_masks();
  int64_t outside = 0;
  for (size_t l = 0; l < set.layers().size(); ++l) {
    const auto& L = set.layers()[l];
    const torch::Tensor now = a.params[l].view({-1}), was = start.params[l].view({-1});
    const float *pn = now.data_ptr<float>(), *pw = was.data_ptr<float>();
    const float *m = a.m[l].view({-1}).data_ptr<float>(), *v = a.v[l].view({-1}).data_ptr<float>();
    for (int64_t j = 0; j < L.numel; ++j) {
      bool held = false;
      for (int i = 0; i < masks.num_tasks() && !held; ++i) held = masks.Get(i, L.offset + j);
      if (held) continue;
      ++outside;
      ASSERT_EQ(std::memcmp(pn + j, pw + j, sizeof(float)), 0) << L.name << "[" << j << "]";
      ASSERT_EQ(m[j], 0.0f) << L.name << "[" << j << "]";
      ASSERT_EQ(v[j], 0.0f) << L.name << "[" << j << "]";
    }
  }
  EXPECT_GT(outside, 0);
}

// 100 steps of `a` and `b` from the same start: each parameter within `tolerance` of how far `b`
// moved it, the moments within `moment_tolerance` of their size, and, on a masked method, every entry that no
// task's mask holds bit-identical to its start on `a`, its moments 0. Returns the two runs' mean
// losses over the last 20 steps.
std::pair<double, double> ExpectHundredStepsAgree(Trainer& a_run, Trainer& b_run, double tolerance,
                                                  double moment_tolerance) {
  const State start = Snapshot(a_run);
  double a_loss = 0, b_loss = 0;
  for (int64_t t = 0; t < 100; ++t) {
    const double la = a_run.TrainStep(static_cast<int>(t % 3)), lb = b_run.TrainStep(static_cast<int>(t % 3));
    if (t >= 80) a_loss += la / 20, b_loss += lb / 20;
  }
  const State a = Snapshot(a_run), b = Snapshot(b_run);
  for (size_t i = 0; i < a.params.size(); ++i) {
    const std::string& name = a_run.model()->AllParams()[i].name;
    const double moved = (b.params[i] - start.params[i]).norm().item<double>();
    EXPECT_LE((a.params[i] - b.params[i]).norm().item<double>(), tolerance * moved + 1e-6) << name;
  }
  for (size_t i = 0; i < a.m.size(); ++i) {
    EXPECT_LE((a.m[i] - b.m[i]).norm().item<double>(), moment_tolerance * b.m[i].norm().item<double>() + 1e-9)
        << i;
    EXPECT_LE((a.v[i] - b.v[i]).norm().item<double>(),
              moment_tolerance * b.v[i].norm().item<double>() + 1e-12)
        << i;
  }
  EXPECT_GT(RelativeGap(a.params, start.params), 1e-3);  // the runs did train
  if (a_run.masked_set() != nullptr) ExpectOutsideTheMasksUnchanged(a_run, start, a);
  return {a_loss, b_loss};
}

class KernelsAgree : public ::testing::TestWithParam<const char*> {};

TEST_P(KernelsAgree, HundredStepsMatchTheLibTorchPath) {
  const std::string method = GetParam();
  const data::Dataset ds = harmodt::testing::SyntheticTasks(3);
  Trainer fused(Config(method, "fused"), ds), ref(Config(method, "libtorch"), ds);
  // A ReLU input within rounding of 0 can go either way on the two paths, so the runs drift apart by
  // about 1e-3 of the movement over 100 steps; a wrong gradient or dropout site drifts by O(1).
  ExpectHundredStepsAgree(fused, ref, 1e-2, 1e-2);
}

// train.precision = bf16 against fp32 on the fused path. One step's gradients agree to bf16's
// rounding (tests/model/block_test.cc); over 100 Adam steps the runs then drift apart as any two
// trajectories do (a coordinate whose gradient is near 0 moves by the learning rate either way): 0.14
// to 0.32 of the movement for the parameters here, up to 0.49 of the first moments' size. So the
// bound is half the movement (a tensor whose gradient were lost or of the wrong sign would be 1 to 2
// away), the moments within their own size, the same loss within 5% over the last 20 steps, and the
// entries outside every mask bit-identical, as on fp32.
TEST_P(KernelsAgree, HundredBf16StepsTrainAsFp32) {
  HARMODT_SKIP_WITHOUT_BF16();
  const std::string method = GetParam();
  const data::Dataset ds = harmodt::testing::SyntheticTasks(3);
  Trainer bf16(Config(method, "fused", "bf16"), ds), fp32(Config(method, "fused"), ds);
  const auto [bf16_loss, fp32_loss] = ExpectHundredStepsAgree(bf16, fp32, 0.5, 1.0);
  EXPECT_NEAR(bf16_loss, fp32_loss, 0.05 * fp32_loss);
}

INSTANTIATE_TEST_SUITE_P(EveryMethod, KernelsAgree,
                         ::testing::Values("harmodt-r", "harmodt-m", "harmodt-f", "harmodt-s", "prompt-dt",
                                           "mtdt", "mtbc"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

}  // namespace
}  // namespace harmodt::train
