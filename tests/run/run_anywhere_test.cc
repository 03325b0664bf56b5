// A run folder works from any working folder: training records its dataset (absolute path, size,
// CRC-32) in DIR/dataset.json; eval, export and render find the dataset beside a moved run, refuse
// a file of the same name with other content, take --prompt-data, and name a mistyped task first.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "harmodt/core/error.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/run/dataset_record.h"
#include "support/cli.h"
#include "support/random_data.h"
#include "support/temp_dir.h"

namespace harmodt::run {
namespace {

namespace fs = std::filesystem;
using harmodt::testing::RunCli;

const std::string kTiny =
    " --quiet --threads 1 --set model.preset=tiny --set model.context=5 --set model.prompt_length=2 "
    "--set model.max_ep_len=64 --set train.batch_size=4 --set train.warmup=5 --set masks.interval=3 ";

// `cmd` run by the harmodt binary from folder `cwd`.
harmodt::testing::CliResult RunIn(const std::string& cwd, const std::string& cmd) {
  return RunCli(cmd, "cd '" + cwd + "' && ");
}

TEST(DatasetRecord, Crc32IsTheStandardOne) {
  const std::string d = harmodt::testing::FreshTempDir("crc", harmodt::testing::Create::kYes);
  std::ofstream(d + "/f") << "123456789";  // the CRC-32 check value
  const DatasetRecord r = DescribeDataset(d + "/f");
  EXPECT_EQ(r.crc32, 0xcbf43926u);
  EXPECT_EQ(r.bytes, 9u);
  EXPECT_TRUE(fs::path(r.path).is_absolute());
  EXPECT_THROW(DescribeDataset(d + "/missing"), core::UsageError);
}

TEST(DatasetRecord, FindsTheDatasetBesideAMovedRunAndChecksItsContent) {
  const std::string d = harmodt::testing::FreshTempDir("find", harmodt::testing::Create::kYes);
  fs::create_directories(d + "/a/run");
  std::ofstream(d + "/a/data.h5") << "first";
  RecordDataset(d + "/a/run", d + "/a/data.h5", false);
  EXPECT_EQ(FindRunDataset(d + "/a/run", "data.h5", ""), d + "/a/data.h5");  // beside, not the cwd
  fs::rename(d + "/a", d + "/b");                                            // the recorded path is gone
  EXPECT_EQ(FindRunDataset(d + "/b/run", "../a/data.h5", ""), d + "/b/data.h5");
  std::ofstream(d + "/b/data.h5") << "other";  // same size, other content: refused
  try {
    FindRunDataset(d + "/b/run", "data.h5", "");
    FAIL() << "found a dataset with other content";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("other content"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--prompt-data"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FindRunDataset(d + "/b/run", "data.h5", d + "/b/data.h5"), d + "/b/data.h5");  // as asked
  EXPECT_THROW(FindRunDataset(d + "/b/run", "data.h5", d + "/nope.h5"), core::UsageError);
}

TEST(RunAnywhere, AMovedRunEvaluatesRendersAndExportsFromAnotherFolder) {
  const std::string d = harmodt::testing::FreshTempDir("cli", harmodt::testing::Create::kYes);
  fs::create_directories(d + "/proj");
  fs::create_directories(d + "/elsewhere");
  data::WriteHdf5(d + "/proj/data.h5", harmodt::testing::RandomCheetahData({0, 3}, 2, 30));
  // Trained from inside the project with a relative dataset path, as the README's demo does.
  auto r = RunIn(d + "/proj", "train --data data.h5 --out run --steps 4 --method harmodt-f" + kTiny);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto rec = nlohmann::json::parse(std::ifstream(d + "/proj/run/dataset.json"));
  EXPECT_EQ(rec["given"], "data.h5");
  EXPECT_EQ(rec["path"], d + "/proj/data.h5");

  fs::rename(d + "/proj", d + "/moved");  // the whole project moves: its absolute path is gone
  const std::string run = d + "/moved/run", out = d + "/elsewhere";
  r = RunIn(out, "eval " + run + " --episodes 1 --max-steps 5 --threads 1 --quiet");
  EXPECT_EQ(r.code, 0) << r.out;
  r = RunIn(out, "export " + run + " --task vel-00 --out p.hdtp --verify 10");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(out + "/p.hdtp"));
  const std::string drive = std::string(HARMODT_BUILD_DIR) + "/drive_policy ";  // the example, no LibTorch
  EXPECT_EQ(std::system(("cd '" + out + "' && " + drive + "p.hdtp 1 > drive.log 2>&1").c_str()), 0);
  const int bad = std::system(("cd '" + out + "' && " + drive + "p.hdtp abc > bad.log 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(bad), 2) << "drive_policy FILE abc ran 0 episodes and passed";
  r = RunIn(out, "envs render --policy " + run +
                     " --task vel-00 --steps 2 --width 32 --height 24 --quiet "
                     "--out clip.png");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(out + "/clip.png"));

  // Only the run folder copied, without its dataset: a clear error, then --prompt-data works.
  fs::create_directories(d + "/lonely");
  fs::copy(run, d + "/lonely/run", fs::copy_options::recursive);
  const std::string lonely = d + "/lonely/run";
  for (const std::string& cmd : {"eval " + lonely + " --episodes 1 --max-steps 5 --quiet",
                                 "export " + lonely + " --task vel-00 --out q.hdtp",
                                 "envs render --policy " + lonely + " --task vel-00 --steps 2 --out c.png"}) {
    r = RunIn(out, cmd);
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.out;
    EXPECT_NE(r.out.find("cannot find its dataset 'data.h5'"), std::string::npos) << cmd << "\n" << r.out;
    EXPECT_NE(r.out.find("--prompt-data"), std::string::npos) << r.out;
    r = RunIn(out, cmd + " --prompt-data " + d + "/moved/data.h5");
    EXPECT_EQ(r.code, 0) << cmd << "\n" << r.out;
  }
  // A mistyped task is reported as such, before any dataset error.
  r = RunIn(out, "export " + lonely + " --task vel-0 --out q.hdtp");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--task 'vel-0'"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("dataset"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace harmodt::run
