// harmodt study: the study file's checks (unknown keys, tied overrides, runs declared twice), --plan
// touching nothing, a tiny real study on cheetah-dir (data, train, eval, provenance.json, published
// light files, no re-run), the refusal of another numerics fingerprint, no evaluation of a training
// that stopped early, and resume after a kill mid-run and between runs, ending with the same
// evaluation as a run that was never killed.
#include "harmodt/study/study.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "harmodt/core/error.h"
#include "harmodt/run/checkpoint.h"
#include "support/cli.h"
#include "support/temp_dir.h"

extern char** environ;

namespace harmodt::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using harmodt::testing::RunCli;

std::string Slurp(const std::string& path) {
  std::stringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

// A study on `data` (the cheetah-dir file, collected by the first data entry's command), tiny model.
json TinyStudy(const std::string& work) {
  return json::parse(R"({
    "study": "tiny", "work": ")" +
                     work + R"(", "publish": "published", "jobs": 2, "threads": 1,
    "data": {"cd": {"file": "cd-near-optimal.h5",
                    "collect": ["--env", "cheetah-dir", "--collector", "scripted", "--quality", "near-optimal",
                                "--episodes-per-task", "2", "--seed", "0", "--threads", "1", "--quiet",
                                "--out", "cd-{quality}.h5"]}},
    "methods": {"f-norm": {"method": "harmodt-f", "set": ["masks.score=normalized", "masks.lambda=1"]},
                "prompt-dt": {"method": "prompt-dt"}},
    "train": {"steps": 6, "set": ["model.preset=tiny", "model.context=4", "train.warmup=1", "masks.interval=2",
                                  "masks.eta_max=10", "train.checkpoint_every=2", "train.log_every=2"]},
    "evals": [{"out": "eval.json", "args": ["--split", "train", "--episodes", "1", "--seeds", "0",
                                            "--max-steps", "50"]}],
    "groups": [{"name": "first", "data": "cd", "methods": ["f-norm", "prompt-dt"], "seeds": [0]}]
  })");
}

std::string WriteStudy(const std::string& dir, const json& j) {
  fs::create_directories(dir);
  const std::string f = dir + "/study.json";
  std::ofstream(f) << j.dump(2);
  return f;
}

TEST(StudyFile, TiedOverridesUnknownKeysAndDuplicates) {
  const std::string dir = harmodt::testing::FreshTempDir("file", harmodt::testing::Create::kYes);
  json j = TinyStudy(dir + "/work");
  const StudySpec s = LoadStudy(WriteStudy(dir, j));
  EXPECT_EQ(s.work, fs::weakly_canonical(dir + "/work").string());
  EXPECT_EQ(s.publish, fs::weakly_canonical(dir + "/published").string());
  EXPECT_EQ(s.data.at("cd").file, s.work + "/cd-near-optimal.h5");
  const auto runs = ExpandRuns(s);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].id, "cd/f-norm/s0");
  // The entry's overrides go together, after the study's, in their order.
  ASSERT_GE(runs[0].sets.size(), 2u);
  EXPECT_EQ(runs[0].sets[runs[0].sets.size() - 2], "masks.score=normalized");
  EXPECT_EQ(runs[0].sets.back(), "masks.lambda=1");
  EXPECT_EQ(runs[1].sets, s.train_sets);  // prompt-dt gets none of them

  auto refused = [&](json bad, const std::string& words) {
    try {
      LoadStudy(WriteStudy(dir, bad));
      ADD_FAILURE() << "accepted: " << bad.dump();
    } catch (const core::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  json bad = j;
  bad["groups"][0]["seed"] = 1;
  refused(bad, "unknown key 'seed' in groups[0]");
  bad = j;
  bad["methods"]["f-norm"]["set"].push_back("masks.lambdaa=2");
  refused(bad, "run cd/f-norm/s0");
  bad = j;
  bad["groups"].push_back(j["groups"][0]);
  refused(bad, "run cd/f-norm/s0 is declared twice");
  bad = j;
  bad["groups"][0]["methods"] = {"nope"};
  refused(bad, "no method entry 'nope'");
  bad = j;
  bad["evals"][0]["args"].push_back("--out");
  refused(bad, "evals[0].out");
  bad = j;
  bad["methods"]["f-norm"]["axis"] = {"masks.sparsity"};
  refused(bad, "methods.f-norm.axis names 'masks.sparsity', which the entry's 'set' does not override");
  bad = j;
  bad["reports"] = json::parse(R"([{"out": "r", "methods": ["f-norm", "mtbc"]}])");
  refused(bad, "reports[0].methods: no method entry 'mtbc'");
  bad["methods"]["mtbc"]["method"] = "mtbc";  // an entry no group runs: the report covers nothing
  bad["reports"][0]["methods"] = {"mtbc"};
  refused(bad, "reports[0] covers no run of the study");
  j["methods"]["f-norm"]["axis"] = {"masks.lambda"};
  j["reports"] = json::parse(R"([{"out": "r", "methods": ["prompt-dt"]}, {"out": "all", "data": ["cd"]}])");
  const StudySpec sa = LoadStudy(WriteStudy(dir, j));
  EXPECT_EQ(sa.methods.at("f-norm").axis, std::vector<std::string>{"masks.lambda"});
  const auto ra = ExpandRuns(sa);
  EXPECT_FALSE(sa.reports[0].Covers(ra[0]));  // cd/f-norm/s0
  EXPECT_TRUE(sa.reports[0].Covers(ra[1]));   // cd/prompt-dt/s0
  EXPECT_TRUE(sa.reports[1].Covers(ra[0]) && sa.reports[1].Covers(ra[1]));
}

// Runs `harmodt ARGS` in the background; returns its pid.
pid_t Start(const std::vector<std::string>& args) {
  const char* bin = std::getenv("HARMODT_BIN");
  std::vector<std::string> argv = {bin ? bin : "build/harmodt"};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, cargv[0], &fa, nullptr, cargv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Waits (at most `seconds`) until `ready` holds.
bool WaitFor(const std::function<bool()>& ready, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return ready();
}

int64_t Step(const std::string& run) {
  try {
    return fs::exists(run + "/checkpoint") ? run::Checkpoint::ReadHeader(run + "/checkpoint").step : 0;
  } catch (const std::exception&) {
    return 0;
  }
}

// True when nobody holds the run folder's lock (the killed runner's training has exited).
bool Unlocked(const std::string& dir) {
  const int fd = ::open((dir + "/.lock").c_str(), O_RDWR | O_CREAT, 0644);
  if (fd < 0) return false;
  const bool free = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
  ::close(fd);
  return free;
}

TEST(StudyCli, TinyStudyPlansRunsPublishesAndRefusesOtherNumerics) {
  const std::string dir = harmodt::testing::FreshTempDir("e2e", harmodt::testing::Create::kYes);
  const std::string work = dir + "/work";
  json j = TinyStudy(work);
  j["methods"]["f-norm"]["axis"] = {"masks.lambda"};  // a point on the report's masks.lambda axis
  j["reports"] = json::parse(R"([{"out": "report-prompt-dt", "methods": ["prompt-dt"]}])");
  const std::string file = WriteStudy(dir, j);
  // --plan touches nothing.
  auto r = RunCli("study " + file + " --plan");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(Count(r.out, "\ntodo "), 2u) << r.out;
  EXPECT_NE(r.out.find("to collect"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(work));

  r = RunCli("study " + file);
  ASSERT_EQ(r.code, 0) << r.out;
  for (const std::string run : {"cd/f-norm/s0", "cd/prompt-dt/s0"}) {
    ASSERT_TRUE(fs::exists(work + "/" + run + "/eval.json")) << run << r.out;
    const json p = json::parse(std::ifstream(work + "/" + run + "/provenance.json"));
    EXPECT_EQ(p["run"], run);
    EXPECT_EQ(p["steps"], 6);
    EXPECT_EQ(p["data"]["fnv1a64"].get<std::string>().size(), 16u);
    ASSERT_EQ(p["segments"].size(), 2u);  // train, then the evaluation
    EXPECT_EQ(p["segments"][0]["stage"], "train");
    EXPECT_EQ(p["segments"][1]["stage"], "eval eval.json");
    for (const auto& seg : p["segments"]) {
      EXPECT_FALSE(seg["build"]["commit"].get<std::string>().empty());
      EXPECT_TRUE(seg["build"]["dirty"].is_boolean());
      EXPECT_FALSE(seg["build"]["compiler"].get<std::string>().empty());
      EXPECT_FALSE(seg["machine"]["cpu_model"].get<std::string>().empty());
      EXPECT_FALSE(seg["machine"]["host"].get<std::string>().empty());
      EXPECT_FALSE(seg["blas"].get<std::string>().empty());
      EXPECT_EQ(seg["threads"], 1);
      EXPECT_TRUE(std::regex_match(seg["fingerprint"].get<std::string>(), std::regex("[0-9a-f]{16}")));
      EXPECT_TRUE(std::regex_match(seg["start"].get<std::string>(), std::regex("20\\d\\d-.*Z")));
      EXPECT_TRUE(seg.contains("end"));
    }
    EXPECT_EQ(p["segments"][0]["from_step"], 0);
    EXPECT_EQ(p["segments"][0]["to_step"], 6);
    for (const std::string f : {"eval.json", "provenance.json", "config.json", "metrics.jsonl"})
      EXPECT_TRUE(fs::exists(dir + "/published/runs/" + run + "/" + f)) << run << " " << f;
  }
  // The entry with an axis gets its point, as a sweep run's, in the work and the published folder.
  for (const std::string& d : {work + "/cd/f-norm/s0", dir + "/published/runs/cd/f-norm/s0"}) {
    ASSERT_TRUE(fs::exists(d + "/sweep_point.json")) << d;
    const json sp = json::parse(std::ifstream(d + "/sweep_point.json"));
    EXPECT_EQ(sp["sweep"], "tiny");
    EXPECT_EQ(sp["point"], json({{"masks.lambda", "1"}}));
  }
  EXPECT_FALSE(fs::exists(dir + "/published/runs/cd/prompt-dt/s0/sweep_point.json"));
  // The report that names one method entry reads that entry's runs only.
  const std::string md = Slurp(dir + "/published/report-prompt-dt/report.md");
  EXPECT_NE(md.find("prompt-dt"), std::string::npos) << md;
  EXPECT_EQ(md.find("harmodt-f"), std::string::npos) << md;
  // The masked run publishes its final task masks (the same as its checkpoint's); the other none.
  const std::string pub_f = dir + "/published/runs/cd/f-norm/s0";
  ASSERT_TRUE(fs::exists(pub_f + "/" + run::kMasksFile));
  EXPECT_FALSE(fs::exists(dir + "/published/runs/cd/prompt-dt/s0/" + run::kMasksFile));
  const auto from_work = RunCli("masks " + work + "/cd/f-norm/s0 --json");
  const auto from_pub = RunCli("masks " + pub_f + " --json");
  ASSERT_EQ(from_work.code, 0) << from_work.out;
  EXPECT_EQ(from_pub.out, from_work.out);
  const std::string exported = dir + "/exported.ckpt";
  ASSERT_EQ(RunCli("masks " + work + "/cd/f-norm/s0 --export " + exported).code, 0);
  EXPECT_EQ(Slurp(exported), Slurp(pub_f + "/" + run::kMasksFile));
  EXPECT_EQ(RunCli("masks " + work + "/cd/prompt-dt/s0 --export " + exported).code, 2);
  // The tied overrides reached the run's configuration.
  const json cfg = json::parse(std::ifstream(work + "/cd/f-norm/s0/config.json"));
  EXPECT_EQ(cfg["masks"]["score"], "normalized");
  EXPECT_DOUBLE_EQ(cfg["masks"]["lambda"].get<double>(), 1.0);
  r = RunCli("study " + file + " --plan");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(Count(r.out, "\ndone "), 2u) << r.out;
  // A rerun re-runs nothing: the logs do not grow.
  const auto size = fs::file_size(work + "/cd/f-norm/s0.log");
  r = RunCli("study " + file);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(fs::file_size(work + "/cd/f-norm/s0.log"), size);

  // A recorded run from a build of other numerics: a new run is refused (exit 2) unless allowed.
  json p = json::parse(std::ifstream(work + "/cd/prompt-dt/s0/provenance.json"));
  p["segments"][0]["fingerprint"] = "feedfacefeedface";
  std::ofstream(work + "/cd/prompt-dt/s0/provenance.json") << p.dump(2);
  j["groups"][0]["seeds"] = {0, 1};
  WriteStudy(dir, j);
  r = RunCli("study " + file + " --only prompt-dt/s1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("cd/prompt-dt/s0 (feedfacefeedface)"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(work + "/cd/prompt-dt/s1/eval.json"));

  // A training that exits 0 before its last step (here: a wrapper adds --stop-at 2) is not evaluated.
  const std::string wrapper = dir + "/stops-early.sh";
  const char* bin = std::getenv("HARMODT_BIN");
  std::ofstream(wrapper) << "#!/bin/sh\nif [ \"$1\" = train ]; then exec " << fs::absolute(bin).string()
                         << " \"$@\" --stop-at 2; fi\nexec " << fs::absolute(bin).string() << " \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  r = RunCli("study " + file + " --only prompt-dt/s1 --allow-mixed-numerics --exe " + wrapper);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("training stopped at step 2 of 6"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(work + "/cd/prompt-dt/s1/eval.json"));
  r = RunCli("study " + file + " --plan");
  EXPECT_NE(r.out.find("partial  cd/prompt-dt/s1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("step 2/6"), std::string::npos) << r.out;
  // Allowed, the real binary resumes it and evaluates it.
  r = RunCli("study " + file + " --only prompt-dt/s1 --allow-mixed-numerics");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("another numerics fingerprint"), std::string::npos) << r.out;
  const json p1 = json::parse(std::ifstream(work + "/cd/prompt-dt/s1/provenance.json"));
  ASSERT_EQ(p1["segments"].size(), 3u);  // train to step 2, train 2 -> 6, eval
  EXPECT_EQ(p1["segments"][1]["from_step"], 2);
  EXPECT_EQ(p1["segments"][1]["to_step"], 6);
}

// A report is written when the last run it covers lands, not only when the whole study is done: here
// the study's second run fails, and the report of the first run's method is there all the same.
TEST(StudyCli, AReportIsWrittenAsSoonAsItsRunsHaveLanded) {
  const std::string dir = harmodt::testing::FreshTempDir("early-report", harmodt::testing::Create::kYes);
  json j = TinyStudy(dir + "/work");
  j["jobs"] = 1;
  j["groups"][0]["methods"] = {"prompt-dt", "f-norm"};
  j["reports"] = json::parse(R"([{"out": "first", "methods": ["prompt-dt"]}, {"out": "all"}])");
  const std::string file = WriteStudy(dir, j);
  const std::string wrapper = dir + "/fails-f-norm.sh";
  const char* bin = std::getenv("HARMODT_BIN");
  std::ofstream(wrapper) << "#!/bin/sh\ncase \"$*\" in *f-norm*) exit 3;; esac\nexec "
                         << fs::absolute(bin).string() << " \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  const auto r = RunCli("study " + file + " --exe " + wrapper);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("cd/f-norm/s0"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(dir + "/published/first/report.md")) << r.out;
  EXPECT_NE(Slurp(dir + "/published/first/report.md").find("prompt-dt"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/published/all"));  // one of its runs failed
}

// Runs start as soon as the data sets they read are there: the second data set's collection (held
// back by a wrapper until the first data set's run has been evaluated) does not hold up that run.
// A data set that only an evaluation names ({data:NAME}) is collected too.
TEST(StudyCli, RunsTrainWhileAnotherDataSetIsStillCollected) {
  const std::string dir = harmodt::testing::FreshTempDir("pipelined", harmodt::testing::Create::kYes);
  const std::string work = dir + "/work";
  json j = TinyStudy(work);
  json slow = j["data"]["cd"];
  slow["file"] = "slow-near-optimal.h5";
  slow["collect"] = json::parse(R"(["--env", "cheetah-dir", "--collector", "scripted", "--quality",
      "near-optimal", "--episodes-per-task", "2", "--seed", "1", "--threads", "1", "--quiet",
      "--out", "slow-{quality}.h5"])");
  j["data"]["slow"] = slow;
  json prompts = slow;
  prompts["file"] = "prompts-near-optimal.h5";
  prompts["collect"][9] = "2";  // --seed 2
  prompts["collect"].back() = "prompts-{quality}.h5";
  j["data"]["prompts"] = prompts;
  j["evals"][0]["args"].push_back("--prompt-data");
  j["evals"][0]["args"].push_back("{data:prompts}");
  j["groups"] = json::parse(R"([{"name": "first", "data": "cd", "methods": ["prompt-dt"], "seeds": [0]},
                                {"name": "second", "data": "slow", "methods": ["prompt-dt"], "seeds": [0]}])");
  const std::string file = WriteStudy(dir, j);
  const std::string first_eval = work + "/cd/prompt-dt/s0/eval.json";
  const std::string wrapper = dir + "/slow-collect.sh";
  const char* bin = std::getenv("HARMODT_BIN");
  std::ofstream(wrapper) << "#!/bin/sh\ncase \"$1 $*\" in collect*slow-*)\n  i=0\n  while [ ! -f "
                         << first_eval << " ] && [ $i -lt 900 ]; do sleep 0.1; i=$((i+1)); done\n  [ -f "
                         << first_eval << " ] || echo held > " << dir << "/timed-out;;\nesac\nexec "
                         << fs::absolute(bin).string() << " \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  const auto r = RunCli("study " + file + " --exe " + wrapper);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/timed-out")) << "the first run waited for the second collection";
  for (const std::string f : {"cd-near-optimal.h5", "slow-near-optimal.h5", "prompts-near-optimal.h5"})
    EXPECT_TRUE(fs::exists(work + "/" + f)) << f;
  EXPECT_TRUE(fs::exists(work + "/slow/prompt-dt/s0/eval.json")) << r.out;
  const json p = json::parse(std::ifstream(work + "/slow/prompt-dt/s0/provenance.json"));
  EXPECT_EQ(p["data"]["name"], "slow");
  EXPECT_EQ(p["data"]["fnv1a64"].get<std::string>().size(), 16u);
}

// A data set with "shards": 2 is collected by two `collect --shard K/2` jobs, then by its own
// command, which finds every task in the parts and writes the file that one collection writes.
TEST(StudyCli, AShardedCollectionWritesTheFileOneProcessWrites) {
  const std::string dir = harmodt::testing::FreshTempDir("shards", harmodt::testing::Create::kYes);
  const std::string work = dir + "/work";
  json j = TinyStudy(work);
  json bad = j;
  bad["data"]["cd"]["shards"] = 2;  // no --resume in its command
  const std::string bad_file = WriteStudy(dir + "/bad", bad);
  auto r = RunCli("study " + bad_file + " --plan");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("data.cd.shards: the collect command must have --resume"), std::string::npos) << r.out;

  j["data"]["cd"]["collect"].push_back("--resume");
  j["data"]["cd"]["shards"] = 2;
  j["groups"][0]["methods"] = {"prompt-dt"};
  const std::string file = WriteStudy(dir, j);
  r = RunCli("study " + file + " --plan");
  EXPECT_NE(r.out.find("to collect in 2 shards "), std::string::npos) << r.out;
  // The first shard by hand (as a runner stopped after it would leave it): --plan counts its task.
  std::string shard = "collect";
  for (const auto& a : j["data"]["cd"]["collect"]) {
    const std::string arg = a.get<std::string>();
    shard += " " + (arg == "cd-{quality}.h5" ? work + "/cd-{quality}.h5" : arg);
  }
  fs::create_directories(work);
  r = RunCli(shard + " --shard 1/2");
  ASSERT_EQ(r.code, 0) << r.out;
  r = RunCli("study " + file + " --plan");
  EXPECT_NE(r.out.find("to collect in 2 shards (1 task done so far)"), std::string::npos) << r.out;
  r = RunCli("study " + file + " --data-only");
  ASSERT_EQ(r.code, 0) << r.out;
  for (int k : {1, 2}) {
    const std::string log = Slurp(work + "/collect-cd.shard-" + std::to_string(k) + ".log");
    EXPECT_NE(log.find("--shard " + std::to_string(k) + "/2"), std::string::npos) << log;
  }
  EXPECT_EQ(Slurp(work + "/collect-cd.log").find("--shard"), std::string::npos);
  ASSERT_TRUE(fs::exists(work + "/cd-near-optimal.h5")) << r.out;
  EXPECT_FALSE(fs::exists(work + "/cd-near-optimal.h5.parts"));

  // The same command in one process, elsewhere.
  const std::string at = work + "/cd-{quality}.h5";
  r = RunCli(shard.replace(shard.find(at), at.size(), dir + "/one-{quality}.h5"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(Slurp(dir + "/one-near-optimal.h5"), Slurp(work + "/cd-near-optimal.h5"));
}

TEST(StudyCli, ResumesAfterAKillMidRunAndBetweenRunsWithTheSameResult) {
  const std::string dir = harmodt::testing::FreshTempDir("kill", harmodt::testing::Create::kYes);
  const std::string work = dir + "/work";
  json j = TinyStudy(work);
  j["jobs"] = 1;
  j["train"]["steps"] = 1500;
  j["groups"] = json::parse(R"([{"name": "kill", "data": "cd", "methods": ["f-norm"], "seeds": [5, 6]}])");
  const std::string file = WriteStudy(dir, j);
  const std::string a = work + "/cd/f-norm/s5", b = work + "/cd/f-norm/s6";
  // Kill the runner (SIGKILL: no handler runs) while the first run trains.
  pid_t pid = Start({"study", file});
  ASSERT_TRUE(WaitFor([&] { return Step(a) >= 2; }, 300)) << Slurp(a + ".log");
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ASSERT_TRUE(WaitFor([&] { return Unlocked(a); }, 60));  // its training checkpointed and stopped
  const int64_t stopped = Step(a);
  EXPECT_LT(stopped, 1500);
  EXPECT_FALSE(fs::exists(a + "/eval.json"));
  auto r = RunCli("study " + file + " --plan");
  EXPECT_NE(r.out.find("partial  cd/f-norm/s5"), std::string::npos) << r.out;
  // Again once the first run is evaluated: the second may have started.
  pid = Start({"study", file});
  ASSERT_TRUE(WaitFor([&] { return fs::exists(a + "/eval.json"); }, 300)) << Slurp(a + ".log");
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  fs::create_directories(b);
  ASSERT_TRUE(WaitFor([&] { return Unlocked(b); }, 60));
  const auto size = fs::file_size(a + ".log");
  r = RunCli("study " + file);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(fs::file_size(a + ".log"), size);  // the finished run is not run again
  ASSERT_TRUE(fs::exists(b + "/eval.json"));
  const std::string log = Slurp(a + ".log");
  EXPECT_EQ(Count(log, " train --data "), 2u) << log;  // trained in two parts
  EXPECT_EQ(Count(log, " eval "), 1u) << log;
  // The same study in another folder, never killed, ends with the same evaluation.
  json ref = j;
  ref["work"] = dir + "/ref";
  ref["publish"] = "ref-published";
  ref["groups"][0]["seeds"] = {5};
  const std::string ref_file = dir + "/ref-study.json";
  std::ofstream(ref_file) << ref.dump(2);
  r = RunCli("study " + ref_file);
  ASSERT_EQ(r.code, 0) << r.out;
  const json killed = json::parse(std::ifstream(a + "/eval.json"));
  const json clean = json::parse(std::ifstream(dir + "/ref/cd/f-norm/s5/eval.json"));
  EXPECT_EQ(killed["suite"], clean["suite"]);
  EXPECT_EQ(killed["tasks"], clean["tasks"]);
  const json prov = json::parse(std::ifstream(a + "/provenance.json"));
  ASSERT_GE(prov["segments"].size(), 3u);
  EXPECT_EQ(prov["segments"][0]["stopped"], "runner killed");
  EXPECT_EQ(prov["segments"][1]["from_step"], stopped);
}

}  // namespace
}  // namespace harmodt::study

namespace harmodt::study {
namespace {

// An mtiql method entry runs as any other: --plan shows it todo, partial (a training stopped early,
// with its step) and done, and its run publishes the usual light files.
TEST(StudyCli, MtiqlEntryPlansRunsAndShowsItsStates) {
  const std::string dir = harmodt::testing::FreshTempDir("mtiql", harmodt::testing::Create::kYes);
  const std::string work = dir + "/work";
  json j = TinyStudy(work);
  j["methods"] =
      json::parse(R"({"mtiql": {"method": "mtiql", "set": ["iql.hidden=8", "iql.batch_size=8"]}})");
  j["train"]["set"] = {"train.checkpoint_every=2", "train.log_every=2"};
  j["groups"][0]["methods"] = {"mtiql"};
  const std::string file = WriteStudy(dir, j);
  auto r = RunCli("study " + file + " --plan");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("todo     cd/mtiql/s0"), std::string::npos) << r.out;
  const std::string wrapper = dir + "/stops-early.sh";
  const char* bin = std::getenv("HARMODT_BIN");
  ASSERT_NE(bin, nullptr);
  std::ofstream(wrapper) << "#!/bin/sh\nif [ \"$1\" = train ]; then exec " << fs::absolute(bin).string()
                         << " \"$@\" --stop-at 2; fi\nexec " << fs::absolute(bin).string() << " \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  r = RunCli("study " + file + " --exe " + wrapper);
  EXPECT_EQ(r.code, 1) << r.out;
  r = RunCli("study " + file + " --plan");
  EXPECT_NE(r.out.find("partial  cd/mtiql/s0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("step 2/6"), std::string::npos) << r.out;
  r = RunCli("study " + file);
  ASSERT_EQ(r.code, 0) << r.out;
  r = RunCli("study " + file + " --plan");
  EXPECT_NE(r.out.find("done     cd/mtiql/s0"), std::string::npos) << r.out;
  const json e = json::parse(std::ifstream(dir + "/published/runs/cd/mtiql/s0/eval.json"));
  EXPECT_EQ(e["method"], "mtiql");
  EXPECT_EQ(e["step"], 6);
  EXPECT_EQ(json::parse(std::ifstream(work + "/cd/mtiql/s0/config.json"))["iql"]["hidden"], 8);
}

}  // namespace
}  // namespace harmodt::study
