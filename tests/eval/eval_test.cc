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
#include "harmodt/eval/periodic.h"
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
  // --set overrides the file (3 steps per episode), a flag overrides both (--episodes 1).
  r = harmodt::testing::RunCli("eval " + dir + " --threads 1 --prompt-data " + prompts + " --config " + cfg +
                               " --set eval.max_steps=3 --episodes 1 --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  j = nlohmann::json::parse(std::ifstream(out));
  EXPECT_EQ(j["episodes_per_seed"], 1);
  EXPECT_NE(r.out.find("15 policy steps"), std::string::npos) << r.out;  // 5 tasks x 1 x 3 steps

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
