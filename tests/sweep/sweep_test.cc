// harmodt sweep: bad grid keys and values are exit code 2 naming them (before anything runs), a dry
// run lists the grid x methods x seeds points in their folders, and a tiny real sweep on cheetah-dir
// trains and evaluates every point, writes sweep_point.json / sweep.json, skips finished points on a
// rerun, and stops with exit code 1 naming the run and its log when a child fails.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "harmodt/report/runs.h"
#include "support/cli.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;

using harmodt::testing::RunCli;
using Result = harmodt::testing::CliResult;

std::string Tmp(const std::string& name) { return harmodt::testing::FreshTempDir("sweep_" + name); }

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(SweepCli, BadGridKeyOrValueIsUsageErrorNamingIt) {
  const std::string out = Tmp("bad");
  const std::string base = "sweep --data synthetic --method harmodt-f --out " + out + " ";
  for (const std::string flags :
       {"--grid masks.sparsty=0.1", "--grid masks.sparsity=1.5", "--grid model.preset=small,huge"}) {
    auto r = RunCli(base + flags);
    EXPECT_EQ(r.code, 2) << flags << ": " << r.out;
    const std::string kv = flags.substr(7, flags.find('=') - 7);  // the key after "--grid "
    EXPECT_NE(r.out.find(kv), std::string::npos) << flags << ": " << r.out;
  }
  for (const std::string flags :
       {"--grid masks.sparsity", "--grid masks.sparsity=0.1,0.1", "--grid train.seed=1,2"}) {
    auto r = RunCli(base + flags + " --dry-run");
    EXPECT_EQ(r.code, 2) << flags << ": " << r.out;
    EXPECT_NE(r.out.find("--grid"), std::string::npos) << flags << ": " << r.out;
  }
  auto r = RunCli(base + "--grid masks.lambda=1 --set masks.intervall=5 --dry-run");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("masks.intervall"), std::string::npos) << r.out;
  r = RunCli("sweep --data synthetic --method harmodt-x --out " + out + " --grid masks.lambda=1 --dry-run");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--method"), std::string::npos) << r.out;
  r = RunCli(base + "--grid masks.lambda=1");  // synthetic data has no environment for eval
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--data"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));  // nothing started
}

TEST(SweepCli, DryRunListsEveryPointInItsFolder) {
  const std::string out = Tmp("dry");
  // One point already finished: listed as skipped, with no commands.
  const std::string done = out + "/harmodt-f/masks.sparsity=0.1,masks.lambda=1/s0";
  fs::create_directories(done);
  std::ofstream(done + "/eval.json") << "{}";
  auto r =
      RunCli("sweep --data synthetic --method harmodt-f,harmodt-m --out " + out +
             " --grid masks.sparsity=0.1,0.3,0.5 --grid masks.lambda=1,10 --seeds 0,2 --steps 50 --threads 1"
             " --set model.preset=tiny --dry-run");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("24 points (6 grid points x 2 methods x 2 seeds), 1 done"), std::string::npos)
      << r.out;
  EXPECT_EQ(Count(r.out, "\n["), 24u) << r.out;
  EXPECT_EQ(Count(r.out, " train --data synthetic"), 23u) << r.out;
  EXPECT_EQ(Count(r.out, " eval "), 23u) << r.out;
  EXPECT_NE(r.out.find(done + " (done"), std::string::npos) << r.out;
  for (const std::string m : {"harmodt-f", "harmodt-m"})
    for (const std::string s : {"0.1", "0.3", "0.5"})
      for (const std::string l : {"1", "10"})
        for (const std::string seed : {"0", "2"}) {
          const std::string dir = out + "/" + m + "/masks.sparsity=" + s + ",masks.lambda=" + l + "/s" + seed;
          EXPECT_EQ(Count(r.out, "] " + dir + "\n") + Count(r.out, "] " + dir + " (done"), 1u) << dir;
          if (dir == done) continue;
          EXPECT_NE(r.out.find("--method " + m + " --seed " + seed + " --out " + dir + " --quiet --steps 50"),
                    std::string::npos)
              << dir << "\n"
              << r.out;
          EXPECT_NE(
              r.out.find("--set masks.sparsity=" + s + " --set masks.lambda=" + l + " >> " + dir + ".log"),
              std::string::npos)
              << dir;
        }
  EXPECT_FALSE(fs::exists(out + "/sweep.json"));  // a dry run writes nothing
}

TEST(SweepCli, TinySweepTrainsEvaluatesResumesAndStopsOnFailure) {
  const std::string work = Tmp("e2e");
  fs::create_directories(work);
  const std::string data = work + "/cd.h5";
  auto r = RunCli(
      "collect --env cheetah-dir --collector scripted --quality near-optimal --episodes-per-task 2 "
      "--seed 0 --threads 1 --quiet --out " +
      data);
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string out = work + "/sweep";
  const std::string cmd = "sweep --data " + data + " --method harmodt-f --out " + out +
                          " --grid masks.sparsity=0.2,0.5 --steps 4 --threads 1 --eval-episodes 1 --jobs 2"
                          " --set model.preset=tiny --set model.context=4 --set train.warmup=1"
                          " --set masks.interval=2 --set masks.eta_max=10";
  r = RunCli(cmd);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("2/2 points done"), std::string::npos) << r.out;
  for (const std::string s : {"0.2", "0.5"}) {
    const std::string run = out + "/harmodt-f/masks.sparsity=" + s + "/s0";
    ASSERT_TRUE(fs::exists(run + "/eval.json")) << run;
    const auto sp = nlohmann::json::parse(std::ifstream(run + "/sweep_point.json"));
    EXPECT_EQ(sp["sweep"], out);
    EXPECT_TRUE(sp["point"]["masks.sparsity"].is_number());
    EXPECT_DOUBLE_EQ(sp["point"]["masks.sparsity"].get<double>(), std::stod(s));
    const auto cfg = nlohmann::json::parse(std::ifstream(run + "/config.json"));
    EXPECT_DOUBLE_EQ(cfg["masks"]["sparsity"].get<double>(), std::stod(s));
    EXPECT_EQ(cfg["model"]["preset"], "tiny");
    const harmodt::report::RunInfo info = harmodt::report::LoadRunInfo(run);
    EXPECT_EQ(info.sweep_point.at("masks.sparsity"), s);
    EXPECT_EQ(info.name, "harmodt-f/masks.sparsity=" + s + "/s0");
    ASSERT_TRUE(fs::exists(run + ".log"));
    std::stringstream log;
    log << std::ifstream(run + ".log").rdbuf();
    EXPECT_NE(log.str().find("\nwall: train "), std::string::npos) << log.str();  // after the eval
    EXPECT_NE(log.str().find(" s (this invocation)\n"), std::string::npos) << log.str();
  }
  const auto sj = nlohmann::json::parse(std::ifstream(out + "/sweep.json"));
  EXPECT_EQ(sj["total"], 2);
  EXPECT_EQ(sj["done"], 2);
  ASSERT_EQ(sj["points"].size(), 2u);
  for (const auto& p : sj["points"]) {
    EXPECT_EQ(p["status"], "done");
    EXPECT_TRUE(p["suite_mean"].is_number());
  }
  // A rerun skips both points: the logs do not grow.
  const auto size = fs::file_size(out + "/harmodt-f/masks.sparsity=0.2/s0.log");
  r = RunCli(cmd);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(fs::file_size(out + "/harmodt-f/masks.sparsity=0.2/s0.log"), size);
  // A child that fails (the data file is not HDF5) stops the sweep: exit 1 naming the run and its log.
  const std::string bad = work + "/bad.h5";
  std::ofstream(bad) << "not hdf5\n";
  const std::string failed = work + "/failed";
  r = RunCli("sweep --data " + bad + " --method harmodt-f --out " + failed +
             " --grid masks.sparsity=0.2,0.5 --steps 2 --threads 1 --set model.preset=tiny");
  EXPECT_EQ(r.code, 1) << r.out;
  const std::string run = failed + "/harmodt-f/masks.sparsity=0.2/s0";
  EXPECT_NE(r.out.find(run + ".log"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("train"), std::string::npos) << r.out;
  const auto fj = nlohmann::json::parse(std::ifstream(failed + "/sweep.json"));
  EXPECT_EQ(fj["points"][0]["status"], "failed");
  EXPECT_EQ(fj["points"][1]["status"], "pending");  // never started (--jobs 1)
}

}  // namespace
