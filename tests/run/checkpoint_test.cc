// The checkpoint schema of run/: the header round-trips, the masks read without a model equal the
// masks of the whole loaded run, checkpoints of the format before the mask layout was stored still
// load, and damaged files are refused naming the file.
#include "harmodt/run/checkpoint.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "harmodt/core/error.h"
#include "harmodt/data/synthetic.h"
#include "harmodt/run/loader.h"
#include "harmodt/run/method.h"
#include "harmodt/train/trainer.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::run {
namespace {

const std::string kOld = std::string(HARMODT_SOURCE_DIR) + "/tests/run/data/v1-harmodt-f";

std::string TrainTiny(const std::string& method, int64_t steps = 8) {
  data::SyntheticConfig sc;
  sc.tasks = 3;
  const auto ds = data::MakeSyntheticDataset(sc);
  const std::string dir = harmodt::testing::FreshTempDir(method);
  train::Trainer(harmodt::testing::TinyRunConfig(method, steps), ds).Run(dir, false);
  return dir;
}

void ExpectSameMasks(const masks::TaskMasks& a, const masks::TaskMasks& b) {
  ASSERT_EQ(a.num_tasks(), b.num_tasks());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.bits(), b.bits());
  ASSERT_EQ(a.layers().size(), b.layers().size());
  for (size_t l = 0; l < a.layers().size(); ++l) {
    EXPECT_EQ(a.layers()[l].name, b.layers()[l].name);
    EXPECT_EQ(a.layers()[l].offset, b.layers()[l].offset);
  }
}

TEST(Checkpoint, HeaderRoundTripsTheRun) {
  const std::string dir = TrainTiny("harmodt-f");
  const Checkpoint h = Checkpoint::ReadHeader(CheckpointFile(dir));
  EXPECT_EQ(h.step, 8);
  EXPECT_EQ(h.optimizer_step, 8);
  EXPECT_EQ(h.cfg.method, "harmodt-f");
  EXPECT_EQ(h.task_names.size(), 3u);
  EXPECT_EQ(h.stats.size(), 3u);
  EXPECT_TRUE(h.masked);
  EXPECT_FALSE(h.mask_layers.empty());
  EXPECT_FALSE(h.rng.empty());
  // Saving the header again with the loaded tensors gives a checkpoint with the same header.
  LoadedRun run = LoadRun(dir);
  std::vector<torch::Tensor> m, v;
  for (const auto& p : run.model->AllParams())
    m.push_back(torch::zeros_like(p.tensor)), v.push_back(m.back());
  const std::string copy = harmodt::testing::FreshTempDir("copy");
  h.Save(copy, {run.model->AllParams(), &m, &v, &run.masks.mutable_bits()});
  const Checkpoint h2 = Checkpoint::ReadHeader(copy);
  EXPECT_EQ(RunConfig(h2.cfg).ToJson(), RunConfig(h.cfg).ToJson());
  EXPECT_EQ(h2.task_names, h.task_names);
  EXPECT_EQ(h2.rng, h.rng);
  ExpectSameMasks(h2.ReadMasks(copy), run.masks);
}

TEST(Checkpoint, MasksWithoutTheModelEqualTheLoadedRun) {
  const std::string dir = TrainTiny("harmodt-f");
  const LoadedRun run = LoadRun(dir);
  Checkpoint h;
  const masks::TaskMasks m = LoadMasks(dir, &h);
  ExpectSameMasks(m, run.masks);
  // The masks moved during training (a mask update at step 6), so this compares real content.
  EXPECT_GT(h.step, h.cfg.masks.interval);
  // Unmasked runs have no masks.
  Checkpoint hp;
  EXPECT_EQ(LoadMasks(TrainTiny("prompt-dt", 2), &hp).num_tasks(), 0);
  EXPECT_FALSE(hp.masked);
}

TEST(Checkpoint, MasksOnlyFileHoldsTheMasksAndNoWeights) {
  const std::string dir = TrainTiny("harmodt-f");
  const LoadedRun run = LoadRun(dir);
  const std::string pub = harmodt::testing::FreshTempDir("published", harmodt::testing::Create::kYes);
  const std::string file = pub + "/" + kMasksFile;
  ASSERT_TRUE(ExportMasks(dir, file));
  // One bit per masked entry and task, no tensors: far smaller than the checkpoint.
  EXPECT_LT(std::filesystem::file_size(file) * 4, std::filesystem::file_size(CheckpointFile(dir)));
  EXPECT_GE(std::filesystem::file_size(file), run.masks.bits().size() * 8);
  // Read back from the file and from a folder that holds it instead of a checkpoint.
  for (const std::string& p : {file, pub}) {
    Checkpoint h;
    ExpectSameMasks(LoadMasks(p, &h), run.masks);
    EXPECT_TRUE(h.masks_only);
    EXPECT_EQ(h.task_names, run.header.task_names);
    EXPECT_EQ(h.step, run.header.step);
  }
  // It is not a checkpoint: loading the weights is refused naming the file.
  try {
    LoadRun(file);
    ADD_FAILURE() << "a masks-only file loaded as a run";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("masks only"), std::string::npos) << e.what();
  }
  // Unmasked runs export nothing; the old format (no layout in the header) exports its layout.
  const std::string none = pub + "/none.ckpt";
  EXPECT_FALSE(ExportMasks(TrainTiny("prompt-dt", 2), none));
  EXPECT_FALSE(std::filesystem::exists(none));
  const std::string old = pub + "/old.ckpt";
  ASSERT_TRUE(ExportMasks(kOld, old));
  ExpectSameMasks(LoadMasks(old), LoadRun(kOld).masks);
}

TEST(Checkpoint, VersionOneCheckpointFromBeforeTheMaskLayoutStillLoads) {
  const Checkpoint h = Checkpoint::ReadHeader(kOld + "/checkpoint");
  EXPECT_TRUE(h.mask_layers.empty());
  EXPECT_THROW(h.ReadMasks(kOld + "/checkpoint"), core::UsageError);
  LoadedRun run = LoadRun(kOld);  // the whole run loads
  EXPECT_EQ(run.header.step, 6);
  Checkpoint h2;
  const masks::TaskMasks m = LoadMasks(kOld, &h2);  // falls back to loading the whole run
  ExpectSameMasks(m, run.masks);
  // The densities and overlaps that the binary which wrote it printed.
  std::ifstream in(kOld + "/masks.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["entries_per_task"].get<int64_t>(), m.size());
  for (int i = 0; i < m.num_tasks(); ++i) {
    EXPECT_DOUBLE_EQ(j["tasks"][h2.task_names[i]]["density"].get<double>(), m.Density(i));
    for (int k = 0; k < m.num_tasks(); ++k)
      EXPECT_DOUBLE_EQ(j["overlap"][i][k].get<double>(), m.Overlap(i, k));
  }
}

TEST(Checkpoint, DamagedFilesAreRefusedNamingTheFile) {
  const std::string dir = TrainTiny("harmodt-r", 2);
  std::ifstream in(CheckpointFile(dir), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto expect_refused = [&](const std::string& content, const std::string& words) {
    const std::string p = harmodt::testing::FreshTempDir("bad");
    std::ofstream(p, std::ios::binary) << content;
    try {
      LoadRun(p);
      ADD_FAILURE() << "accepted: " << words;
    } catch (const core::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  std::string v = bytes;
  v[12] = 9;  // the format version follows the 12-byte magic
  expect_refused(v, "unknown format version 9");
  std::string magic = bytes;
  magic[0] = 'X';
  expect_refused(magic, "not a harmodt checkpoint");
  expect_refused(bytes.substr(0, bytes.size() - 100), "truncated");
}

TEST(MethodSpec, ApplyResolvesConditioningOnce) {
  RunConfig c;
  c.model.prompt_length = 5;
  ParseMethod("mtdt").Apply(c);
  EXPECT_EQ(c.model.prompt_length, 0);
  EXPECT_EQ(c.model.task_embed_dim, kDefaultTaskEmbedDim);
  EXPECT_TRUE(c.model.return_conditioning);
  const nlohmann::json once = c.ToJson();
  ParseMethod("mtdt").Apply(c);
  EXPECT_EQ(c.ToJson(), once);  // idempotent
  ParseMethod("mtbc").Apply(c);
  EXPECT_FALSE(c.model.return_conditioning);
  RunConfig p;
  p.model.task_embed_dim = 16;
  ParseMethod("prompt-dt").Apply(p);
  EXPECT_EQ(p.model.task_embed_dim, 0);
  EXPECT_EQ(p.model.prompt_length, 5);
  EXPECT_EQ(p.sampler.max_ep_len, p.model.max_ep_len);
}

}  // namespace
}  // namespace harmodt::run
