// Checkpoints resume exactly: an interrupted run (with mask updates on both sides of the cut)
// ends with bit-identical parameters and masks to an uninterrupted one. Also: density stays
// constant through real mask updates, and the methods differ where they should.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "harmodt/data/synthetic.h"
#include "harmodt/train/trainer.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::train {
namespace {

run::RunConfig Tiny(const std::string& method, int64_t steps) {
  return harmodt::testing::TinyRunConfig(method, steps);
}

std::string TmpDir(const std::string& name) { return harmodt::testing::FreshTempDir(name); }

void ExpectSameParams(Trainer& a, Trainer& b) {
  const auto& pa = a.model()->AllParams();
  const auto& pb = b.model()->AllParams();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t k = 0; k < pa.size(); ++k) EXPECT_TRUE(torch::equal(pa[k].tensor, pb[k].tensor)) << pa[k].name;
}

TEST(Resume, InterruptedRunIsBitIdenticalToUninterrupted) {
  data::SyntheticConfig sc;
  sc.tasks = 3;
  auto ds = data::MakeSyntheticDataset(sc);
  const std::string full = TmpDir("full"), cut = TmpDir("cut");
  Trainer a(Tiny("harmodt-f", 30), ds);
  a.Run(full, false);

  Trainer b1(Tiny("harmodt-f", 30), ds);  // stops after 14 of 30 steps (two mask updates done)
  b1.Run(cut, false, /*stop_at=*/14);
  EXPECT_EQ(b1.step(), 14);
  run::RunConfig rest = Tiny("harmodt-f", 30);
  Trainer b2(rest, ds);  // new process state, resumes from cut/checkpoint
  b2.Run(cut, false);
  EXPECT_EQ(b2.step(), 30);
  ExpectSameParams(a, b2);
  EXPECT_EQ(a.task_masks().bits(), b2.task_masks().bits());
}

TEST(Resume, MaskUpdatesChangeMasksAndKeepDensity) {
  data::SyntheticConfig sc;
  sc.tasks = 3;
  auto ds = data::MakeSyntheticDataset(sc);
  Trainer t(Tiny("harmodt-f", 24), ds);
  const auto init = t.task_masks().bits();
  std::vector<int64_t> counts;
  for (int i = 0; i < 3; ++i) counts.push_back(t.task_masks().ActiveCount(i));
  t.Run(TmpDir("density"), false);
  EXPECT_NE(t.task_masks().bits(), init);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(t.task_masks().ActiveCount(i), counts[i]);

  Trainer r(Tiny("harmodt-r", 24), ds);  // HarmoDT-R keeps its initial masks
  r.Run(TmpDir("random"), false);
  EXPECT_EQ(r.task_masks().bits(), init);
}

TEST(Resume, SameSeedSameRunDifferentSeedDifferentRun) {
  data::SyntheticConfig sc;
  sc.tasks = 2;
  auto ds = data::MakeSyntheticDataset(sc);
  Trainer a(Tiny("prompt-dt", 8), ds), b(Tiny("prompt-dt", 8), ds);
  a.Run(TmpDir("s1"), false);
  b.Run(TmpDir("s2"), false);
  ExpectSameParams(a, b);
  run::RunConfig c = Tiny("prompt-dt", 8);
  c.train.seed = 1;
  Trainer d(c, ds);
  d.Run(TmpDir("s3"), false);
  EXPECT_FALSE(torch::equal(a.model()->AllParams()[0].tensor, d.model()->AllParams()[0].tensor));
}

}  // namespace
}  // namespace harmodt::train
