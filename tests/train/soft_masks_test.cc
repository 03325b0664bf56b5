// harmodt-s end to end: it starts from HarmoDT-R's ERK masks exactly, its mask updates give tasks
// soft values and different effective densities, an interrupted run resumes bit-identically
// (weights, bits and values), and the checkpoint, the masks-only file and the loaded run all carry
// the same soft values.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "harmodt/data/synthetic.h"
#include "harmodt/run/loader.h"
#include "harmodt/train/trainer.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::train {
namespace {

run::RunConfig Soft(int64_t steps) {
  run::RunConfig c = harmodt::testing::TinyRunConfig("harmodt-s", steps);
  c.masks.score = "normalized";
  return c;
}

TEST(SoftMaskRun, StartsAsHarmoDTRAndItsUpdatesMakeSoftPerTaskMasks) {
  const data::Dataset ds = harmodt::testing::SyntheticTasks(3);
  Trainer r(harmodt::testing::TinyRunConfig("harmodt-r", 24), ds);
  Trainer s(Soft(24), ds);
  ASSERT_TRUE(s.task_masks().soft());
  EXPECT_EQ(s.task_masks().bits(), r.task_masks().bits());  // the same ERK draw
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(s.task_masks().SoftDensity(i), r.task_masks().Density(i));
  s.Run(harmodt::testing::FreshTempDir("soft-run"), false);
  int64_t soft = 0;
  std::vector<double> density;
  for (int i = 0; i < 3; ++i) {
    soft += s.task_masks().SoftCount(i);
    density.push_back(s.task_masks().SoftDensity(i));
    EXPECT_LT(density.back(), s.task_masks().Density(i) + 1e-12);  // m <= 1 on the support
    for (int64_t j = 0; j < s.task_masks().size(); ++j) {
      const float v = s.task_masks().values(i)[j];
      ASSERT_TRUE(v >= 0.0f && v <= 1.0f);
      if (!s.task_masks().Get(i, j)) {
        ASSERT_EQ(v, 0.0f) << "a value outside the support";
      }
    }
  }
  EXPECT_GT(soft, 0);
  EXPECT_TRUE(density[0] != density[1] || density[1] != density[2]) << "every task kept the same density";
}

TEST(SoftMaskRun, InterruptedRunIsBitIdenticalAndEveryReaderSeesTheValues) {
  const data::Dataset ds = harmodt::testing::SyntheticTasks(3);
  const std::string full = harmodt::testing::FreshTempDir("soft-full"),
                    cut = harmodt::testing::FreshTempDir("soft-cut");
  Trainer a(Soft(30), ds);
  a.Run(full, false);
  Trainer b1(Soft(30), ds);
  b1.Run(cut, false, /*stop_at=*/14);  // two updates before the cut, two after
  Trainer b2(Soft(30), ds);
  b2.Run(cut, false);
  EXPECT_EQ(b2.step(), 30);
  const auto& pa = a.model()->AllParams();
  const auto& pb = b2.model()->AllParams();
  for (size_t k = 0; k < pa.size(); ++k) EXPECT_TRUE(torch::equal(pa[k].tensor, pb[k].tensor)) << pa[k].name;
  EXPECT_EQ(a.task_masks().bits(), b2.task_masks().bits());
  EXPECT_EQ(a.task_masks().all_values(), b2.task_masks().all_values());

  run::LoadedRun loaded = run::LoadRun(full);
  ASSERT_TRUE(loaded.masks.soft());
  EXPECT_EQ(loaded.masks.all_values(), a.task_masks().all_values());
  EXPECT_EQ(run::LoadMasks(full).all_values(), a.task_masks().all_values());
  const std::string file = full + "/exported.masks";
  ASSERT_TRUE(run::ExportMasks(full, file));
  const masks::TaskMasks again = run::LoadMasks(file);
  EXPECT_EQ(again.bits(), a.task_masks().bits());
  EXPECT_EQ(again.all_values(), a.task_masks().all_values());
}

}  // namespace
}  // namespace harmodt::train
