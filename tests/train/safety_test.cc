// Run-folder safety: a diverging run stops at the first non-finite loss or gradient
// norm and keeps its last good checkpoint; checkpoints with non-finite values are refused; one
// trainer per folder; interrupted writes' temporaries are removed; a resume with other settings is
// refused unless the keys are named.
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include "harmodt/core/error.h"
#include "harmodt/core/folder_lock.h"
#include "harmodt/data/synthetic.h"
#include "harmodt/run/loader.h"
#include "harmodt/train/trainer.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::train {
namespace {

using harmodt::testing::TinyRunConfig;

data::Dataset Data() {
  data::SyntheticConfig sc;
  sc.tasks = 3;
  return data::MakeSyntheticDataset(sc);
}

std::string TmpDir(const std::string& name) { return harmodt::testing::FreshTempDir("safety_" + name); }

bool AllFinite(const run::LoadedRun& r) {
  for (const auto& p : r.model->AllParams())
    if (!torch::isfinite(p.tensor).all().item<bool>()) return false;
  return true;
}

TEST(Safety, DivergenceStopsAtTheStepAndKeepsTheLastGoodCheckpoint) {
  const data::Dataset ds = Data();
  const std::string dir = TmpDir("diverge");
  const run::RunConfig good = TinyRunConfig("harmodt-f", 40);
  Trainer(good, ds).Run(dir, false, /*stop_at=*/6);  // a good checkpoint at step 6
  run::RunConfig bad = good;
  bad.train.lr = 1e30;  // the diverging case: no warm-up, no clip
  bad.train.warmup = 1;
  bad.train.grad_clip = 0;
  Trainer t(bad, ds);
  t.AllowChanges({"train.lr", "train.warmup", "train.grad_clip"});
  std::string msg;
  try {
    t.Run(dir, false);
    FAIL() << "a run at lr 1e30 finished";
  } catch (const core::CommandFailed& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("training diverged at step " + std::to_string(t.step()) + ": the "), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("its checkpoint of step 6 is kept"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--allow-change train.lr"), std::string::npos) << msg;
  EXPECT_GT(t.step(), 6);
  EXPECT_LT(t.step(), 40);
  const run::LoadedRun saved = run::LoadRun(dir);
  EXPECT_EQ(saved.header.step, 6);
  EXPECT_TRUE(AllFinite(saved));

  // The run resumes from step 6 with its own settings and trains to the end, as if never diverged.
  Trainer again(good, ds);
  again.Run(dir, false);
  EXPECT_EQ(again.step(), 40);
  Trainer straight(good, ds);
  straight.Run(TmpDir("diverge_straight"), false);
  for (size_t k = 0; k < again.model()->AllParams().size(); ++k)
    EXPECT_TRUE(torch::equal(again.model()->AllParams()[k].tensor, straight.model()->AllParams()[k].tensor));
}

TEST(Safety, OptimizerStepWithNonFiniteGradientChangesNothing) {
  const data::Dataset ds = Data();
  Trainer t(TinyRunConfig("prompt-dt", 4), ds);
  auto& opt = t.optimizer();
  std::vector<torch::Tensor> before;
  for (const auto& p : opt.params()) {
    before.push_back(p.tensor.detach().clone());
    p.tensor.mutable_grad() = torch::ones_like(p.tensor);
  }
  opt.params()[0].tensor.mutable_grad().view(-1)[0] = NAN;
  const int64_t step = opt.step();
  EXPECT_TRUE(std::isnan(opt.Step(nullptr, 1e-2, 0)));
  EXPECT_EQ(opt.step(), step);
  for (size_t k = 0; k < before.size(); ++k) EXPECT_TRUE(torch::equal(before[k], opt.params()[k].tensor));
  for (const auto& m : opt.exp_avg()) EXPECT_EQ(m.abs().sum().item<double>(), 0.0);
}

TEST(Safety, CheckpointWithNonFiniteValuesIsRefusedNamingTheTensor) {
  const data::Dataset ds = Data();
  const std::string dir = TmpDir("nan_ckpt");
  Trainer t(TinyRunConfig("harmodt-f", 4), ds);
  t.Run(dir, false);
  {
    torch::NoGradGuard ng;
    t.model()->AllParams()[1].tensor.view(-1)[3] = INFINITY;
  }
  t.SaveCheckpoint(dir + "/checkpoint");
  const std::string name = t.model()->AllParams()[1].name;
  for (int reader = 0; reader < 2; ++reader) {  // evaluation (whole run) and report (masks only)
    try {
      if (reader == 0)
        run::LoadRun(dir);
      else
        run::LoadMasks(dir);
      FAIL() << reader;
    } catch (const core::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("'" + name + "' has 1 non-finite values"), std::string::npos)
          << e.what();
    }
  }
}

TEST(Safety, OneTrainerPerFolderAndStaleTemporariesRemoved) {
  const data::Dataset ds = Data();
  const std::string dir = TmpDir("lock");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/checkpoint.tmp.123456") << "half a checkpoint";
  std::ofstream(dir + "/notes.txt") << "kept";
  {
    const core::FolderLock held(dir);  // another trainer of this folder
    Trainer t(TinyRunConfig("prompt-dt", 4), ds);
    try {
      t.Run(dir, false);
      FAIL() << "two trainers in one folder";
    } catch (const core::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("in use by another trainer (pid " + std::to_string(::getpid())),
                std::string::npos)
          << e.what();
    }
    EXPECT_TRUE(std::filesystem::exists(dir + "/checkpoint.tmp.123456"));  // untouched while locked
  }
  Trainer t(TinyRunConfig("prompt-dt", 4), ds);
  t.Run(dir, false);  // the lock is free again
  EXPECT_FALSE(std::filesystem::exists(dir + "/checkpoint.tmp.123456"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/notes.txt"));
}

TEST(Safety, ResumeWithOtherSettingsIsRefusedUnlessNamed) {
  const data::Dataset ds = Data();
  const std::string dir = TmpDir("resume");
  Trainer first(TinyRunConfig("harmodt-f", 12), ds);
  first.Run(dir, false, /*stop_at=*/6);
  run::RunConfig c = TinyRunConfig("harmodt-f", 20);  // extend the run, and change the sparsity
  c.masks.sparsity = 0.5;
  c.train.log_every = 2;  // operational: never asked for
  try {
    Trainer(c, ds).Run(dir, false);
    FAIL();
  } catch (const core::UsageError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("masks.sparsity (0.3 -> 0.5)"), std::string::npos) << m;
    EXPECT_NE(m.find("train.steps (12 -> 20)"), std::string::npos) << m;
    EXPECT_EQ(m.find("log_every"), std::string::npos) << m;
  }
  c.masks.sparsity = 0.3;
  Trainer extended(c, ds);
  extended.AllowChanges({"train.steps"});
  extended.Run(dir, false);
  EXPECT_EQ(extended.step(), 20);
}

// checkpoint.best holds the weights of the best periodic evaluation; a resume knows the best score,
// so a worse evaluation after it does not replace the file.
TEST(Safety, BestCheckpointFollowsThePeriodicEvaluation) {
  const data::Dataset ds = Data();
  const std::string dir = TmpDir("best");
  run::RunConfig c = TinyRunConfig("harmodt-r", 8);
  c.train.eval_every = 2;
  const std::map<int64_t, double> scores = {{2, 0.2}, {4, 0.5}, {6, 0.5}, {8, 0.3}};  // a tie at 6
  std::vector<int64_t> evaluated;
  const auto hook = [&](const run::Snapshot& s) {
    evaluated.push_back(s.step);
    return scores.at(s.step);
  };
  Trainer first(c, ds);
  first.SetEvalHook(hook);
  first.Run(dir, false, /*stop_at=*/5);
  const run::Checkpoint at4 = run::Checkpoint::ReadHeader(dir + "/checkpoint.best");
  EXPECT_EQ(at4.step, 4);
  EXPECT_EQ(at4.best_step, 4);
  EXPECT_EQ(run::Checkpoint::ReadHeader(dir + "/checkpoint").best_step, 4)
      << "the last checkpoint knows the best";
  const auto best_bytes = [&] {
    std::ifstream in(dir + "/checkpoint.best", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string before = best_bytes();
  Trainer second(c, ds);  // resumes at step 5: evaluations at 6 (tie) and 8 (worse)
  second.SetEvalHook(hook);
  second.Run(dir, false);
  EXPECT_EQ(evaluated, (std::vector<int64_t>{2, 4, 6, 8}));
  EXPECT_EQ(best_bytes(), before) << "a tie or a worse score after the resume kept step 4's weights";
  const run::Checkpoint last = run::Checkpoint::ReadHeader(dir + "/checkpoint");
  EXPECT_EQ(last.step, 8);
  EXPECT_EQ(last.best_step, 4);
  EXPECT_DOUBLE_EQ(last.best_score, 0.5);
  // The best weights are step 4's, not the final ones.
  run::LoadedRun b = run::LoadRun(dir + "/checkpoint.best"), f = run::LoadRun(dir);
  EXPECT_EQ(b.Snapshot().step, 4);
  EXPECT_FALSE(torch::equal(b.model->AllParams()[0].tensor, f.model->AllParams()[0].tensor));
  // A fresh start in the folder removes the old best checkpoint with the old logs.
  std::filesystem::remove(dir + "/checkpoint");
  Trainer(TinyRunConfig("harmodt-r", 2), ds).Run(dir, false);
  EXPECT_FALSE(std::filesystem::exists(dir + "/checkpoint.best"));
}

}  // namespace
}  // namespace harmodt::train
