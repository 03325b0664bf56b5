// The SAC collection report (report/collection.h): the binned mean and band over tasks and the
// per-task summary on a hand-made curve file, and the errors on bad files.
#include "harmodt/report/collection.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "harmodt/core/error.h"
#include "harmodt/report/plot.h"
#include "support/cli.h"
#include "support/temp_dir.h"

namespace harmodt::report {
namespace {

std::string Write(const std::string& dir, const std::string& text) {
  const std::string p = dir + "/run.h5.curve.jsonl";
  std::ofstream(p) << text;
  return p;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string Ep(const char* task, double steps, double ret) {
  return fmt::format("{{\"task\":\"{}\",\"env_steps\":{},\"charts/episode_return\":{},\"episode\":0}}\n",
                     task, steps, ret);
}

TEST(Collection, MeanAndBandOverTasksByBin) {
  const std::string dir = testing::FreshTempDir("c", testing::Create::kYes);
  // Two tasks, 400 steps each; 2 bins of 200 steps. a: episodes ending at 100, 200 (bin 0), 300,
  // 400 (bin 1); b: only at 200 (bin 0) and 400 (bin 1).
  const std::string p = Write(dir, Ep("a", 100, -10) + Ep("a", 200, -6) + Ep("b", 200, -20) +
                                       Ep("a", 300, -4) + "\n" + Ep("a", 400, -2) + Ep("b", 400, -8));
  const CollectionCurves c = ReadCollectionCurves(p);
  ASSERT_EQ(c.tasks, (std::vector<std::string>{"a", "b"}));
  const Series s = MeanOverTasks(c, 2);
  ASSERT_EQ(s.points.size(), 2u);
  // bin 0: a = mean(-10, -6) = -8, b = -20 -> mean -14, band [-20, -8]
  EXPECT_DOUBLE_EQ(s.points[0].first, 200);
  EXPECT_DOUBLE_EQ(s.points[0].second, -14);
  EXPECT_DOUBLE_EQ(s.lo[0], -20);
  EXPECT_DOUBLE_EQ(s.hi[0], -8);
  // bin 1: a = mean(-4, -2) = -3, b = -8 -> mean -5.5, band [-8, -3]
  EXPECT_DOUBLE_EQ(s.points[1].first, 400);
  EXPECT_DOUBLE_EQ(s.points[1].second, -5.5);
  EXPECT_DOUBLE_EQ(s.lo[1], -8);
  EXPECT_DOUBLE_EQ(s.hi[1], -3);
  // 4 bins of 100: b has no episode in bins 0 and 2, which then hold a alone.
  const Series f = MeanOverTasks(c, 4);
  ASSERT_EQ(f.points.size(), 4u);
  EXPECT_DOUBLE_EQ(f.points[0].second, -10);
  EXPECT_DOUBLE_EQ(f.lo[0], -10);
  EXPECT_DOUBLE_EQ(f.points[1].second, -13);  // a -6, b -20
  EXPECT_DOUBLE_EQ(f.points[2].second, -4);

  const std::vector<TaskSummary> t = SummarizeTasks(c);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].episodes, 4);
  EXPECT_DOUBLE_EQ(t[0].first, -10);
  EXPECT_DOUBLE_EQ(t[0].last, -2);  // the last 10% of 4 episodes is the last one
  EXPECT_DOUBLE_EQ(t[0].best, -2);
  EXPECT_DOUBLE_EQ(t[0].env_steps, 400);
  EXPECT_DOUBLE_EQ(t[1].first, -20);
  EXPECT_DOUBLE_EQ(t[1].best, -8);
}

TEST(Collection, ReportWritesTheFigureAndTable) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string dir = testing::FreshTempDir("c", testing::Create::kYes);
  const std::string p = Write(dir, Ep("vel-00", 200, -150) + Ep("vel-00", 400, -90) + Ep("vel-01", 400, -70));
  const std::string md = WriteCollectionReport(ReadCollectionCurves(p), dir + "/out", "sac_run");
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/sac_run.png"));
  std::ifstream in(md);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| vel-00 | 2 | 400 | -150.00 | -90.00 | -90.00 |"), std::string::npos) << text;
  EXPECT_NE(text.find("| vel-01 | 1 | 400 | -70.00 | -70.00 | -70.00 |"), std::string::npos) << text;
}

// One episode line with reward terms.
std::string EpTerms(const char* task, double steps, double ret, const std::string& terms) {
  return fmt::format("{{\"task\":\"{}\",\"env_steps\":{},\"charts/episode_return\":{},{}}}\n", task, steps,
                     ret, terms);
}

TEST(Collection, RewardTermsOverTheLastTenthOfEachTask) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string dir = testing::FreshTempDir("c", testing::Create::kYes);
  // dir-00: 20 episodes, forward_reward = episode index / 10, so the last 10% (episodes 18 and 19)
  // average 1.85; ctrl_cost only on the last episode (0.4). dir-01: one episode, no ctrl_cost.
  std::string text;
  for (int e = 0; e < 20; ++e)
    text += EpTerms(
        "dir-00", 200.0 * (e + 1), e,
        fmt::format("\"terms/forward_reward\":{}{}", e / 10.0, e == 19 ? ",\"terms/ctrl_cost\":0.4" : ""));
  text += EpTerms("dir-01", 200, 5, "\"terms/forward_reward\":-0.25,\"terms/name\":\"not a number\"");
  const CollectionCurves c = ReadCollectionCurves(Write(dir, text));
  const std::vector<TaskSummary> t = SummarizeTasks(c);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t[0].last_terms.at("forward_reward"), (1.8 + 1.9) / 2);
  EXPECT_DOUBLE_EQ(t[0].last_terms.at("ctrl_cost"), 0.4);  // the mean over the episodes that have it
  EXPECT_EQ(t[1].last_terms.size(), 1u);
  EXPECT_DOUBLE_EQ(t[1].last_terms.at("forward_reward"), -0.25);
  const std::string md = WriteCollectionReport(c, dir + "/out", "sac_run");
  std::ifstream in(md);
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(out.find("| task | ctrl_cost | forward_reward |"), std::string::npos) << out;
  EXPECT_NE(out.find("| dir-00 | 0.400 | 1.850 |"), std::string::npos) << out;
  EXPECT_NE(out.find("| dir-01 | - | -0.250 |"), std::string::npos) << out;
}

TEST(Collection, FinalPoliciesComeFromTheCollectionsReport) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string dir = testing::FreshTempDir("c", testing::Create::kYes);
  const std::string curve = Write(dir, Ep("dir-00", 200, 10) + Ep("dir-01", 200, 20) + Ep("dir-02", 200, 30));
  // Without the report there is no final-policy table.
  CollectionCurves c = ReadCollectionCurves(curve);
  EXPECT_TRUE(c.final_policy.empty());
  EXPECT_EQ(ReadFile(WriteCollectionReport(c, dir + "/a", "sac_run")).find("final policy"),
            std::string::npos);
  // The report as `collect` writes it: dir-00 walks, dir-01 has no terms, dir-02 is not in it, and a
  // task the curve lacks is ignored.
  std::ofstream(dir + "/run.h5.report.json") << R"({"collector": "sac", "tasks": {
      "dir-00": {"final_policy": {"episodes": 5, "mean_return": 235.71863},
                 "final_terms": {"forward_reward": 0.5581, "ctrl_cost": 0.25, "goal": "x"}},
      "dir-01": {"final_policy": {"episodes": 5, "mean_return": -3.5}},
      "dir-99": {"final_policy": {"episodes": 1, "mean_return": 1}}}})";
  c = ReadCollectionCurves(curve);
  EXPECT_EQ(c.report, dir + "/run.h5.report.json");
  ASSERT_EQ(c.final_policy.size(), 2u);
  EXPECT_EQ(c.final_policy.at("dir-00").episodes, 5);
  EXPECT_DOUBLE_EQ(c.final_policy.at("dir-00").mean_return, 235.71863);
  EXPECT_EQ(c.final_policy.at("dir-00").terms.size(), 2u);  // the non-numeric "goal" is left out
  EXPECT_DOUBLE_EQ(c.final_policy.at("dir-00").terms.at("forward_reward"), 0.5581);
  const std::string md = ReadFile(WriteCollectionReport(c, dir + "/b", "sac_run"));
  EXPECT_NE(
      md.find("| task | episodes | mean return | ctrl_cost | forward_reward |\n|---|---|---|---|---|\n"),
      std::string::npos)
      << md;
  EXPECT_NE(md.find("| dir-00 | 5 | 235.72 | 0.250 | 0.558 |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| dir-01 | 5 | -3.50 | - | - |\n"), std::string::npos) << md;
  const size_t final_table = md.find("the final policy");
  ASSERT_NE(final_table, std::string::npos) << md;
  EXPECT_EQ(md.find("| dir-02 |", final_table), std::string::npos) << md;  // not in the report
  EXPECT_EQ(md.find("dir-99"), std::string::npos) << md;

  // A report that is not a collection report, or a task without its final policy, names the file.
  for (const char* bad : {"[1, 2]", "{\"tasks\": {\"dir-00\": {\"final_terms\": {}}}}", "{\"tasks\": 3"}) {
    std::ofstream(dir + "/run.h5.report.json") << bad;
    try {
      ReadCollectionCurves(curve);
      FAIL() << "no error for " << bad;
    } catch (const core::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("run.h5.report.json"), std::string::npos) << e.what();
    }
  }
}

TEST(Collection, BadFilesNameTheFileAndLine) {
  const std::string dir = testing::FreshTempDir("c", testing::Create::kYes);
  try {
    ReadCollectionCurves(Write(dir, Ep("a", 1, 2) + "{\"task\":\"a\"}\n"));
    FAIL() << "no error";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("run.h5.curve.jsonl' line 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadCollectionCurves(Write(dir, "\n")), core::UsageError);  // no episode
  EXPECT_THROW(ReadCollectionCurves(dir + "/missing.jsonl"), core::UsageError);
}

TEST(Collection, CommandWritesOneReportPerFile) {
  const std::string dir = testing::FreshTempDir("c", testing::Create::kYes);
  const std::string p = Write(dir, Ep("vel-00", 200, -150) + Ep("vel-00", 400, -90));
  const testing::CliResult ok = testing::RunCli("report --collection " + p + " --out " + dir + "/out");
  ASSERT_EQ(ok.code, 0) << ok.out;
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/sac_run.md")) << ok.out;  // run.h5.curve.jsonl -> sac_run
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/sac_run.png")) << ok.out;
  const testing::CliResult none = testing::RunCli("report --out " + dir + "/out");
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.out.find("--collection"), std::string::npos) << none.out;
  const testing::CliResult bad =
      testing::RunCli("report --collection " + dir + "/nope.jsonl --out " + dir + "/out");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("nope.jsonl"), std::string::npos) << bad.out;
}

}  // namespace
}  // namespace harmodt::report
