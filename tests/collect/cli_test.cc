// Tests of `harmodt collect`: bad flags exit 2 naming the flag; a small scripted run writes
// readable files for several qualities plus the report; two shards and a resume write what one
// process writes.
#include "support/cli.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harmodt/data/hdf5_io.h"
#include "support/curve.h"
#include "support/temp_dir.h"

namespace {

using Result = harmodt::testing::CliResult;

Result RunCollect(const std::string& args) { return harmodt::testing::RunCli("collect " + args); }

std::string TempDir(const std::string& name) {
  return harmodt::testing::FreshTempDir("collect_" + name, harmodt::testing::Create::kYes);
}

TEST(CollectCli, BadFlagsExitTwoNamingTheFlag) {
  std::string d = TempDir("bad");
  struct Case {
    std::string args, needle;
  } cases[] = {
      {"--env nope --quality expert --out " + d + "/a.h5", "nope"},
      {"--env cheetah-vel --quality great --out " + d + "/a.h5", "--quality"},
      {"--env cheetah-vel --quality expert", "--out"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --tasks vel-99", "vel-99"},
      {"--env cheetah-vel --quality expert --out " + d +
           "/a.h5 --episodes-per-task 2 --transitions-per-task 9",
       "--transitions-per-task"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --episodes-per-task -3",
       "--episodes-per-task"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --set sac.nope=1", "sac.nope"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --set sac.gamma=2", "sac.gamma"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --collector ppo", "--collector"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --device tpu", "--device"},
      {"--env cheetah-vel --quality expert,sub-optimal --out " + d + "/a.h5", "{quality}"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --shard 3/2", "--shard 3/2"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --shard 0/2", "--shard 0/2"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --shard 1/2x", "--shard 1/2x"},
      {"--env cheetah-vel --quality expert --out " + d + "/a.h5 --shard 2", "--shard 2"},
  };
  for (const auto& c : cases) {
    Result r = RunCollect(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << "\n" << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(d + "/a.h5"));
  std::filesystem::remove_all(d);
}

TEST(CollectCli, ScriptedRunWritesEveryQuality) {
  std::string d = TempDir("run");
  Result r = RunCollect(
      "--env cheetah-vel --collector scripted --tasks vel-05,vel-30 --episodes-per-task 4 "
      "--prompt-episodes 2 --quality near-optimal,sub-optimal,expert --quiet --out " +
      d + "/cv-{quality}.h5");
  ASSERT_EQ(r.code, 0) << r.out;
  auto near = harmodt::data::ReadHdf5(d + "/cv-near-optimal.h5");
  auto sub = harmodt::data::ReadHdf5(d + "/cv-sub-optimal.h5");
  auto exp = harmodt::data::ReadHdf5(d + "/cv-expert.h5");
  ASSERT_EQ(near.tasks.size(), 2u);
  EXPECT_EQ(near.tasks[1].name, "vel-30");
  EXPECT_EQ(near.quality, "near-optimal");
  EXPECT_EQ(near.collector, "scripted-expert");
  EXPECT_EQ(near.tasks[0].episodes.size(), 4u);
  EXPECT_EQ(sub.tasks[0].episodes.size(), 2u);
  EXPECT_EQ(exp.tasks[0].episodes.size(), 4u);
  EXPECT_EQ(near.tasks[0].prompts.size(), 2u);
  EXPECT_EQ(near.tasks[0].Transitions(), 4 * 200);
  EXPECT_EQ(sub.tasks[0].episodes[1].obs, near.tasks[0].episodes[1].obs);
  std::ifstream rep(d + "/cv-near-optimal.h5.report.json");
  auto j = nlohmann::json::parse(rep);
  EXPECT_EQ(j["tasks"]["vel-05"]["first_half"]["episodes"], 2);
  EXPECT_EQ(j["outputs"]["expert"], d + "/cv-expert.h5");
  EXPECT_FALSE(std::filesystem::exists(d + "/cv-near-optimal.h5.parts"));  // checkpoints dropped at the end
  std::filesystem::remove_all(d);
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// `--shard 1/2` and `--shard 2/2` write parts only; the same command with --resume then writes the
// bytes of a collection in one process, and the same learning curve but for wall-clock fields.
TEST(CollectCli, TwoShardsThenResumeWriteWhatOneProcessWrites) {
  const std::string d = TempDir("shards");
  const std::string args =
      "--env cheetah-vel --collector sac --tasks vel-00,vel-01,vel-03 --quality near-optimal "
      "--transitions-per-task 400 --num-envs 2 --set sac.hidden=16 --set sac.batch_size=16 --set "
      "sac.random_steps=200 --set sac.update_after=100 --seed 3 --quiet --out ";
  Result r = RunCollect(args + d + "/one-{quality}.h5");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* k : {"2/2", "1/2"}) {
    r = RunCollect(args + d + "/two-{quality}.h5 --shard " + k);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_FALSE(std::filesystem::exists(d + "/two-near-optimal.h5")) << k;
    EXPECT_FALSE(std::filesystem::exists(d + "/two-near-optimal.h5.curve.jsonl")) << k;
  }
  EXPECT_TRUE(std::filesystem::exists(d + "/two-near-optimal.h5.parts/vel-01.curve.jsonl"));
  r = RunCollect(args + d + "/two-{quality}.h5 --resume");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(Slurp(d + "/one-near-optimal.h5"), Slurp(d + "/two-near-optimal.h5"));
  const auto curve = harmodt::testing::CurveWithoutTimes(d + "/one-near-optimal.h5.curve.jsonl");
  ASSERT_FALSE(curve.empty());
  EXPECT_EQ(curve, harmodt::testing::CurveWithoutTimes(d + "/two-near-optimal.h5.curve.jsonl"));
  EXPECT_FALSE(std::filesystem::exists(d + "/two-near-optimal.h5.parts"));
}

}  // namespace
