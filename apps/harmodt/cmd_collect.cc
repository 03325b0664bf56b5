// harmodt collect: builds an offline dataset for an env family (SAC replay for locomotion, the
// scripted-expert noise curriculum for manipulation) and writes it with data::WriteHdf5.
// Besides FILE.h5 it writes FILE.h5.report.json (resolved config + per-task halves) and, for
// SAC, the learning curve FILE.h5.curve.jsonl; finished tasks are checkpointed in FILE.h5.parts/
// until the run completes (--resume reuses them; --shard K/N fills them for one share of the
// tasks and writes nothing else; docs/collect.md).
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "commands.h"
#include "harmodt/collect/collector.h"
#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/progress.h"
#include "harmodt/core/text.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/envs/env.h"

namespace harmodt::cli {
namespace {

struct CollectFlags {
  std::string env, quality, out, tasks, collector = "auto", device = "cpu", log, shard;
  int64_t episodes = 0, transitions = 0, expert_episodes = -1;
  uint64_t seed = 0;
  int threads = 1, num_envs = 4, prompt_episodes = 5;
  bool json = false, quiet = false, resume = false;
  std::vector<std::string> sets;
};

// "K/N" with 1 <= K <= N <= 1000.
std::pair<int, int> ParseShard(const std::string& text) {
  const size_t slash = text.find('/');
  int k = 0, n = 0;
  size_t used_k = 0, used_n = 0;
  try {
    if (slash != std::string::npos) {
      k = std::stoi(text.substr(0, slash), &used_k);
      n = std::stoi(text.substr(slash + 1), &used_n);
    }
  } catch (const std::exception&) {
    used_k = 0;
  }
  HARMODT_REQUIRE(slash != std::string::npos && used_k == slash && used_k > 0 &&
                      used_n == text.size() - slash - 1 && used_n > 0 && k >= 1 && k <= n && n <= 1000,
                  "--shard {}: expected K/N with 1 <= K <= N <= 1000 (e.g. 1/2)", text);
  return {k, n};
}

collect::CollectConfig MakeConfig(const CollectFlags& f, const envs::Family& fam, collect::CollectorKind kind,
                                  bool want_expert) {
  HARMODT_REQUIRE(!(f.episodes > 0 && f.transitions > 0),
                  "--episodes-per-task and --transitions-per-task are exclusive; give one");
  collect::CollectConfig cfg;
  cfg.tasks = core::SplitList(f.tasks, "--tasks");
  for (const auto& t : cfg.tasks) fam.TaskIndex(t);  // UsageError naming the task
  cfg.episodes_per_task = f.episodes;
  cfg.transitions_per_task = f.transitions;
  cfg.expert_episodes = f.expert_episodes;
  cfg.seed = f.seed;
  cfg.threads = f.threads;
  cfg.device = f.device;
  cfg.num_envs = f.num_envs;
  cfg.prompt_episodes = f.prompt_episodes;
  cfg.progress = !f.quiet;
  cfg.resume = f.resume;
  if (!f.shard.empty()) {
    const auto [k, n] = ParseShard(f.shard);
    cfg.shard = k - 1, cfg.shards = n;
    cfg.resume = true;  // a shard always keeps its finished tasks, and never touches the others'
  }
  cfg.ApplyOverrides(f.sets);
  cfg.ResolveExpertEpisodes(fam, kind, want_expert);
  return cfg;  // validated once the caller has set parts_dir
}

void PrintReportRow(const collect::TaskReport& r) {
  const auto range = [](const collect::SliceStats& s) {
    return fmt::format("{:.0f}..{:.0f}", s.min_return, s.max_return);
  };
  core::PrintAboveProgress(  // the progress bar's line is cleared first
      stdout,
      fmt::format("{:<26} {:>7} {:>10.2f} {:>13} {:>6.3f} {:>10.2f} {:>13} {:>6.3f} {:>10.2f} {:>6.3f} "
                  "{:>9} {:>8.1f}",
                  r.task, r.first_half.episodes + r.second_half.episodes, r.first_half.mean_return,
                  range(r.first_half), r.first_half.success_rate, r.second_half.mean_return,
                  range(r.second_half), r.second_half.success_rate, r.final_policy.mean_return,
                  r.final_policy.success_rate, r.env_steps, r.seconds));
}

// The table's legend and header.
void PrintReportHeader() {
  std::printf(
      "1st_* / 2nd_*: the first / second half of the task's collected episodes: mean return, return "
      "range (min..max), success rate (sr);\nfinal_ret / fin_sr: the final policy's episodes (quality "
      "expert); env_steps and seconds: the task's whole collection\n");
  std::printf("%-26s %7s %10s %13s %6s %10s %13s %6s %10s %6s %9s %8s\n", "task", "episodes", "1st_return",
              "1st_range", "1st_sr", "2nd_return", "2nd_range", "2nd_sr", "final_ret", "fin_sr", "env_steps",
              "seconds");
  std::fflush(stdout);
}

void RunCollect(const CollectFlags& f) {
  const envs::Family& fam = envs::FindFamily(f.env);
  HARMODT_REQUIRE(!f.quality.empty(), "--quality: give near-optimal, sub-optimal or expert");
  std::vector<collect::Quality> qualities;
  for (const auto& q : core::SplitList(f.quality, "--quality")) qualities.push_back(collect::ParseQuality(q));
  std::vector<std::string> outs;
  for (auto q : qualities) outs.push_back(collect::OutputPath(f.out, q, qualities.size()));
  const collect::CollectorKind kind = collect::ResolveCollector(f.collector, fam);
  bool want_expert = false;
  for (auto q : qualities) want_expert = want_expert || q == collect::Quality::kExpert;
  collect::CollectConfig cfg = MakeConfig(f, fam, kind, want_expert);
  cfg.parts_dir = outs[0] + ".parts";
  cfg.Validate();
  if (kind == collect::CollectorKind::kSac) {
    cfg.log_path = f.log.empty() ? outs[0] + ".curve.jsonl" : f.log;
    if (cfg.shards == 1) {  // a shard writes its tasks' curves in the parts folder only
      std::ofstream truncate(cfg.log_path, f.resume ? std::ios::app : std::ios::trunc);
      HARMODT_REQUIRE(truncate.good(), "--log {}: cannot open for writing", cfg.log_path);
    }
  }
  if (!f.json && f.episodes == 0 && f.transitions == 0)  // the default run length is long: say it
    std::fprintf(stderr,
                 "collect: %lld env steps per task (the default for %s; --episodes-per-task or "
                 "--transitions-per-task sets it)\n",
                 static_cast<long long>(collect::CollectConfig::DefaultTransitions(fam, kind)),
                 fam.name.c_str());
  if (!f.json) PrintReportHeader();
  auto tasks = collect::CollectFamily(fam, kind, cfg, [&](const collect::TaskCollection& c) {
    if (!f.json) PrintReportRow(c.report);
  });
  if (cfg.shards > 1) {  // the parts stay for the collection of the whole list
    std::printf(
        "shard %s: %zu tasks in %s; the same command without --shard (with --resume) writes the data\n",
        f.shard.c_str(), tasks.size(), cfg.parts_dir.c_str());
    return;
  }
  nlohmann::json report = collect::CollectionReport(fam, kind, cfg, tasks);
  for (size_t i = 0; i < qualities.size(); ++i) {
    data::WriteHdf5(outs[i], collect::AssembleDataset(fam, tasks, qualities[i], kind, f.seed));
    report["outputs"][collect::QualityName(qualities[i])] = outs[i];
    if (!f.json) std::printf("wrote %s (%s)\n", outs[i].c_str(), collect::QualityName(qualities[i]).c_str());
  }
  core::WriteFileAtomic(outs[0] + ".report.json", [&](std::ostream& os) { os << report.dump(2) << '\n'; });
  std::filesystem::remove_all(cfg.parts_dir);  // the outputs are complete: drop the checkpoints
  if (f.json) std::printf("%s\n", report.dump(2).c_str());
}

}  // namespace

void AddCollectCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("collect", "collect an offline dataset (SAC replay or scripted-expert curriculum)");
  auto f = std::make_shared<CollectFlags>();
  cmd->add_option("--env", f->env, "env family (harmodt envs list)")->required();
  cmd->add_option("--quality", f->quality, "near-optimal, sub-optimal or expert (comma list allowed)")
      ->required();
  cmd->add_option("--out", f->out, "output .h5 file; may contain {quality}")->required();
  cmd->add_option("--tasks", f->tasks, "comma-separated task names (default: all tasks of the family)");
  cmd->add_option("--episodes-per-task", f->episodes,
                  "run length in episodes per task (default: 100 episodes' worth of env steps per task for "
                  "the scripted collector, 200 for SAC)")
      ->check(kCount);
  cmd->add_option("--transitions-per-task", f->transitions,
                  "run length in env steps per task (default: see --episodes-per-task)")
      ->check(kCount);
  cmd->add_option("--seed", f->seed, "run seed")->capture_default_str();
  cmd->add_option(
         "--threads", f->threads,
         "LibTorch/OpenMP threads of the SAC learner (0 = all cores); 1 by default, since SAC's small "
         "networks run faster on one thread (README \"Threads\")")
      ->capture_default_str()
      ->check(kThreads);
  cmd->add_option("--device", f->device, "SAC learner device: cpu or cuda[:N]")->capture_default_str();
  cmd->add_option("--collector", f->collector, "auto, sac or scripted")->capture_default_str();
  cmd->add_option("--num-envs", f->num_envs, "SAC: environments stepped together per task")
      ->capture_default_str();
  cmd->add_option("--prompt-episodes", f->prompt_episodes, "held-out expert prompt episodes per task")
      ->capture_default_str();
  cmd->add_option("--expert-episodes", f->expert_episodes,
                  "final-policy episodes per task for quality expert (default: as many as the run)");
  cmd->add_option("--log", f->log, "SAC learning curve jsonl (default: OUT.curve.jsonl)");
  cmd->add_option("--set", f->sets, "override sac.KEY=VALUE or curriculum.KEY=VALUE (repeatable)");
  cmd->add_flag("--json", f->json, "print the report as JSON instead of a table");
  cmd->add_flag("--quiet", f->quiet, "no progress bar");
  cmd->add_option("--shard", f->shard,
                  "K/N: collect only the tasks at positions K, K+N, K+2N, ... of the task list into "
                  "OUT.parts/ and write no data (several processes share one collection; docs/collect.md)");
  cmd->add_flag("--resume", f->resume,
                "reuse the finished tasks of an interrupted run with the same settings (OUT.parts/)");
  cmd->callback([f] { RunCollect(*f); });
}

}  // namespace harmodt::cli
