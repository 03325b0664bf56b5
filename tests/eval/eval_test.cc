// Evaluation: eval.json schema, determinism under seeds, batched = one episode at a time, the
// prompt K/V cache = the plain forward, and the voted mask (eq. 14) on unseen tasks. Tiny models
// trained a few steps on random-action cheetah-vel episodes made here.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "harmodt/core/stats.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/envs/env.h"
#include "harmodt/eval/conditioning.h"
#include "harmodt/eval/evaluator.h"
#include "harmodt/eval/export.h"
#include "harmodt/eval/periodic.h"
#include "harmodt/eval/policy.h"
#include "harmodt/eval/prompt_choice.h"
#include "harmodt/eval/results.h"
#include "harmodt/infer/gemm.h"
#include "harmodt/run/loader.h"
#include "harmodt/train/trainer.h"
#include "support/cli.h"
#include "support/random_data.h"
#include "support/ranks.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::eval {
namespace {

std::string TmpDir(const std::string& name) {
  return harmodt::testing::FreshTempDir("eval_" + name, harmodt::testing::Create::kYes);
}

using harmodt::testing::RandomCheetahData;

run::RunConfig Tiny(const std::string& method) {
  run::RunConfig c = harmodt::testing::TinyRunConfig(method, 12);
  c.masks.unseen_threshold = 1;  // the voted mask of the 3 trained tasks: entries of 2 or 3 votes
  return c;
}

const std::vector<int> kTrain = {0, 1, 3};  // cheetah-vel test tasks are {2, 7, 15, 23, 26}

struct Fixture {
  data::Dataset train_data = RandomCheetahData(kTrain, 4, 12);
  data::Dataset prompt_data = RandomCheetahData({0, 1, 3, 2, 7, 15, 23, 26}, 2, 12);
  std::map<std::string, std::unique_ptr<run::LoadedRun>> runs;
  std::map<std::string, std::string> dirs;  // run folder per method
  std::string data_path;
  Fixture() {
    const std::string d = TmpDir("data");
    data_path = d + "/cv.h5";
    data::WriteHdf5(data_path, train_data);
    for (const char* m : {"harmodt-f", "prompt-dt", "mtdt"}) {
      const std::string dir = TmpDir(m);
      run::RunConfig cfg = Tiny(m);
      cfg.data = data_path;
      train::Trainer(cfg, train_data).Run(dir, false);
      runs[m] = std::make_unique<run::LoadedRun>(run::LoadRun(dir));
      dirs[m] = dir;
    }
  }
};
Fixture& F() {
  static Fixture f;
  return f;
}

EvalOptions Quick(int episodes = 2) {
  EvalOptions o;
  o.episodes = episodes;
  o.max_steps = 10;
  o.threads = 2;
  o.record_actions = true;
  return o;
}

double MaxActionDiff(const EvalResult& a, const EvalResult& b) {
  EXPECT_EQ(a.episodes.size(), b.episodes.size());
  double d = 0;
  for (size_t i = 0; i < a.episodes.size() && i < b.episodes.size(); ++i) {
    EXPECT_EQ(a.episodes[i].env_seed, b.episodes[i].env_seed);
    EXPECT_EQ(a.episodes[i].actions.size(), b.episodes[i].actions.size());
    for (size_t k = 0; k < a.episodes[i].actions.size() && k < b.episodes[i].actions.size(); ++k)
      d = std::max(d, static_cast<double>(std::fabs(a.episodes[i].actions[k] - b.episodes[i].actions[k])));
  }
  return d;
}

TEST(Eval, JsonSchemaAndHistory) {
  auto& run = *F().runs["harmodt-f"];
  const std::string dir = F().dirs["harmodt-f"];
  EvalOptions o = Quick();
  o.seeds = {0, 1};
  const EvalResult r = Evaluate(run.Snapshot(), F().prompt_data, o);
  nlohmann::json j = EvalJson(r, o, dir);
  EXPECT_EQ(j["format"], "harmodt-eval");
  EXPECT_EQ(j["version"], kEvalJsonVersion);
  EXPECT_EQ(j["checkpoint"], "final");
  EXPECT_EQ(j["method"], "harmodt-f");
  EXPECT_EQ(j["family"], "cheetah-vel");
  EXPECT_EQ(j["metric"], "return");
  EXPECT_EQ(j["step"], 12);
  EXPECT_EQ(j["episodes_per_seed"], 2);
  EXPECT_EQ(j["seeds"], nlohmann::json({0, 1}));
  ASSERT_EQ(j["tasks"].size(), 3u);
  for (const auto& t : j["tasks"]) {
    EXPECT_EQ(t["split"], "train");
    EXPECT_EQ(t["conditioning"], "own-mask");
    EXPECT_EQ(t["episodes"], 4);
    EXPECT_EQ(t["per_seed"].size(), 2u);
    EXPECT_TRUE(t["metric"].is_number());
    EXPECT_DOUBLE_EQ(t["metric"].get<double>(), t["return_mean"].get<double>());
  }
  ASSERT_TRUE(j["suite"].contains("train"));
  EXPECT_FALSE(j["suite"].contains("test"));
  EXPECT_TRUE(j["best_over_training"].is_null());
  EXPECT_GT(j["timing"]["policy_steps"].get<int64_t>(), 0);
  // 3 tasks x 2 seeds x 2 episodes x 10 steps (random cheetah episodes never terminate early).
  EXPECT_EQ(r.policy_steps, 3 * 2 * 2 * 10);
  EXPECT_EQ(j["timing"]["engine"], r.engine);
  // Every episode's record, in evaluation order: task-major, then seed, then episode; each task's
  // return_mean is the mean of its records' returns.
  ASSERT_EQ(j["episodes"].size(), 12u);
  std::map<std::string, std::vector<double>> rets;
  for (size_t i = 0; i < 12; ++i) {
    const nlohmann::json& e = j["episodes"][i];
    EXPECT_EQ(e["task"], j["tasks"][i / 4]["name"]) << i;
    EXPECT_EQ(e["seed"], (i / 2) % 2) << i;
    EXPECT_EQ(e["episode"], i % 2) << i;
    EXPECT_EQ(e["env_seed"], r.episodes[i].env_seed) << i;
    EXPECT_EQ(e["length"], 10) << i;
    EXPECT_EQ(e["success"], false) << i;  // cheetah-vel has no success
    EXPECT_EQ(e["return"].get<double>(), r.episodes[i].ret) << i;
    rets[e["task"]].push_back(e["return"].get<double>());
  }
  for (const auto& t : j["tasks"])
    EXPECT_NEAR(t["return_mean"].get<double>(), core::Mean(rets[t["name"]]), 1e-9) << t["name"];
  EXPECT_NE(j["episodes"][0]["return"], j["episodes"][1]["return"]);

  EvalResult lo = r, hi = r;
  lo.step = 4;
  hi.step = 8;
  for (auto& t : lo.tasks) t.metric = -100;
  for (auto& t : hi.tasks) t.metric = 5;
  AppendEvalHistory(dir, lo);
  AppendEvalHistory(dir, hi);
  nlohmann::json best = BestOverTraining(dir, "train");
  ASSERT_FALSE(best.is_null());
  EXPECT_EQ(best["step"], 8);
  EXPECT_DOUBLE_EQ(best["mean"].get<double>(), 5.0);
  EXPECT_EQ(EvalJson(r, o, dir)["best_over_training"]["step"], 8);
  std::filesystem::remove(dir + "/eval_history.jsonl");
}

TEST(Eval, CommandOnTwoRanksWritesTheSameEvalJson) {
  const char* bin = std::getenv("HARMODT_BIN");
  if (!bin) GTEST_SKIP() << "HARMODT_BIN not set (run through ctest)";
  const std::string dir = F().dirs["harmodt-f"];
  const std::string common =
      std::string(bin) + " eval " + dir + " --episodes 2 --max-steps 8 --seeds 0,1 --threads 1";
  ASSERT_EQ(std::system((common + " --out " + dir + "/one.json > /dev/null 2>&1").c_str()), 0);
  ASSERT_EQ(
      std::system((common + " --nproc 2 --out " + dir + "/two.json > " + dir + "/two.log 2>&1").c_str()), 0);
  const nlohmann::json a = nlohmann::json::parse(std::ifstream(dir + "/one.json"));
  const nlohmann::json b = nlohmann::json::parse(std::ifstream(dir + "/two.json"));
  ASSERT_EQ(a["tasks"].size(), b["tasks"].size());
  const double ma = a["suite"]["train"]["mean"].get<double>(), mb = b["suite"]["train"]["mean"].get<double>();
  EXPECT_NEAR(ma, mb, 1e-4 * (1 + std::fabs(ma)));
}

TEST(Eval, CommandWritesEvalJson) {
  const char* bin = std::getenv("HARMODT_BIN");
  if (!bin) GTEST_SKIP() << "HARMODT_BIN not set (run through ctest)";
  const std::string dir = F().dirs["prompt-dt"];
  const std::string cmd = std::string(bin) + " eval " + dir +
                          " --episodes 1 --max-steps 5 --seeds 3,4 --threads 1 > " + dir + "/eval.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(dir + "/eval.json");
  nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["method"], "prompt-dt");
  EXPECT_EQ(j["seeds"], nlohmann::json({3, 4}));
  EXPECT_EQ(j["tasks"].size(), 3u);
  EXPECT_EQ(j["quality"], "random");
  EXPECT_EQ(j["episodes"].size(), 6u);  // 3 tasks x 2 seeds x 1 episode
  const std::string bad = std::string(bin) + " eval " + dir + " --split nope > /dev/null 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
  auto r =
      harmodt::testing::RunCli("eval " + dir + " --episodes 1 --max-steps 3 --engine libtorch --threads 1");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("libtorch engine"), std::string::npos) << r.out;
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir + "/eval.json"))["timing"]["engine"], "libtorch");
  r = harmodt::testing::RunCli("eval " + dir + " --engine fast");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("(eval.engine) 'fast'"), std::string::npos) << r.out;
}

// --config and --set set the eval group and masks.unseen_threshold; a flag given on the command
// line wins over both; any other run setting is refused, naming the key.
TEST(Eval, CommandTakesConfigAndSet) {
  const std::string dir = F().dirs["harmodt-f"], out = dir + "/eval-set.json";
  const std::string cfg = dir + "/eval-config.json", prompts = dir + "/prompts.h5";
  data::WriteHdf5(prompts, F().prompt_data);  // prompts of the unseen tasks too
  std::ofstream(cfg) << R"({"eval": {"episodes": 2, "max_steps": 4, "split": "test"},
                            "masks": {"unseen_threshold": 0}})";
  auto r = harmodt::testing::RunCli("eval " + dir + " --threads 1 --prompt-data " + prompts + " --config " +
                                    cfg + " --set eval.max_steps=3 --out " + out + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  nlohmann::json j = nlohmann::json::parse(std::ifstream(out));
  EXPECT_EQ(j["episodes_per_seed"], 2);  // from the file
  EXPECT_EQ(j["split"], "test");
  ASSERT_EQ(j["tasks"].size(), 5u);
  EXPECT_EQ(j["tasks"][0]["episodes"], 2);
  // threshold 0: every entry of any trained mask is kept, so the voted mask is their union.
  masks::TaskMasks& m = F().runs["harmodt-f"]->masks;
  const auto voted = masks::VoteMask(m, 0.0);
  EXPECT_DOUBLE_EQ(j["voted_density"].get<double>(),
                   static_cast<double>(masks::CountBits(voted.data(), 0, m.size())) / m.size());
  EXPECT_EQ(j["voted_threshold"].get<double>(), 0.0);  // recorded, so the file says which vote it is
  // --set overrides the file (3 steps per episode), a flag overrides both (--episodes 1).
  r = harmodt::testing::RunCli("eval " + dir + " --threads 1 --prompt-data " + prompts + " --config " + cfg +
                               " --set eval.max_steps=3 --episodes 1 --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  j = nlohmann::json::parse(std::ifstream(out));
  EXPECT_EQ(j["episodes_per_seed"], 1);
  EXPECT_NE(r.out.find("15 policy steps"), std::string::npos) << r.out;  // 5 tasks x 1 x 3 steps
  // --unseen-fraction: a share of the trained tasks' votes (0.5 of 3 tasks: 1.5), recorded as such.
  r = harmodt::testing::RunCli(
      "eval " + dir + " --threads 1 --prompt-data " + prompts +
      " --split test --episodes 1 --set eval.max_steps=2 --unseen-fraction 0.5 --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  j = nlohmann::json::parse(std::ifstream(out));
  EXPECT_DOUBLE_EQ(j["voted_threshold"].get<double>(), 0.5 * m.num_tasks());
  const auto half = masks::VoteMask(m, 0.5 * m.num_tasks());
  EXPECT_DOUBLE_EQ(j["voted_density"].get<double>(),
                   static_cast<double>(masks::CountBits(half.data(), 0, m.size())) / m.size());

  for (const std::string bad : {"--set masks.sparsity=0.5", "--set eval.nope=1", "--set model.embed=8"}) {
    r = harmodt::testing::RunCli("eval " + dir + " " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find(bad.substr(6, bad.find('=') - 6)), std::string::npos) << r.out;
  }
  std::ofstream(cfg) << R"({"train": {"steps": 3}})";
  r = harmodt::testing::RunCli("eval " + dir + " --config " + cfg);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("'train'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(cfg), std::string::npos) << r.out;
}

// Several ranks share the episodes (consecutive shares that cut through tasks and waves) and gather
// them: every rank ends with the one-process result, episode by episode. A share changes which rows
// are batched together, so the returns agree to the batched forward's rounding (as batched and
// one-at-a-time do, BatchedMatchesOneEpisodeAtATime), not to the bit.
TEST(Eval, EpisodesShardedOverTwoRanksEqualOneProcess) {
  for (const char* m : {"harmodt-f", "prompt-dt"}) {
    EvalOptions o = Quick(3);  // 3 tasks x 3 episodes x 2 seeds = 18 rows: 9 per rank
    o.record_actions = false;
    o.seeds = {0, 1};
    const EvalResult one = Evaluate(F().runs[m]->Snapshot(), F().prompt_data, o);
    std::vector<EvalResult> got(2);
    harmodt::testing::OnRanks(2, [&](int r, dist::Group& g) {
      run::LoadedRun own = run::LoadRun(F().dirs[m]);  // a model per rank, as in separate processes
      EvalOptions ro = o;
      ro.group = &g;
      got[r] = Evaluate(own.Snapshot(), F().prompt_data, ro);
    });
    for (const EvalResult& r : got) {
      ASSERT_EQ(r.episodes.size(), one.episodes.size()) << m;
      for (size_t i = 0; i < one.episodes.size(); ++i) {
        EXPECT_EQ(r.episodes[i].env_seed, one.episodes[i].env_seed) << m;
        EXPECT_NEAR(r.episodes[i].ret, one.episodes[i].ret, 1e-4 * (1 + std::fabs(one.episodes[i].ret)))
            << m << " episode " << i;
        EXPECT_EQ(r.episodes[i].success, one.episodes[i].success) << m;
        EXPECT_EQ(r.episodes[i].length, one.episodes[i].length) << m;
      }
      ASSERT_EQ(r.tasks.size(), one.tasks.size());
      for (size_t k = 0; k < one.tasks.size(); ++k)
        EXPECT_NEAR(r.tasks[k].metric, one.tasks[k].metric, 1e-4 * (1 + std::fabs(one.tasks[k].metric))) << m;
      EXPECT_EQ(r.policy_steps, one.policy_steps) << m;
      EXPECT_GT(r.forwards, one.forwards) << m;  // the shares ran apart: each rank its own waves
    }
  }
}

// The packed engine (harmodt_infer's forward on the packed weights of each mask group) against the
// LibTorch reference: the actions within 1e-5 over 20-step episodes of every task (trained and
// unseen: own, voted and no mask, MTDT ids), the returns to the same rounding as two batchings
// (EpisodesShardedOverTwoRanksEqualOneProcess), and the same forwards (the same segments).
TEST(Eval, PackedEngineMatchesLibTorch) {
  for (const char* m : {"harmodt-f", "prompt-dt", "mtdt"}) {
    run::Snapshot v = F().runs[m]->Snapshot();
    EvalOptions o = Quick(3);
    o.max_steps = 20;
    o.split = "all";
    o.seeds = {0, 1};
    o.engine = "libtorch";
    const EvalResult ref = Evaluate(v, F().prompt_data, o);
    o.engine = "packed";
    const EvalResult packed = Evaluate(v, F().prompt_data, o);
    EXPECT_EQ(ref.engine, "libtorch");
    EXPECT_EQ(packed.engine, "packed");
    ASSERT_EQ(packed.episodes.size(), size_t(8 * 3 * 2)) << m;  // 3 trained + 5 unseen tasks
    const double d = MaxActionDiff(ref, packed);
    EXPECT_LE(d, 1e-5) << m;
    EXPECT_GT(d, 0.0) << m << ": two engines that round alike would not test the packed one";
    for (size_t i = 0; i < ref.episodes.size(); ++i) {
      EXPECT_NEAR(packed.episodes[i].ret, ref.episodes[i].ret, 1e-4 * (1 + std::fabs(ref.episodes[i].ret)))
          << m << " episode " << i;
      EXPECT_EQ(packed.episodes[i].length, ref.episodes[i].length) << m;
    }
    EXPECT_EQ(packed.forwards, ref.forwards) << m;
    std::printf("%s: max |a_packed - a_libtorch| = %.3g over %zu episodes of 20 steps\n", m, d,
                ref.episodes.size());
  }
}

// eval.engine: auto means packed exactly where harmodt_infer's AVX-512 kernel runs and the prompt is
// cached; packed without the prompt cache and unknown names are refused, naming the key.
TEST(Eval, EngineSetting) {
  EvalOptions o;
  masks::MaskConfig mc;
  const std::string fast = infer::AutoGemmKernel() == infer::GemmKernel::kAvx512 ? "packed" : "libtorch";
  EXPECT_EQ(o.ResolvedEngine(), fast);
  o.prompt_cache = false;
  EXPECT_EQ(o.ResolvedEngine(), "libtorch");
  ApplyEvalOverrides({"eval.engine=packed"}, o, mc);
  EXPECT_EQ(o.engine, "packed");
  try {
    o.Validate();
    ADD_FAILURE() << "packed without the prompt cache was accepted";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("eval.prompt_cache"), std::string::npos) << e.what();
  }
  o.prompt_cache = true;
  o.Validate();
  EXPECT_EQ(o.ResolvedEngine(), "packed");
  o.engine = "fast";
  try {
    o.Validate();
    ADD_FAILURE() << "engine 'fast' was accepted";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("(eval.engine) 'fast'"), std::string::npos) << e.what();
  }
}

TEST(Eval, DeterministicUnderSeeds) {
  for (const char* m : {"harmodt-f", "mtdt"}) {
    run::Snapshot v = F().runs[m]->Snapshot();
    EvalOptions o = Quick();
    o.seeds = {0, 1};
    const EvalResult a = Evaluate(v, F().prompt_data, o), b = Evaluate(v, F().prompt_data, o);
    EXPECT_EQ(MaxActionDiff(a, b), 0.0) << m;
    for (size_t i = 0; i < a.episodes.size(); ++i) EXPECT_EQ(a.episodes[i].ret, b.episodes[i].ret) << m;
    o.seeds = {5, 6};
    const EvalResult c = Evaluate(v, F().prompt_data, o);
    EXPECT_NE(a.episodes[0].env_seed, c.episodes[0].env_seed);
    EXPECT_NE(a.episodes[0].ret, c.episodes[0].ret) << m;
  }
}

// A wave runs as segments side by side on the evaluation threads (one per mask group, cut at 50
// rows); each segment's forward is the same single-threaded computation whatever the thread count,
// so the results are bit-identical. HarmoDT-F: 3 tasks x 3 episodes = 3 segments; Prompt-DT: one
// group of 3 tasks x 20 episodes = 60 rows, cut into 2 segments.
TEST(Eval, SegmentsInParallelEqualOneThread) {
  for (const auto& [m, episodes] : {std::pair{"harmodt-f", 3}, std::pair{"prompt-dt", 20}}) {
    run::Snapshot v = F().runs[m]->Snapshot();
    EvalOptions o = Quick(episodes);
    o.threads = 1;
    const EvalResult one = Evaluate(v, F().prompt_data, o);
    ASSERT_GT(one.forwards, 10) << m << ": more than one forward (segment) per step of the 10";
    for (int threads : {2, 3, 8}) {
      o.threads = threads;
      const EvalResult many = Evaluate(v, F().prompt_data, o);
      EXPECT_EQ(MaxActionDiff(one, many), 0.0) << m << " " << threads;
      for (size_t i = 0; i < one.episodes.size(); ++i)
        EXPECT_EQ(one.episodes[i].ret, many.episodes[i].ret) << m;
    }
  }
}

TEST(Eval, BatchedMatchesOneEpisodeAtATime) {
  for (const char* m : {"harmodt-f", "prompt-dt", "mtdt"}) {
    run::Snapshot v = F().runs[m]->Snapshot();
    EvalOptions o = Quick(2);
    const EvalResult batched = Evaluate(v, F().prompt_data, o);
    o.batched = false;
    const EvalResult single = Evaluate(v, F().prompt_data, o);
    EXPECT_LT(MaxActionDiff(batched, single), 1e-5) << m;
    EXPECT_GT(single.forwards, batched.forwards);
    if (std::string(m) == "prompt-dt") continue;  // the variants below: masked and MTDT suffice
    o.batched = true;
    o.prompt_cache = false;  // the plain forward, every step
    EXPECT_LT(MaxActionDiff(batched, Evaluate(v, F().prompt_data, o)), 1e-5) << m;
    o.pad_context = true;  // reference style: always K steps, left-padded and masked
    EXPECT_LT(MaxActionDiff(batched, Evaluate(v, F().prompt_data, o)), 1e-5) << m;
  }
}

TEST(Eval, UnseenTasksUseTheVotedMask) {
  auto& run = *F().runs["harmodt-f"];
  run::Snapshot v = run.Snapshot();
  EvalOptions o = Quick();
  o.split = "test";
  const EvalResult r = Evaluate(v, F().prompt_data, o);
  ASSERT_EQ(r.tasks.size(), 5u);  // cheetah-vel's five unseen tasks
  for (const auto& t : r.tasks) EXPECT_EQ(t.conditioning, "voted-mask");
  const auto voted = masks::VoteMask(run.masks, 1.0);
  EXPECT_DOUBLE_EQ(r.voted_density, static_cast<double>(masks::CountBits(voted.data(), 0, run.masks.size())) /
                                        run.masks.size());
  EXPECT_GT(r.voted_density, 0.0);
  EXPECT_LT(r.voted_density, 1.0);

  // All-ones task masks make the voted mask all ones: the unseen tasks then act like theta itself.
  masks::TaskMasks ones(run.masks.num_tasks(), run.masks.layers());
  run::Snapshot vo = v;
  vo.masks = &ones;
  run::Snapshot dense = v;
  dense.method.masked = false;
  dense.set = nullptr;
  dense.masks = nullptr;
  const EvalResult a = Evaluate(vo, F().prompt_data, o), d = Evaluate(dense, F().prompt_data, o);
  EXPECT_DOUBLE_EQ(a.voted_density, 1.0);
  EXPECT_LT(MaxActionDiff(a, d), 1e-6);
  EXPECT_GT(MaxActionDiff(r, d), 1e-4);  // the real voted mask changes the actions

  run::Snapshot strict = v;
  strict.cfg.masks.unseen_threshold = 3;  // no entry has more than 3 of 3 votes
  EXPECT_THROW(Evaluate(strict, F().prompt_data, o), core::UsageError);
  // "all" = the trained tasks (own masks) and the unseen ones (voted mask).
  o.split = "all";
  EXPECT_EQ(Evaluate(v, F().prompt_data, o).tasks.size(), 8u);
}

TEST(Eval, MtdtUnseenTasksUseTheNearestTrainedTaskId) {
  run::Snapshot v = F().runs["mtdt"]->Snapshot();
  EvalOptions o = Quick(1);
  o.split = "test";
  const EvalResult r = Evaluate(v, F().prompt_data, o);
  const envs::Family& f = envs::FindFamily("cheetah-vel");
  for (const auto& t : r.tasks) {
    ASSERT_GE(t.task_id, 0);
    const double goal = f.tasks[t.family_index].params.begin()->second;
    double best = 1e300;
    int want = -1;
    for (size_t i = 0; i < kTrain.size(); ++i) {
      const double d = std::fabs(f.tasks[kTrain[i]].params.begin()->second - goal);
      if (d < best) best = d, want = static_cast<int>(i);
    }
    EXPECT_EQ(t.task_id, want) << t.name;
  }
}

TEST(Eval, NearestTrainedTaskWrapsAroundTheCircleOfDirections) {
  // ant-dir: dir-02 points at 6.264 rad, dir-44 at 0.364 and dir-49 at 5.721. Around the circle dir-44
  // is nearer (0.383 rad against 0.543); on the raw angles it would be dir-49.
  const envs::Family& ant = envs::FindFamily("ant-dir");
  EXPECT_EQ(NearestTrained(ant, {44, 49}, 2), 0);
  EXPECT_EQ(NearestTrained(ant, {49, 44}, 2), 1);
  const envs::Family& vel = envs::FindFamily("cheetah-vel");  // |velocity difference|
  EXPECT_EQ(NearestTrained(vel, {0, 5, 9}, 6), 1);
  EXPECT_EQ(NearestTrained(vel, {0, 5, 9}, 8), 2);
}

// Periodic evaluation during training (train.eval_every): one history line per interval and at the
// last step, the same numbers as evaluating the saved weights, and training itself unchanged
// (bit-identical final parameters and masks with and without the hook).
TEST(Eval, PeriodicEvaluationDuringTraining) {
  run::RunConfig cfg = Tiny("harmodt-f");
  cfg.data = F().data_path;
  cfg.train.steps = 10;
  cfg.train.eval_every = 4;
  EvalOptions o = Quick(1);
  o.record_actions = false;
  const std::string with = TmpDir("periodic_with"), without = TmpDir("periodic_without");
  {
    train::Trainer t(cfg, F().train_data);
    t.SetEvalHook(PeriodicEval(F().prompt_data, o, with));
    t.Run(with, false);
  }
  train::Trainer(cfg, F().train_data).Run(without, false);

  std::ifstream in(with + "/eval_history.jsonl");
  std::vector<int64_t> steps;
  nlohmann::json last;
  for (std::string line; std::getline(in, line);) {
    last = nlohmann::json::parse(line);
    steps.push_back(last["step"].get<int64_t>());
    EXPECT_EQ(last["split"], "train");
    EXPECT_EQ(last["tasks"].size(), 3u);
  }
  EXPECT_EQ(steps, (std::vector<int64_t>{4, 8, 10}));
  EXPECT_FALSE(std::filesystem::exists(without + "/eval_history.jsonl"));
  // metrics.jsonl carries the suite mean at the same steps.
  std::ifstream mf(with + "/metrics.jsonl");
  int eval_lines = 0;
  for (std::string line; std::getline(mf, line);)
    eval_lines += nlohmann::json::parse(line).contains("eval/mean");
  EXPECT_EQ(eval_lines, 3);

  run::LoadedRun a = run::LoadRun(with), b = run::LoadRun(without);
  const auto& pa = a.model->AllParams();
  const auto& pb = b.model->AllParams();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t k = 0; k < pa.size(); ++k) EXPECT_TRUE(torch::equal(pa[k].tensor, pb[k].tensor)) << pa[k].name;
  for (int i = 0; i < a.masks.num_tasks(); ++i)
    for (int64_t w = 0; w < a.masks.words_per_task(); ++w) ASSERT_EQ(a.masks.row(i)[w], b.masks.row(i)[w]);
  // The last line is the evaluation of the final weights.
  const EvalResult r = Evaluate(a.Snapshot(), F().prompt_data, o);
  EXPECT_DOUBLE_EQ(last["mean"].get<double>(), r.SuiteMean("train"));
}

// --- Unseen tasks conditioned from their prompt episode (eval.unseen_mask = prompt) ---

// The unseen tasks' prompt data: random episodes of cheetah-vel's five test tasks.
data::Dataset UnseenData() { return RandomCheetahData({2, 7, 15, 23, 26}, 2, 12); }

// A private copy of a fixture run, whose weights a test may change.
std::unique_ptr<run::LoadedRun> CopyRun(const std::string& m) {
  return std::make_unique<run::LoadedRun>(run::LoadRun(F().dirs[m]));
}

// Zeroes the named parameter where the model has it (e.g. the prompt's action embedding).
void ZeroParam(run::LoadedRun& r, const std::string& name) {
  torch::NoGradGuard ng;
  for (const model::NamedParam& p : r.model->AllParams())
    if (p.name == name) p.tensor.zero_();
}

// The index in ds.tasks[di].episodes of the task's prompt episode (the best return; first of ties).
int PromptEpisodeIndex(const data::Dataset& ds, int di) {
  const auto& eps = ds.tasks[di].episodes;
  int best = 0;
  for (size_t e = 1; e < eps.size(); ++e)
    if (eps[e].Return() > eps[best].Return()) best = static_cast<int>(e);
  return best;
}

// Rewrites the actions of `task`'s prompt episode in `ds` to what trained task j's conditioning
// predicts on it, one window position at a time (a step's prediction sees only the actions before
// it), so that candidate j reproduces every action. The run's prompt action embedding must be zero,
// since the prompt is cut from the same episode.
void Imitate(const run::Snapshot& v, data::Dataset& ds, const std::string& task, int j) {
  const int K = v.cfg.model.context, A = ds.act_dim, di = ds.TaskIndex(task);
  data::Episode& e = ds.tasks[di].episodes[PromptEpisodeIndex(ds, di)];
  for (int k = 0; k < K; ++k) {
    std::vector<TaskConditioning> c = {SelectTask(v, FamilyOf(v.family), task)};
    PreparePrompts(v, ds, c);
    const data::Batch w = PromptEpisodeWindows(v, ds, c[0]);
    const std::vector<float> a = PromptActions(v, w, j);
    for (int b = 0; b < w.B; ++b) {
      const int len = std::min(K, e.length - b * K), pad = K - len;
      if (k < pad) continue;
      const int t = b * K + k - pad;
      std::copy_n(&a[(size_t(b) * K + k) * A], A, &e.actions[size_t(t) * A]);
    }
  }
}

// The windows: ceil(T / K) K-step windows over the prompt episode from its first step, the last
// left-padded, with the episode's actions, its RTG / scale, and the task's prompt on every row.
TEST(EvalPrompt, WindowsCoverThePromptEpisodeOnce) {
  run::Snapshot v = F().runs["harmodt-f"]->Snapshot();
  const data::Dataset ds = UnseenData();
  std::vector<TaskConditioning> c = {SelectTask(v, FamilyOf(v.family), "vel-02")};
  PreparePrompts(v, ds, c);
  const data::Batch w = PromptEpisodeWindows(v, ds, c[0]);
  const int K = 5, A = ds.act_dim;  // 12 steps: windows of 5, 5 and 2 (3 padded slots)
  ASSERT_EQ(w.B, 3);
  ASSERT_EQ(w.K, K);
  const data::Episode& e = ds.tasks[0].episodes[PromptEpisodeIndex(ds, 0)];
  const std::vector<double> rtg = data::ReturnsToGo(e.rewards);
  int valid = 0;
  for (int b = 0; b < 3; ++b)
    for (int k = 0; k < K; ++k) {
      const int pad = b == 2 ? 3 : 0, row = b * K + k;
      if (k < pad) {
        EXPECT_EQ(w.mask[row], 0.0f);
        EXPECT_EQ(w.actions[size_t(row) * A], -10.0f);
        continue;
      }
      const int t = b * K + k - pad;
      ++valid;
      EXPECT_EQ(w.mask[row], 1.0f);
      EXPECT_EQ(w.timesteps[row], t);
      EXPECT_EQ(w.actions[size_t(row) * A + 1], e.actions[size_t(t) * A + 1]);
      EXPECT_FLOAT_EQ(w.rtg[row], static_cast<float>(rtg[t] / v.return_scale));
      EXPECT_FLOAT_EQ(w.states[size_t(row) * ds.obs_dim],
                      (e.obs[size_t(t) * ds.obs_dim] - c[0].stats.mean[0]) / c[0].stats.std[0]);
    }
  EXPECT_EQ(valid, 12);  // every step once
  for (int b = 0; b < 3; ++b)
    EXPECT_TRUE(
        std::equal(c[0].p_actions.begin(), c[0].p_actions.end(), w.prompt_actions.begin() + b * 2 * A));
}

// Hand-built: the prompt episode's actions are what trained task j's mask (or MTDT id) predicts, so
// j's loss is zero and the rule picks j, for each j, including tasks that are not the nearest by the
// goal.
TEST(EvalPrompt, PicksTheTrainedTaskThatReproducesThePromptActions) {
  const envs::Family& f = envs::FindFamily("cheetah-vel");
  const int nearest = NearestTrained(f, kTrain, 2);
  int differs = 0;
  for (const char* m : {"harmodt-f", "mtdt"}) {
    auto run = CopyRun(m);
    ZeroParam(*run, "prompt_embed_action.weight");
    run::Snapshot v = run->Snapshot();
    for (int j = 0; j < 3; ++j) {
      data::Dataset ds = UnseenData();
      Imitate(v, ds, "vel-02", j);
      std::vector<TaskConditioning> c = SelectTasks(v, f, "test");
      PreparePrompts(v, ds, c);
      ASSERT_EQ(c[0].name, "vel-02");
      ChooseFromPrompts(v, ds, c);
      ASSERT_EQ(c[0].prompt_losses.size(), 3u);
      EXPECT_LT(c[0].prompt_losses[j], 1e-12) << m << " " << j;
      for (int i = 0; i < 3; ++i) {
        if (i != j) {
          EXPECT_GT(c[0].prompt_losses[i], 1e-6) << m << " " << j << " " << i;
        }
      }
      EXPECT_EQ(c[0].chosen, j) << m;
      EXPECT_EQ(c[0].task_id, j) << m;
      EXPECT_EQ(c[0].group, std::string(m) == "mtdt" ? 0 : j) << m;
      EXPECT_EQ(c[0].conditioning, std::string(m) == "mtdt" ? "prompt-id" : "prompt-mask") << m;
      differs += j != nearest;
      // The other unseen tasks are chosen too, each from its own episode.
      for (const TaskConditioning& t : c) {
        EXPECT_GE(t.chosen, 0) << t.name;
        EXPECT_EQ(t.chosen,
                  std::min_element(t.prompt_losses.begin(), t.prompt_losses.end()) - t.prompt_losses.begin());
      }
    }
  }
  EXPECT_GT(differs, 0);  // the prompt choice is not the nearest task by the goal
}

// With the action embeddings at zero the predictions do not depend on the actions, so a blend
// a = p_0 + 0.25 (p_1 - p_0) of two candidates' predictions has losses 0.25^2 D and 0.75^2 D
// (D = mean squared difference of p_0 and p_1): the vector orders them, and the third candidate is
// its own mean squared distance to a.
TEST(EvalPrompt, LossVectorIsTheMeanSquaredActionError) {
  auto run = CopyRun("harmodt-f");
  ZeroParam(*run, "prompt_embed_action.weight");
  ZeroParam(*run, "embed_action.weight");
  run::Snapshot v = run->Snapshot();
  data::Dataset ds = UnseenData();
  std::vector<TaskConditioning> c = {SelectTask(v, FamilyOf(v.family), "vel-07")};
  PreparePrompts(v, ds, c);
  const data::Batch w0 = PromptEpisodeWindows(v, ds, c[0]);
  std::vector<std::vector<float>> p;
  for (int i = 0; i < 3; ++i) p.push_back(PromptActions(v, w0, i));
  const int K = 5, A = ds.act_dim, di = ds.TaskIndex("vel-07");
  data::Episode& e = ds.tasks[di].episodes[PromptEpisodeIndex(ds, di)];
  double D = 0, d2 = 0;
  int n = 0;
  std::vector<float> blend;
  for (int b = 0; b < w0.B; ++b)
    for (int k = 0; k < K; ++k) {
      const int pad = K - std::min(K, e.length - b * K), t = b * K + k - pad;
      if (k < pad) continue;
      for (int d = 0; d < A; ++d) {
        const size_t r = (size_t(b) * K + k) * A + d;
        const float a = p[0][r] + 0.25f * (p[1][r] - p[0][r]);
        e.actions[size_t(t) * A + d] = a;
        D += double(p[0][r] - p[1][r]) * (p[0][r] - p[1][r]);
        d2 += double(p[2][r] - a) * (p[2][r] - a);
        ++n;
      }
    }
  D /= n, d2 /= n;
  PreparePrompts(v, ds, c);
  const std::vector<double> l = PromptLosses(v, PromptEpisodeWindows(v, ds, c[0]));
  ASSERT_EQ(l.size(), 3u);
  EXPECT_GT(D, 1e-6);
  EXPECT_NEAR(l[0], 0.0625 * D, 1e-6 * D);
  EXPECT_NEAR(l[1], 0.5625 * D, 1e-6 * D);
  EXPECT_NEAR(l[2], d2, 1e-6 * d2 + 1e-12);
  EXPECT_LT(l[0], l[1]);
  ChooseFromPrompts(v, ds, c);
  EXPECT_EQ(c[0].chosen, l[2] < l[0] ? 2 : 0);
}

// The choice reads the prompt episode only: a family whose goals (task parameters and distance) are
// changed, and prompt data that records other goal parameters, move the nearest trained task but
// not the prompt choice, loss for loss.
TEST(EvalPrompt, ChoiceDoesNotReadTheGoal) {
  run::Snapshot v = F().runs["mtdt"]->Snapshot();
  const data::Dataset ds = UnseenData();
  const envs::Family& f = envs::FindFamily("cheetah-vel");
  std::vector<TaskConditioning> a = SelectTasks(v, f, "test");
  ASSERT_EQ(a[0].name, "vel-02");
  const int moved = a[0].task_id == 0 ? 1 : 0;  // another trained task becomes the nearest to vel-02
  envs::Family g = f;                           // the same tasks with other goals
  for (auto& [k, x] : g.tasks[2].params) x = -x - 7.0;
  const int to = kTrain[moved];
  g.task_distance = [to](int x, int y) {
    return x == y ? 0.0 : (x == 2 && y == to) || (x == to && y == 2) ? 0.1 : 9.0;
  };
  std::vector<TaskConditioning> b = SelectTasks(v, g, "test");
  EXPECT_EQ(b[0].task_id, moved);  // the nearest trained task moved ...
  data::Dataset other = ds;        // the prompt data with the goal parameters it records changed too
  for (auto& [k, x] : other.tasks[0].params) x = -x - 7.0;
  PreparePrompts(v, ds, a);
  PreparePrompts(v, other, b);
  ChooseFromPrompts(v, ds, a);
  ChooseFromPrompts(v, other, b);
  for (size_t t = 0; t < a.size(); ++t) {  // ... the prompt choice did not
    EXPECT_EQ(a[t].chosen, b[t].chosen) << a[t].name;
    EXPECT_EQ(a[t].task_id, b[t].task_id) << a[t].name;
    EXPECT_EQ(a[t].prompt_losses, b[t].prompt_losses) << a[t].name;
  }
}

// Deterministic: the same losses, to the bit, with 1 or 3 intra-op threads and on a second call.
TEST(EvalPrompt, LossesDoNotDependOnTheThreadCount) {
  const int before = at::get_num_threads();
  for (const char* m : {"harmodt-f", "mtdt"}) {
    run::Snapshot v = F().runs[m]->Snapshot();
    const data::Dataset ds = UnseenData();
    std::vector<TaskConditioning> c = {SelectTask(v, FamilyOf(v.family), "vel-15")};
    PreparePrompts(v, ds, c);
    const data::Batch w = PromptEpisodeWindows(v, ds, c[0]);
    at::set_num_threads(1);
    const std::vector<double> one = PromptLosses(v, w);
    at::set_num_threads(3);
    const std::vector<double> three = PromptLosses(v, w);
    EXPECT_EQ(one, three) << m;
    EXPECT_EQ(one, PromptLosses(v, w)) << m;
    EXPECT_NE(one[0], one[1]) << m;
  }
  at::set_num_threads(before);
}

// The evaluator: unseen tasks act with the chosen trained task's mask (its own group, no voted
// mask) or MTDT id; eval.json records the conditioning, the chosen task and the losses; Prompt-DT is
// unchanged ("dense"); the default (voted) writes no new key and equals an explicit "voted".
TEST(EvalPrompt, EvaluatorRecordsTheChoiceInEvalJson) {
  const data::Dataset ds = UnseenData();
  for (const char* m : {"harmodt-f", "mtdt", "prompt-dt"}) {
    run::Snapshot v = F().runs[m]->Snapshot();
    EvalOptions o = Quick(1);
    o.split = "test";
    const EvalResult voted = Evaluate(v, ds, o);
    nlohmann::json jv = EvalJson(voted, o, F().dirs[m]);
    o.unseen_mask = "voted";
    nlohmann::json jv2 = EvalJson(Evaluate(v, ds, o), o, F().dirs[m]);
    jv.erase("timing"), jv2.erase("timing");
    EXPECT_EQ(jv.dump(), jv2.dump()) << m;
    EXPECT_FALSE(jv.contains("unseen_mask")) << m;
    for (const auto& t : jv["tasks"]) EXPECT_FALSE(t.contains("chosen_task")) << m;

    o.unseen_mask = "prompt";
    const EvalResult r = Evaluate(v, ds, o);
    const nlohmann::json j = EvalJson(r, o, F().dirs[m]);
    EXPECT_EQ(j["unseen_mask"], "prompt");
    ASSERT_EQ(j["tasks"].size(), 5u);
    std::vector<TaskConditioning> c = SelectTasks(v, FamilyOf(v.family), "test");
    PreparePrompts(v, ds, c);
    ChooseFromPrompts(v, ds, c);  // the one implementation, called directly
    for (size_t k = 0; k < 5; ++k) {
      const nlohmann::json& t = j["tasks"][k];
      if (std::string(m) == "prompt-dt") {
        EXPECT_EQ(t["conditioning"], "dense");
        EXPECT_FALSE(t.contains("chosen_task"));
        continue;
      }
      EXPECT_EQ(t["conditioning"], std::string(m) == "mtdt" ? "prompt-id" : "prompt-mask");
      const int chosen = t["chosen_index"].get<int>();
      EXPECT_EQ(chosen, c[k].chosen) << t["name"];
      EXPECT_EQ(t["chosen_task"], v.task_names[chosen]);
      ASSERT_EQ(t["prompt_losses"].size(), 3u);
      EXPECT_EQ(t["prompt_loss"].get<double>(), c[k].prompt_losses[chosen]);
      for (int i = 0; i < 3; ++i) EXPECT_EQ(t["prompt_losses"][i].get<double>(), c[k].prompt_losses[i]);
      if (std::string(m) == "mtdt") {
        EXPECT_EQ(t["task_id"], chosen);
      }
    }
    if (std::string(m) == "harmodt-f") {
      EXPECT_TRUE(j["voted_density"].is_null());  // no voted mask was made
      EXPECT_TRUE(j["voted_threshold"].is_null());
      EXPECT_GT(MaxActionDiff(voted, r), 1e-4);  // a trained mask acts unlike the voted one
    }
    if (std::string(m) == "prompt-dt") {
      EXPECT_EQ(MaxActionDiff(voted, r), 0.0);
    }
  }
  EvalOptions bad = Quick(1);
  bad.unseen_mask = "bogus";
  EXPECT_THROW(bad.Validate(), core::UsageError);
}

// An unseen task with the prompt choice acts as the chosen trained task's mask: the stateful
// policy's mask is that row, the exported file says "prompt-mask" and verifies against the policy.
TEST(EvalPrompt, PolicyAndExportTakeTheSameChoice) {
  auto run = CopyRun("harmodt-f");
  ZeroParam(*run, "prompt_embed_action.weight");
  run::Snapshot v = run->Snapshot();
  data::Dataset ds = UnseenData();
  Imitate(v, ds, "vel-23", 1);
  Policy p(v, ds, "vel-23", 2, "prompt");
  EXPECT_EQ(p.conditioning().conditioning, "prompt-mask");
  EXPECT_EQ(p.conditioning().chosen, 1);
  const std::vector<uint64_t> mask = TaskMask(v, p.conditioning());
  EXPECT_TRUE(std::equal(mask.begin(), mask.end(), v.masks->row(1)));
  EXPECT_EQ(Policy(v, ds, "vel-23", 1).conditioning().conditioning, "voted-mask");
  EXPECT_THROW(Policy(v, ds, "vel-23", 1, "bogus"), core::UsageError);
  TaskConditioning c;
  const infer::PolicyFile file = ExportPolicy(v, ds, "vel-23", "test", "prompt", &c);
  EXPECT_EQ(file.conditioning, "prompt-mask");
  EXPECT_EQ(c.chosen, 1);
  EXPECT_DOUBLE_EQ(file.density, static_cast<double>(masks::CountBits(v.masks->row(1), 0, v.masks->size())) /
                                     v.masks->size());
  EXPECT_LT(VerifyExport(v, ds, file, 6), 1e-5);
  EXPECT_EQ(ExportPolicy(v, ds, "vel-23", "test").conditioning, "voted-mask");
}

// The command: --unseen-mask prompt writes the choice to eval.json and prints it; a bad value is
// refused with exit 2 naming the flag (eval and export).
TEST(EvalPrompt, CommandTakesUnseenMask) {
  const std::string dir = F().dirs["mtdt"], out = dir + "/eval-prompt.json", prompts = dir + "/unseen.h5";
  data::WriteHdf5(prompts, UnseenData());
  auto r =
      harmodt::testing::RunCli("eval " + dir + " --split test --prompt-data " + prompts +
                               " --unseen-mask prompt --episodes 1 --max-steps 3 --threads 1 --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("prompt-id"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(chosen: vel-"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(out));
  EXPECT_EQ(j["unseen_mask"], "prompt");
  for (const auto& t : j["tasks"]) {
    EXPECT_EQ(t["conditioning"], "prompt-id");
    EXPECT_EQ(t["task_id"], t["chosen_index"]);
  }
  r = harmodt::testing::RunCli("eval " + dir + " --unseen-mask bogus");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--unseen-mask"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("'bogus'"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("eval " + dir + " --set eval.unseen_mask=bogus");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("eval.unseen_mask"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("export " + dir + " --task vel-02 --out " + dir +
                               "/x.hdtp --unseen-mask bogus");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--unseen-mask 'bogus'"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("export " + dir + " --task vel-02 --prompt-data " + prompts + " --out " + dir +
                               "/x.hdtp --unseen-mask prompt --verify 4");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("prompt-id"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("chosen from the prompt episode: trained task vel-"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace harmodt::eval

namespace harmodt::eval {
namespace {

TEST(EvalCli, UnseenThresholdFlagsAreExclusiveAndRangeChecked) {
  auto r = harmodt::testing::RunCli("eval /nonexistent --unseen-threshold 3 --unseen-fraction 0.5");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--unseen-threshold and --unseen-fraction"), std::string::npos) << r.out;
  r = harmodt::testing::RunCli("eval /nonexistent --unseen-fraction 1.5");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--unseen-fraction 1.5"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace harmodt::eval
