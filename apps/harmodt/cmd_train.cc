// harmodt train: trains one method on a dataset file (or the built-in synthetic tasks) into DIR,
// resuming from DIR/checkpoint when present. Ctrl-C stops cleanly with a checkpoint. `--nproc N`
// (or a launcher's RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT) trains on N ranks (docs/distributed.md).
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "harmodt/core/error.h"
#include "harmodt/core/text.h"
#include "harmodt/core/threads.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/synthetic.h"
#include "harmodt/dist/group.h"
#include "harmodt/dist/launch.h"
#include "harmodt/eval/periodic.h"
#include "harmodt/run/checkpoint.h"
#include "harmodt/run/dataset_record.h"
#include "harmodt/train/iql_trainer.h"
#include "harmodt/train/trainer.h"

namespace harmodt::cli {
namespace {

struct TrainArgs {
  std::string data, method, out, config_file, device, allow_change;  // empty: the config's
  std::vector<std::string> sets;
  int64_t steps = -1, seed = -1, stop_at = 0;
  int threads = -1, synthetic_tasks = 4, nproc = 1;
  bool help_config = false, quiet = false;
};

data::Dataset LoadDataset(const std::string& spec, int synthetic_tasks, uint64_t seed) {
  if (spec == "synthetic") {
    data::SyntheticConfig sc;
    sc.tasks = synthetic_tasks;
    sc.seed = seed;
    return data::MakeSyntheticDataset(sc);
  }
  data::Dataset ds = data::ReadHdf5(spec);
  WarnActionsOutsideSpace(spec, ds);
  return ds;
}

// The config of the checkpoint in `out`, or null when there is none (a new run).
std::unique_ptr<run::RunConfig> ResumedConfig(const std::string& out) {
  const std::string ckpt = out + "/checkpoint";
  if (out.empty() || !std::filesystem::exists(ckpt)) return nullptr;
  return std::make_unique<run::RunConfig>(run::Checkpoint::ReadHeader(ckpt).cfg);
}

// --method mtiql: the IQL learner (train/iql_trainer.h) on one process, with the same flags and files.
void RunIqlTrain(TrainArgs& a, const run::RunConfig& cfg, const data::Dataset& ds) {
  train::IqlTrainer trainer(cfg, ds);
  std::vector<std::string> allowed = core::SplitList(a.allow_change, "--allow-change");
  for (const auto& k : allowed) {
    bool known = k == "method" || k == "dataset";
    for (const auto& f : run::RunConfig(cfg).List()) known = known || f.key == k;
    HARMODT_REQUIRE(known, "--allow-change {}: unknown config key (see `harmodt train --help-config`)", k);
  }
  const bool dataset_may_change = std::find(allowed.begin(), allowed.end(), "dataset") != allowed.end();
  trainer.AllowChanges(std::move(allowed));
  const run::RunConfig& c = trainer.config();
  const iql::TransitionSampler& tr = trainer.transitions();
  int64_t transitions = 0;
  double lo = tr.reward_scale(0), hi = lo;
  for (int i = 0; i < tr.num_tasks(); ++i) {
    transitions += tr.transitions(i);
    lo = std::min(lo, tr.reward_scale(i)), hi = std::max(hi, tr.reward_scale(i));
  }
  std::fprintf(
      stderr,
      "%s on %s: %s, %lld transitions with a next state; networks %lld parameters (actor, 2 Q, V: %d "
      "hidden layers of %d; MTBC at these model.* settings: %lld); reward scale %s; %d threads, BLAS "
      "kernels %s, OpenMP wait %s\n",
      c.method.c_str(), c.data.c_str(), core::Count(static_cast<int64_t>(ds.tasks.size()), "task").c_str(),
      static_cast<long long>(transitions), static_cast<long long>(trainer.agent().NumParams()),
      c.iql.hidden_layers, c.iql.hidden, static_cast<long long>(trainer.mtbc_params()),
      lo == hi ? fmt::format("{:.4g}", lo).c_str() : fmt::format("{:.4g}-{:.4g} over tasks", lo, hi).c_str(),
      torch::get_num_threads(), core::BlasCore().c_str(), core::OpenMpWaitPolicy().c_str());
  if (c.train.eval_every > 0) {
    HARMODT_REQUIRE(c.data != "synthetic",
                    "train.eval_every: synthetic data has no environment to evaluate in (set it to 0)");
    eval::EvalOptions opt;
    opt.episodes = c.train.eval_episodes;
    opt.threads = std::max(1, c.train.threads);
    opt.Validate();
    trainer.SetEvalHook(eval::PeriodicEval(ds, opt, a.out));
  }
  run::RecordDataset(a.out, c.data, dataset_may_change);
  std::signal(SIGINT, [](int) { train::IqlTrainer::RequestStop(); });
  trainer.Run(a.out, !a.quiet, a.stop_at);
  std::signal(SIGINT, SIG_DFL);
  std::printf("%s\n", a.out.c_str());
}

void RunTrain(TrainArgs& a) {
  HARMODT_REQUIRE(!(a.method == "mtiql" && a.nproc > 1), "--nproc {}: mtiql trains on one process", a.nproc);
  HARMODT_REQUIRE(
      !(a.method == "harmodt-s" && a.nproc > 1),
      "--nproc {}: harmodt-s trains on one process (its soft mask values are not exchanged between "
      "ranks)",
      a.nproc);
  const dist::Env env = dist::FromEnvironment();
  if (dist::LaunchIfAsked(a.nproc, env.launched, env.world)) return;  // --nproc N: this was the launcher
  run::RunConfig cfg;
  if (!a.config_file.empty()) cfg.ApplyFile(a.config_file, "--config");  // a run's config.json replays
  if (!a.method.empty()) cfg.method = a.method;
  if (!a.data.empty()) cfg.data = a.data;
  cfg.ApplyOverrides(a.sets);
  if (a.steps >= 0) cfg.train.steps = a.steps;
  if (a.seed >= 0) cfg.train.seed = a.seed;
  if (a.threads >= 0) cfg.train.threads = a.threads;
  if (!a.device.empty()) cfg.train.device = a.device;
  if (env.world > 1 && cfg.train.tasks_per_iter == 1)
    cfg.train.tasks_per_iter = env.world;                            // a task per rank
  cfg.train.threads = dist::ThreadsPerRank(env, cfg.train.threads);  // the machine's ranks share its cores
  cfg.FollowSteps(ResumedConfig(a.out).get());
  if (a.help_config) {
    for (const auto& f : cfg.List())
      std::printf("  %-26s %-12s %s\n", f.key.c_str(), f.value.c_str(), f.doc.c_str());
    return;
  }
  HARMODT_REQUIRE(!a.out.empty(), "--out is required");
  cfg.Validate();
  // The inputs first: a missing dataset is the error, not the warnings about the settings.
  const data::Dataset ds = LoadDataset(cfg.data, a.synthetic_tasks, static_cast<uint64_t>(cfg.train.seed));
  if (env.rank == 0)
    for (const auto& w : cfg.Warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());
  const std::string long_eps = data::LongEpisodeWarning(cfg.data, ds, cfg.model.max_ep_len);
  if (!long_eps.empty() && env.rank == 0 && !run::ParseMethod(cfg.method).iql)  // no timestep table
    std::fprintf(stderr, "warning: %s\n", long_eps.c_str());
  if (run::ParseMethod(cfg.method).iql) return RunIqlTrain(a, cfg, ds);
  dist::Group group(env);  // one process, or the job's rendezvous and Gloo group
  train::Trainer trainer(cfg, ds, &group);
  std::vector<std::string> allowed = core::SplitList(a.allow_change, "--allow-change");
  for (const auto& k : allowed) {
    bool known = k == "method" || k == "dataset";
    for (const auto& f : cfg.List()) known = known || f.key == k;
    HARMODT_REQUIRE(known, "--allow-change {}: unknown config key (see `harmodt train --help-config`)", k);
  }
  const bool dataset_may_change = std::find(allowed.begin(), allowed.end(), "dataset") != allowed.end();
  trainer.AllowChanges(std::move(allowed));
  const bool speak = group.root();  // rank 0 speaks for the job
  if (!speak) a.quiet = true;
  if (speak)
    std::fprintf(stderr, "%s on %s: %s, %lld transitions; model %lld parameters (%s, %s, %d embed)",
                 cfg.method.c_str(), cfg.data.c_str(),
                 core::Count(static_cast<int64_t>(ds.tasks.size()), "task").c_str(),
                 static_cast<long long>(ds.Transitions()),
                 static_cast<long long>(trainer.model()->NumParams()),
                 core::Count(cfg.model.layers, "layer").c_str(), core::Count(cfg.model.heads, "head").c_str(),
                 cfg.model.embed);
  if (trainer.masked_set() && speak)
    std::fprintf(stderr, "; masked set %lld entries, density %.4f",
                 static_cast<long long>(trainer.masked_set()->size()), trainer.task_masks().Density(0));
  if (speak)
    std::fprintf(stderr, "; %s, %d threads%s, %d tasks per iteration, BLAS kernels %s%s, OpenMP wait %s\n",
                 cfg.train.device.c_str(), torch::get_num_threads(),
                 group.single() ? "" : fmt::format(" x {} ranks", group.world()).c_str(),
                 cfg.train.tasks_per_iter, core::BlasCore().c_str(),
                 cfg.train.precision == "bf16" ? " (the blocks' linear products in bf16)" : "",
                 core::OpenMpWaitPolicy().c_str());
  if (cfg.train.eval_every > 0) {
    HARMODT_REQUIRE(cfg.data != "synthetic",
                    "train.eval_every: synthetic data has no environment to evaluate in (set it to 0)");
    eval::EvalOptions opt;
    opt.episodes = cfg.train.eval_episodes;
    opt.threads = std::max(1, cfg.train.threads);
    opt.group = &group;  // several ranks: each evaluates its share of the episodes
    opt.Validate();
    trainer.SetEvalHook(eval::PeriodicEval(ds, opt, a.out));
  }
  if (group.root()) run::RecordDataset(a.out, cfg.data, dataset_may_change);  // eval, export from anywhere
  std::signal(SIGINT, [](int) { train::Trainer::RequestStop(); });
  trainer.Run(a.out, !a.quiet, a.stop_at);
  std::signal(SIGINT, SIG_DFL);
  if (group.root()) std::printf("%s\n", a.out.c_str());
}

}  // namespace

void AddTrainCommand(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  auto* c = app.add_subcommand("train", "train HarmoDT or a baseline on a multi-task dataset");
  c->add_option("--data", a->data,
                "dataset .h5 file, or 'synthetic' for built-in synthetic tasks (default: synthetic, or the "
                "--config file's dataset)");
  c->add_option("--method", a->method,
                "harmodt-f | harmodt-m | harmodt-r | harmodt-s | prompt-dt | mtdt | mtbc | mtiql (default: "
                "harmodt-f, or "
                "the --config file's method)");
  c->add_option("--out", a->out, "run folder (config.json, metrics.jsonl, checkpoint); required");
  c->add_option("--allow-change", a->allow_change,
                "resume: config keys that may differ from the checkpoint's, e.g. train.steps,train.lr");
  c->add_option("--steps", a->steps,
                "total iterations (train.steps, default 2000); train.warmup and masks.interval follow it "
                "(a tenth each) unless set")
      ->check(kCount);
  c->add_option("--seed", a->seed, "run seed (train.seed, default 0)")->check(kSeed);
  c->add_option(
       "--stop-at", a->stop_at,
       "stop (with a checkpoint) after this many steps; rerun to continue (default 0: train to the end)")
      ->check(kCountOrZero);
  c->add_option("--threads", a->threads, "intra-op threads, 0 = all cores (train.threads, default 0)")
      ->check(kThreads);
  c->add_option("--device", a->device, "cpu or cuda (train.device, default cpu)");
  c->add_option("--config", a->config_file, "JSON config file applied before --set");
  c->add_option("--set", a->sets, "override group.key=value (e.g. model.preset=paper, masks.sparsity=0.3)");
  c->add_option("--synthetic-tasks", a->synthetic_tasks, "number of tasks for --data synthetic")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  c->add_option("--nproc", a->nproc,
                "train on N local ranks (c10d Gloo; default 1); train.tasks_per_iter defaults to N. "
                "Launchers set RANK, "
                "WORLD_SIZE, MASTER_ADDR, MASTER_PORT instead (docs/distributed.md)")
      ->check(CLI::Range(1, 1024));
  c->add_flag("--help-config", a->help_config, "list every config key with its default and exit");
  c->add_flag("--quiet", a->quiet, "no progress bar");
  c->callback([a]() { RunTrain(*a); });
}

}  // namespace harmodt::cli
