// Several ranks (docs/distributed.md):
//   - W = 2 Gloo ranks on loopback (threads of this process) give bit-identical parameters, Adam
//     moments and masks to one process with B = 2, mask updates (sharded by task) included;
//   - a checkpoint written by 2 ranks resumes on 1 process, bit-identically;
//   - through the CLI: `--nproc 2` equals `--set train.tasks_per_iter=2`, a killed rank ends the
//     job naming it, within a bounded time, and a taken port is named.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

#include "harmodt/data/synthetic.h"
#include "harmodt/dist/group.h"
#include "harmodt/dist/launch.h"
#include "harmodt/train/trainer.h"
#include "support/cli.h"
#include "support/ranks.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::train {
namespace {

using harmodt::testing::FreshTempDir;
using harmodt::testing::OnRanks;

using harmodt::testing::SyntheticTasks;
using harmodt::testing::TinyRunConfig;

// A trainer of rank `g` built on a rank thread: one at a time, since the model's initialisation
// draws from torch's global generator (separate processes each have their own).
std::unique_ptr<Trainer> RankTrainer(const run::RunConfig& c, const data::Dataset& ds, dist::Group& g) {
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  return std::make_unique<Trainer>(c, ds, &g);
}

void ExpectSameState(Trainer& a, Trainer& b) {
  const auto& pa = a.optimizer().params();
  const auto& pb = b.optimizer().params();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t k = 0; k < pa.size(); ++k) {
    EXPECT_TRUE(torch::equal(pa[k].tensor, pb[k].tensor)) << pa[k].name;
    EXPECT_TRUE(torch::equal(a.optimizer().exp_avg()[k], b.optimizer().exp_avg()[k])) << pa[k].name;
    EXPECT_TRUE(torch::equal(a.optimizer().exp_avg_sq()[k], b.optimizer().exp_avg_sq()[k])) << pa[k].name;
  }
  EXPECT_EQ(a.task_masks().bits(), b.task_masks().bits());
  EXPECT_EQ(a.optimizer().step(), b.optimizer().step());
}

// The core claim: W ranks with B = W are one process with B = W (two-term sums commute exactly),
// mask updates and the sharded harmony score included.
void ExpectRanksEqualOneProcess(const std::string& method) {
  const auto ds = SyntheticTasks(3);
  const run::RunConfig c = TinyRunConfig(method, 24, 2);  // mask updates (or harmony scores) at 6, 12, 18, 24
  Trainer one(c, ds);
  one.Run(FreshTempDir("one"), false);
  const std::string dir = FreshTempDir("ranks");
  std::vector<std::unique_ptr<Trainer>> ranks(2);
  OnRanks(2, [&](int r, dist::Group& g) {
    ranks[r] = RankTrainer(c, ds, g);
    ranks[r]->Run(dir, false);
  });
  ASSERT_TRUE(ranks[0] && ranks[1]);
  ExpectSameState(one, *ranks[0]);
  ExpectSameState(one, *ranks[1]);
}

TEST(Ranks, TwoGlooRanksEqualOneProcessWithTwoTasksPerIteration) { ExpectRanksEqualOneProcess("harmodt-f"); }

TEST(Ranks, DenseMethodOnTwoRanksEqualsOneProcess) { ExpectRanksEqualOneProcess("prompt-dt"); }

TEST(Ranks, ShardedMaskUpdateRecordsEqualTheSingleProcess) {
  const auto ds = SyntheticTasks(4);
  const run::RunConfig c = TinyRunConfig("harmodt-m", 12, 2);
  const std::string one_dir = FreshTempDir("one"), dir = FreshTempDir("ranks");
  Trainer one(c, ds);
  one.Run(one_dir, false);
  OnRanks(2, [&](int r, dist::Group& g) { RankTrainer(c, ds, g)->Run(dir, false); });
  // The mask-interval records (changed entries, parts of H, agreement share, harmony) agree.
  auto records = [](const std::string& path) {
    std::vector<std::string> out;
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);)
      if (line.find("masks/changed") != std::string::npos) out.push_back(line);
    return out;
  };
  const auto a = records(one_dir + "/metrics.jsonl"), b = records(dir + "/metrics.jsonl");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a, b);
}

TEST(Ranks, CheckpointOfTwoRanksResumesOnOneProcess) {
  const auto ds = SyntheticTasks(3);
  const run::RunConfig c = TinyRunConfig("harmodt-f", 30, 2);
  Trainer straight(c, ds);
  straight.Run(FreshTempDir("straight"), false);
  const std::string dir = FreshTempDir("cut");
  OnRanks(2, [&](int r, dist::Group& g) { RankTrainer(c, ds, g)->Run(dir, false, /*stop_at=*/14); });
  Trainer rest(c, ds);  // one process takes over at step 14 (two mask updates behind it)
  rest.Run(dir, false);
  EXPECT_EQ(rest.step(), 30);
  ExpectSameState(straight, rest);
}

TEST(Ranks, ShardsCoverEveryItemOnce) {
  for (int count : {1, 3, 10, 50})
    for (int W : {1, 2, 3, 7}) {
      int next = 0;
      for (int r = 0; r < W; ++r) {
        const dist::Shard s = dist::ShardOf(count, r, W);
        EXPECT_EQ(s.begin, next);
        EXPECT_LE(s.size(), (count + W - 1) / W);
        EXPECT_GE(s.size(), count / W);
        next = s.end;
      }
      EXPECT_EQ(next, count);
    }
}

// --- Through the CLI: the launcher, a killed rank, a taken port -------------------------------

const std::string kTiny =
    "--data synthetic --synthetic-tasks 3 --method harmodt-f --threads 1 --quiet --set model.preset=tiny "
    "--set model.context=5 --set model.prompt_length=2 --set model.max_ep_len=64 --set train.batch_size=4 "
    "--set masks.interval=6 --set masks.eta_max=30 --set masks.sparsity=0.3 ";

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Launch, NprocTwoWritesTheCheckpointOfTwoTasksPerIteration) {
  const std::string a = FreshTempDir("nproc"), b = FreshTempDir("single");
  const auto ra = harmodt::testing::RunCli("train " + kTiny + "--steps 24 --nproc 2 --out " + a);
  ASSERT_EQ(ra.code, 0) << ra.out;
  EXPECT_NE(ra.out.find("started 2 ranks"), std::string::npos) << ra.out;
  const auto rb =
      harmodt::testing::RunCli("train " + kTiny + "--steps 24 --set train.tasks_per_iter=2 --out " + b);
  ASSERT_EQ(rb.code, 0) << rb.out;
  const std::string ca = Slurp(a + "/checkpoint"), cb = Slurp(b + "/checkpoint");
  ASSERT_FALSE(ca.empty());
  EXPECT_TRUE(ca == cb) << "the checkpoints of --nproc 2 and tasks_per_iter=2 differ";
  EXPECT_EQ(Slurp(a + "/config.json"), Slurp(b + "/config.json"));
}

TEST(Launch, AKilledRankEndsTheJobNamingIt) {
  const std::string dir = FreshTempDir("killed", harmodt::testing::Create::kYes);
  const char* bin = std::getenv("HARMODT_BIN");
  const std::string err = dir + "/stderr.txt", rc = dir + "/rc.txt";
  const std::string cmd = "(" + std::string(bin ? bin : "build/harmodt") + " train " + kTiny +
                          "--steps 100000000 --nproc 2 --out " + dir + "/run 2>" + err + "; echo $? >" + rc +
                          ") >/dev/null &";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto t0 = std::chrono::steady_clock::now();
  const auto waited = [&] { return std::chrono::steady_clock::now() - t0; };
  std::smatch m;
  std::string text;
  const std::regex pids(R"(pids (\d+) (\d+))");
  while (!std::regex_search(text = Slurp(err), m, pids) && waited() < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(std::regex_search(text, m, pids)) << text;
  const pid_t victim = std::stoi(m[2].str());
  // Let the ranks get into training (the first metrics records), then kill rank 1.
  while (!std::filesystem::exists(dir + "/run/metrics.jsonl") && waited() < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  const auto killed_at = std::chrono::steady_clock::now();
  while (Slurp(rc).empty() && std::chrono::steady_clock::now() - killed_at < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  const std::string code = Slurp(rc), out = Slurp(err);
  ASSERT_FALSE(code.empty()) << "the job did not end within 60 s of the kill\n" << out;
  EXPECT_EQ(std::stoi(code), 128 + SIGKILL) << out;
  EXPECT_NE(out.find("rank 1 (pid " + m[2].str() + ") was killed by signal 9"), std::string::npos) << out;
  EXPECT_LT(took, 30.0) << out;
}

TEST(Launch, ATakenPortIsNamed) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(listen(fd, 4), 0);
  ASSERT_EQ(getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  const int port = ntohs(a.sin_port);
  const std::string dir = FreshTempDir("port");
  const auto t0 = std::chrono::steady_clock::now();
  const auto r =
      harmodt::testing::RunCli("train " + kTiny + "--steps 10 --nproc 2 --out " + dir,
                               "HARMODT_DIST_TIMEOUT=20 MASTER_PORT=" + std::to_string(port) + " ");
  close(fd);
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("127.0.0.1:" + std::to_string(port)), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("MASTER_PORT"), std::string::npos) << r.out;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 60.0);
}

}  // namespace
}  // namespace harmodt::train
