// Tests of the collectors on the point family: dataset shape and quality split, prompts,
// the curriculum's rising success, and determinism under the seed (and under task subsets).
#include "harmodt/collect/collector.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "harmodt/core/error.h"
#include "harmodt/envs/env.h"
#include "point_env.h"
#include "support/curve.h"

namespace harmodt::collect {
namespace {

CollectConfig ScriptedConfig(int64_t episodes) {
  CollectConfig cfg;
  cfg.episodes_per_task = episodes;
  cfg.expert_episodes = 7;
  cfg.prompt_episodes = 3;
  cfg.seed = 5;
  cfg.progress = false;
  return cfg;
}

CollectConfig TinySacConfig() {
  CollectConfig cfg;
  cfg.transitions_per_task = 600;
  cfg.expert_episodes = 2;
  cfg.prompt_episodes = 2;
  cfg.num_envs = 3;
  cfg.seed = 9;
  cfg.progress = false;
  cfg.sac.hidden = 16;
  cfg.sac.random_steps = 200;
  cfg.sac.update_after = 100;
  cfg.sac.batch_size = 16;
  return cfg;
}

bool SameEpisodes(const std::vector<data::Episode>& a, const std::vector<data::Episode>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].obs != b[i].obs || a[i].actions != b[i].actions || a[i].rewards != b[i].rewards ||
        a[i].terminals != b[i].terminals || a[i].truncations != b[i].truncations) {
      return false;
    }
  }
  return true;
}

TEST(Curriculum, ScaleGoesFromOneToZero) {
  CurriculumConfig c;
  c.anneal_end = 0.5;
  EXPECT_DOUBLE_EQ(c.Scale(0, 101), 1.0);
  EXPECT_DOUBLE_EQ(c.Scale(25, 101), 0.5);
  EXPECT_DOUBLE_EQ(c.Scale(50, 101), 0.0);
  EXPECT_DOUBLE_EQ(c.Scale(100, 101), 0.0);
}

TEST(Curriculum, LearningCurveCompetenceIsALogistic) {
  CurriculumConfig c;                               // midpoint 1/3, steepness 12
  EXPECT_NEAR(c.Competence(100, 301), 0.5, 1e-12);  // x = 1/3
  EXPECT_NEAR(c.Competence(0, 301), 1.0 / (1.0 + std::exp(4.0)), 1e-12);
  EXPECT_NEAR(c.Competence(300, 301), 1.0 / (1.0 + std::exp(-8.0)), 1e-12);
  for (int e = 1; e < 301; ++e) EXPECT_GT(c.Competence(e, 301), c.Competence(e - 1, 301));
  // A competent episode: expert with little noise; otherwise the scale is drawn in (1 - c, 1].
  const auto comp = c.Noise(300, 301, /*u_competent=*/0.0, /*u_scale=*/0.5);
  EXPECT_TRUE(comp.competent);
  EXPECT_EQ(comp.p_random, 0.0);
  EXPECT_NEAR(comp.sigma, c.competent_noise * (1 - c.Competence(300, 301)), 1e-12);
  const auto explore = c.Noise(100, 301, /*u_competent=*/0.9, /*u_scale=*/0.5);
  EXPECT_FALSE(explore.competent);
  EXPECT_NEAR(explore.p_random, 0.75, 1e-12);  // s = 1 - 0.5 * 0.5
  EXPECT_NEAR(explore.sigma, 0.75, 1e-12);
  // The anneal shape ignores the draws.
  c.shape = "anneal";
  EXPECT_DOUBLE_EQ(c.Noise(0, 101, 0.0, 0.0).p_random, 1.0);
  EXPECT_DOUBLE_EQ(c.Noise(100, 101, 0.0, 0.0).sigma, 0.0);
  c.shape = "linear";
  EXPECT_THROW(c.Validate(), core::UsageError);
}

// The learning-curve data on real MT10 tasks: the sub-optimal half (first half of the run) has
// successful and failed episodes on every task, within the 20-60% band the study targets, and
// returns from near random to near expert; the second half is better.
TEST(ScriptedCollector, LearningCurveHalvesOnMt10) {
  const envs::Family& fam = envs::FindFamily("mt10");
  CollectConfig cfg;
  cfg.episodes_per_task = 40;
  cfg.prompt_episodes = 1;
  cfg.seed = 0;
  cfg.progress = false;
  cfg.tasks = {"reach", "drawer-close"};
  for (const auto& c : CollectFamily(fam, CollectorKind::kScripted, cfg)) {
    const auto& first = c.report.first_half;
    SCOPED_TRACE(c.report.task);
    EXPECT_GE(first.success_rate, 0.2);
    EXPECT_LE(first.success_rate, 0.6);
    EXPECT_GT(c.report.second_half.success_rate, first.success_rate);
    EXPECT_LT(first.min_return, 0.5 * first.max_return);  // random-like and expert-like episodes
  }
}

TEST(ScriptedCollector, SuccessRisesOverTheFile) {
  envs::Family fam = testing::PointFamily(true);
  CollectConfig cfg = ScriptedConfig(100);
  cfg.curriculum.shape = "anneal";
  TaskCollection c = CollectTask(fam, 0, CollectorKind::kScripted, cfg);
  const auto& eps = c.run.episodes;
  ASSERT_EQ(eps.size(), 100u);
  SliceStats first10 = ComputeSliceStats(eps, 0, 10), last20 = ComputeSliceStats(eps, 80, 100);
  EXPECT_LT(c.report.first_half.success_rate, c.report.second_half.success_rate);
  EXPECT_LT(c.report.first_half.mean_return, c.report.second_half.mean_return);
  EXPECT_LE(first10.success_rate, 0.5);
  EXPECT_GE(last20.success_rate, 0.95);  // noise is zero after 80% of the episodes
  EXPECT_DOUBLE_EQ(c.report.final_policy.success_rate, 1.0);
  EXPECT_EQ(c.expert.size(), 7u);
}

// One bar for the whole job: its total is every task's episodes, so the ETA covers the job, and its
// metrics name the task in progress.
TEST(Collector, ProgressCountsTheWholeJob) {
  envs::Family fam = testing::PointFamily(true);
  CollectConfig cfg = ScriptedConfig(6);
  cfg.progress = true;
  EXPECT_EQ(TaskUnits(fam, CollectorKind::kScripted, cfg), 6);
  ::testing::internal::CaptureStderr();
  CollectFamily(fam, CollectorKind::kScripted, cfg);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("collect point (2 tasks)"), std::string::npos) << err;
  EXPECT_NE(err.find("12/12"), std::string::npos) << "2 tasks x 6 episodes: " << err;
  EXPECT_NE(err.find("task 2/2 left done"), std::string::npos) << err;
  EXPECT_EQ(err.find("6/6"), std::string::npos) << "no per-task bar inside the job's: " << err;
}

TEST(Collector, QualitiesSplitTheRunAndShareThePrompts) {
  envs::Family fam = testing::PointFamily(true);
  CollectConfig cfg = ScriptedConfig(11);
  auto tasks = CollectFamily(fam, CollectorKind::kScripted, cfg);
  ASSERT_EQ(tasks.size(), 2u);
  auto near = AssembleDataset(fam, tasks, Quality::kNearOptimal, CollectorKind::kScripted, cfg.seed);
  auto sub = AssembleDataset(fam, tasks, Quality::kSubOptimal, CollectorKind::kScripted, cfg.seed);
  auto exp = AssembleDataset(fam, tasks, Quality::kExpert, CollectorKind::kScripted, cfg.seed);
  for (const auto* ds : {&near, &sub, &exp}) {
    EXPECT_NO_THROW(ds->Validate("test"));
    EXPECT_EQ(ds->family, "point");
    EXPECT_EQ(ds->collector, "scripted-expert");
    EXPECT_EQ(ds->obs_dim, 2);
    EXPECT_EQ(ds->horizon, testing::PointEnv::kHorizon);
    ASSERT_EQ(ds->tasks.size(), 2u);
    EXPECT_EQ(ds->tasks[1].name, "left");
    EXPECT_EQ(ds->tasks[1].params.at("goal"), -0.5);
    EXPECT_EQ(ds->tasks[0].prompts.size(), 3u);
    EXPECT_TRUE(SameEpisodes(ds->tasks[0].prompts, near.tasks[0].prompts));
  }
  EXPECT_EQ(near.quality, "near-optimal");
  EXPECT_EQ(near.tasks[0].episodes.size(), 11u);
  EXPECT_EQ(near.tasks[0].Transitions(), 11 * testing::PointEnv::kHorizon);
  ASSERT_EQ(sub.tasks[0].episodes.size(), 5u);
  std::vector<data::Episode> prefix(near.tasks[0].episodes.begin(), near.tasks[0].episodes.begin() + 5);
  EXPECT_TRUE(SameEpisodes(sub.tasks[0].episodes, prefix));
  EXPECT_EQ(exp.tasks[0].episodes.size(), 7u);
  const auto& e0 = near.tasks[0].episodes[0];
  EXPECT_EQ(e0.obs.size(), size_t(e0.length) * 2);
  EXPECT_EQ(e0.actions.size(), size_t(e0.length));
  EXPECT_EQ(e0.truncations.back(), 1);
  // Prompts are clean expert episodes, held out from (not equal to) the training episodes.
  EXPECT_TRUE(near.tasks[0].prompts[0].AnySuccess());
  EXPECT_NE(near.tasks[0].prompts[0].obs[0], near.tasks[0].episodes[0].obs[0]);
}

TEST(Collector, ExpertQualityWithoutExpertEpisodesIsAUsageError) {
  envs::Family fam = testing::PointFamily(true);
  CollectConfig cfg = ScriptedConfig(4);
  cfg.expert_episodes = 0;
  auto tasks = CollectFamily(fam, CollectorKind::kScripted, cfg);
  EXPECT_THROW(AssembleDataset(fam, tasks, Quality::kExpert, CollectorKind::kScripted, 0), core::UsageError);
}

TEST(Collector, ScriptedIsDeterministicAndTaskSubsetsMatch) {
  envs::Family fam = testing::PointFamily(true);
  CollectConfig cfg = ScriptedConfig(6);
  auto all = CollectFamily(fam, CollectorKind::kScripted, cfg);
  cfg.tasks = {"left"};
  auto one = CollectFamily(fam, CollectorKind::kScripted, cfg);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_TRUE(SameEpisodes(one[0].run.episodes, all[1].run.episodes));
  EXPECT_TRUE(SameEpisodes(one[0].run.prompts, all[1].run.prompts));
  cfg.seed = 6;
  auto other = CollectFamily(fam, CollectorKind::kScripted, cfg);
  EXPECT_FALSE(SameEpisodes(other[0].run.episodes, all[1].run.episodes));
}

TEST(Collector, SacIsDeterministicUnderTheSeed) {
  envs::Family fam = testing::PointFamily(false);
  CollectConfig cfg = TinySacConfig();
  auto a = CollectTask(fam, 1, CollectorKind::kSac, cfg);
  auto b = CollectTask(fam, 1, CollectorKind::kSac, cfg);
  EXPECT_GT(a.report.updates, 0);
  EXPECT_EQ(a.run.episodes.size(), 600u / testing::PointEnv::kHorizon);
  EXPECT_TRUE(SameEpisodes(a.run.episodes, b.run.episodes));
  EXPECT_TRUE(SameEpisodes(a.expert, b.expert));
  cfg.seed = 10;
  auto c = CollectTask(fam, 1, CollectorKind::kSac, cfg);
  EXPECT_FALSE(SameEpisodes(a.run.episodes, c.run.episodes));
}

// The learning curve holds each task's episodes once: a task collected again (as after an
// interruption mid-task, when --resume runs it from scratch) replaces its own lines only, and a new
// collection without --resume starts a new file.
TEST(Collector, SacCurveHoldsEachTaskOnce) {
  envs::Family fam = testing::PointFamily(false);
  CollectConfig cfg = TinySacConfig();
  const std::string log =
      (std::filesystem::temp_directory_path() / ("harmodt_curve_" + std::to_string(getpid()) + ".jsonl"))
          .string();
  std::filesystem::remove(log);
  cfg.log_path = log;
  auto lines_of = [&](const std::string& task) {
    std::ifstream in(log);
    int n = 0;
    for (std::string l; std::getline(in, l);) n += nlohmann::json::parse(l).value("task", "") == task;
    return n;
  };
  const std::string t0 = fam.tasks[0].name, t1 = fam.tasks[1].name;
  const auto a = CollectTask(fam, 0, CollectorKind::kSac, cfg);
  const auto b = CollectTask(fam, 1, CollectorKind::kSac, cfg);
  const int n0 = lines_of(t0), n1 = lines_of(t1);
  EXPECT_EQ(n0, static_cast<int>(a.run.episodes.size()));
  EXPECT_EQ(n1, static_cast<int>(b.run.episodes.size()));
  ASSERT_GT(n1, 0);
  CollectTask(fam, 1, CollectorKind::kSac, cfg);  // task 1 from scratch again
  EXPECT_EQ(lines_of(t1), n1);
  EXPECT_EQ(lines_of(t0), n0);
  cfg.tasks = {t0};  // a new collection of task 0 only
  CollectFamily(fam, CollectorKind::kSac, cfg);
  EXPECT_EQ(lines_of(t0), n0);
  EXPECT_EQ(lines_of(t1), 0);
  std::filesystem::remove(log);
}

TEST(Collector, ResumeReusesFinishedTasksWithTheSameSettings) {
  envs::Family fam = testing::PointFamily(true);
  auto dir = std::filesystem::temp_directory_path() / ("harmodt_parts_" + std::to_string(getpid()));
  CollectConfig cfg = ScriptedConfig(6);
  cfg.parts_dir = dir.string();
  auto first = CollectFamily(fam, CollectorKind::kScripted, cfg);
  ASSERT_TRUE(std::filesystem::exists(dir / "left.json"));
  cfg.resume = true;
  auto again = CollectFamily(fam, CollectorKind::kScripted, cfg);
  ASSERT_EQ(again.size(), 2u);
  EXPECT_EQ(again[1].report.seconds, first[1].report.seconds);  // loaded, not rerun
  EXPECT_TRUE(SameEpisodes(again[1].run.episodes, first[1].run.episodes));
  EXPECT_TRUE(SameEpisodes(again[1].run.prompts, first[1].run.prompts));
  EXPECT_TRUE(SameEpisodes(again[1].expert, first[1].expert));
  EXPECT_EQ(again[1].run.params.at("goal"), -0.5);
  cfg.seed = 77;  // other settings: the parts do not match and the tasks are collected again
  auto other = CollectFamily(fam, CollectorKind::kScripted, cfg);
  EXPECT_FALSE(SameEpisodes(other[1].run.episodes, first[1].run.episodes));
  std::filesystem::remove_all(dir);
}

// Two shards of a SAC collection fill one parts folder with the parts one process writes: the
// collection of the whole list then loads every task and gives the same episodes and, in task
// order, the same learning curve (but for wall-clock fields). A shard writes no curve file.
TEST(Collector, ShardsFillThePartsOneProcessWouldWrite) {
  envs::Family fam = testing::PointFamily(false);
  ASSERT_EQ(fam.tasks.size(), 2u);
  const auto tmp = std::filesystem::temp_directory_path() / ("harmodt_shards_" + std::to_string(getpid()));
  std::filesystem::remove_all(tmp);
  CollectConfig cfg = TinySacConfig();
  cfg.parts_dir = (tmp / "one.parts").string();
  cfg.log_path = (tmp / "one.curve.jsonl").string();
  const auto one = CollectFamily(fam, CollectorKind::kSac, cfg);

  cfg.parts_dir = (tmp / "two.parts").string();
  cfg.log_path = (tmp / "two.curve.jsonl").string();
  cfg.resume = true;
  cfg.shards = 2;
  cfg.shard = 1;  // the second task first: the order the shards run in does not matter
  const auto second = CollectFamily(fam, CollectorKind::kSac, cfg);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0].run.name, fam.tasks[1].name);
  cfg.shard = 0;
  const auto first = CollectFamily(fam, CollectorKind::kSac, cfg);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_FALSE(std::filesystem::exists(cfg.log_path));
  cfg.shards = 1, cfg.shard = 0;
  const auto merged = CollectFamily(fam, CollectorKind::kSac, cfg);
  ASSERT_EQ(merged.size(), 2u);
  for (size_t t = 0; t < 2; ++t) {
    EXPECT_EQ(merged[t].report.seconds, (t == 0 ? first : second)[0].report.seconds);  // loaded, not run
    EXPECT_TRUE(SameEpisodes(merged[t].run.episodes, one[t].run.episodes)) << t;
    EXPECT_TRUE(SameEpisodes(merged[t].run.prompts, one[t].run.prompts)) << t;
    EXPECT_TRUE(SameEpisodes(merged[t].expert, one[t].expert)) << t;
  }
  const auto a = harmodt::testing::CurveWithoutTimes((tmp / "one.curve.jsonl").string());
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, harmodt::testing::CurveWithoutTimes(cfg.log_path));
  EXPECT_EQ(a.size(), one[0].run.episodes.size() + one[1].run.episodes.size());
  EXPECT_NE(a.front().find(fam.tasks[0].name), std::string::npos);  // task order
  EXPECT_NE(a.back().find(fam.tasks[1].name), std::string::npos);

  cfg.shards = 2, cfg.shard = 2;
  EXPECT_THROW(cfg.Validate(), core::UsageError);
  cfg.shard = 0, cfg.parts_dir.clear();
  EXPECT_THROW(cfg.Validate(), core::UsageError);  // a shard writes parts only
  std::filesystem::remove_all(tmp);
}

TEST(Collector, ResolveCollectorAndQualityNames) {
  envs::Family manip = testing::PointFamily(true), loco = testing::PointFamily(false);
  EXPECT_EQ(ResolveCollector("auto", manip), CollectorKind::kScripted);
  EXPECT_EQ(ResolveCollector("auto", loco), CollectorKind::kSac);
  EXPECT_EQ(ResolveCollector("sac", manip), CollectorKind::kSac);
  EXPECT_THROW(ResolveCollector("ppo", manip), core::UsageError);
  EXPECT_EQ(ParseQuality("sub-optimal"), Quality::kSubOptimal);
  EXPECT_THROW(ParseQuality("great"), core::UsageError);
}

}  // namespace
}  // namespace harmodt::collect
