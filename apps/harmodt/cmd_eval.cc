// harmodt eval DIR: online evaluation of a run's final checkpoint (or with --checkpoint best, the
// weights of its best periodic evaluation) (eval/evaluator.h), written to DIR/eval.json
// (DIR/eval_best.json); --json also prints it. Best-over-training comes from DIR/eval_history.jsonl.
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/rng.h"
#include "harmodt/core/text.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/dist/group.h"
#include "harmodt/dist/launch.h"
#include "harmodt/eval/export.h"
#include "harmodt/eval/render.h"
#include "harmodt/eval/results.h"
#include "harmodt/infer/policy_file.h"
#include "harmodt/run/dataset_record.h"
#include "harmodt/run/loader.h"

namespace harmodt::cli {
namespace {

struct EvalArgs {
  std::string dir, seeds = "0", prompt_data, out, config_file, checkpoint = "final", render_dir;
  std::vector<std::string> sets;
  eval::EvalOptions flags;  // the flags' values; only those given override --config and --set
  int threads = 0, nproc = 1;
  double unseen_threshold = -1;
  double unseen_fraction = -1;  // eq. 14 threshold as a share of the training tasks
  bool json = false, no_batch = false, no_cache = false, quiet = false;
};

// Settings in order: the defaults, --config FILE, --set, then the flags given on the command line.
eval::EvalOptions Settings(const EvalArgs& a, const CLI::App& c, masks::MaskConfig& masks) {
  eval::EvalOptions opt;
  if (!a.config_file.empty()) eval::ApplyEvalFile(a.config_file, "--config", opt, masks);
  eval::ApplyEvalOverrides(a.sets, opt, masks);
  if (c.count("--episodes")) opt.episodes = a.flags.episodes;
  if (c.count("--split")) opt.split = a.flags.split;
  if (c.count("--max-steps")) opt.max_steps = a.flags.max_steps;
  if (c.count("--wave-tasks")) opt.wave_tasks = a.flags.wave_tasks;
  if (c.count("--engine")) opt.engine = a.flags.engine;
  if (c.count("--unseen-mask")) opt.unseen_mask = a.flags.unseen_mask;
  if (a.no_batch) opt.batched = false;
  if (a.no_cache) opt.prompt_cache = false;
  if (a.unseen_threshold >= 0) masks.unseen_threshold = a.unseen_threshold;
  return opt;
}

// --render-dir: the first episode (first seed) of every evaluated task, acted by the task's policy
// exported in memory (harmodt_infer, within 1e-5 of the evaluator's actions), as DIR/<task>.gif.
void RenderTasks(const EvalArgs& a, const run::Snapshot& view, const data::Dataset& ds,
                 const eval::EvalResult& r, const eval::EvalOptions& opt) {
  std::filesystem::create_directories(a.render_dir);
  const std::string family = r.family.substr(0, r.family.find('/'));
  for (const auto& t : r.tasks) {
    const infer::PolicyFile pf = eval::ExportPolicy(view, ds, t.name, a.dir, opt.unseen_mask);
    eval::RenderOptions o;
    o.out = a.render_dir + "/" + t.name + ".gif";
    o.seed = core::EvalEpisodeSeed(opt.seeds.front(), t.family_index, 0);
    o.steps = opt.max_steps;
    o.quiet = a.quiet || a.json;
    o.print = !a.json;
    eval::RenderEpisode(family, t.family_index, "", &pf, o);
  }
}

void RunEval(const EvalArgs& a, const CLI::App& c) {
  HARMODT_REQUIRE(a.unseen_threshold < 0 || a.unseen_fraction < 0,
                  "--unseen-threshold and --unseen-fraction: give one of them");
  HARMODT_REQUIRE(a.unseen_fraction < 0 || a.unseen_fraction < 1,
                  "--unseen-fraction {}: expected a share in [0, 1) of the training tasks",
                  a.unseen_fraction);
  const dist::Env env = dist::FromEnvironment();
  if (dist::LaunchIfAsked(a.nproc, env.launched, env.world)) return;  // --nproc N: this was the launcher
  const bool best = a.checkpoint == "best";
  run::LoadedRun run = run::LoadRun(CheckpointPath(a.dir, a.checkpoint));
  run::Snapshot view = run.Snapshot();
  if (!a.render_dir.empty()) run::RequireTransformer(view, "--render-dir");
  eval::EvalOptions opt = Settings(a, c, view.cfg.masks);
  opt.seeds = core::ParseSeeds(a.seeds);
  opt.threads = core::ConfigureTorch(dist::ThreadsPerRank(env, a.threads));  // ranks share the cores
  dist::Group group(env);
  opt.group = &group;
  if (!best && view.step < view.cfg.train.steps && group.root())  // see report::RunInfo::EvalUnfinished
    std::fprintf(stderr,
                 "warning: %s is at step %lld of train.steps = %lld: training has not finished "
                 "(`harmodt report` leaves this evaluation out)\n",
                 CheckpointPath(a.dir, a.checkpoint).c_str(), static_cast<long long>(view.step),
                 static_cast<long long>(view.cfg.train.steps));
  opt.progress = !a.json && !a.quiet && group.root();
  opt.Validate();
  if (a.unseen_fraction >= 0)  // e.g. 0.5 of 50 training tasks = the paper's 25
    view.cfg.masks.unseen_threshold = a.unseen_fraction * static_cast<double>(run.task_names().size());
  const data::Dataset ds = data::ReadHdf5(run::FindRunDataset(a.dir, run.cfg().data, a.prompt_data));
  const eval::EvalResult r = eval::Evaluate(view, ds, opt);
  if (!group.root()) return;  // rank 0 renders, writes and prints for the job
  if (!a.render_dir.empty()) RenderTasks(a, view, ds, r, opt);
  const nlohmann::json j = eval::EvalJson(r, opt, a.dir, a.checkpoint);
  const std::string out = !a.out.empty() ? a.out : a.dir + (best ? "/eval_best.json" : "/eval.json");
  core::WriteFileAtomic(out, [&](std::ostream& o) { o << j.dump(2) << "\n"; });
  if (a.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("%s on %s (%s checkpoint, step %lld): %s over %d episodes x %zu seeds\n", r.method.c_str(),
              r.family.c_str(), a.checkpoint.c_str(), static_cast<long long>(r.step), r.metric.c_str(),
              r.episodes_per_seed, r.seeds.size());
  for (const auto& t : r.tasks) {
    std::printf("  %-28s %-5s %-10s %10.4f", t.name.c_str(), t.split.c_str(), t.conditioning.c_str(),
                t.metric);
    if (t.chosen >= 0)  // the trained task chosen from the prompt episode, and its action loss there
      std::printf("  (chosen: %s, prompt loss %.4g)", t.chosen_name.c_str(), t.prompt_losses[t.chosen]);
    std::printf("\n");
  }
  for (const char* s : {"train", "test"}) {
    if (!j["suite"].contains(s)) continue;
    const double mean = j["suite"][s]["mean"].get<double>();
    if (r.seeds.size() == 1)  // no spread over one seed
      std::printf("suite %-5s mean %.4f (1 seed)\n", s, mean);
    else
      std::printf("suite %-5s mean %.4f +- %.4f (std over %zu seeds)\n", s, mean,
                  j["suite"][s]["std_over_seeds"].get<double>(), r.seeds.size());
  }
  std::printf("%lld policy steps in %.1f s (%.0f steps/s, %s engine); wrote %s\n",
              static_cast<long long>(r.policy_steps), r.wall_s,
              r.wall_s > 0 ? r.policy_steps / r.wall_s : 0.0, r.engine.c_str(), out.c_str());
}

}  // namespace

std::string CheckpointPath(const std::string& dir, const std::string& which) {
  HARMODT_REQUIRE(which == "final" || which == "best", "--checkpoint '{}': expected final or best", which);
  if (which == "final") return dir;
  const std::string best_file = dir + "/checkpoint.best";
  HARMODT_REQUIRE(
      std::filesystem::exists(best_file),
      "--checkpoint best: '{}' does not exist (it is written by periodic evaluation during training, "
      "train.eval_every > 0)",
      best_file);
  return best_file;
}

void AddEvalCommand(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  auto* c = app.add_subcommand("eval", "evaluate a run online and write DIR/eval.json");
  c->add_option("DIR", a->dir, "run folder")->required();
  c->add_option("--episodes", a->flags.episodes, "episodes per task and seed")
      ->capture_default_str()
      ->check(kCount);
  c->add_option("--split", a->flags.split, "train (trained tasks), test (unseen tasks, voted mask) or all")
      ->capture_default_str();
  c->add_option("--seeds", a->seeds, "comma-separated evaluation seeds, e.g. 0,1,2")->capture_default_str();
  c->add_option("--threads", a->threads, "threads for the model and the environments (0 = all cores)")
      ->capture_default_str()
      ->check(kThreads);
  c->add_option("--nproc", a->nproc,
                "evaluate on N local ranks, each stepping its share of the episodes (docs/distributed.md)")
      ->check(CLI::Range(1, 1024));
  c->add_option("--max-steps", a->flags.max_steps, "steps per episode (0 = the family's horizon)")
      ->check(kCountOrZero);
  c->add_option("--prompt-data", a->prompt_data,
                "dataset holding the prompt episodes (default: the run's dataset)");
  c->add_option("--unseen-threshold", a->unseen_threshold,
                "eq. 14 vote threshold (default: masks.unseen_threshold)");
  c->add_option("--unseen-fraction", a->unseen_fraction,
                "eq. 14 vote threshold as a share of the training tasks (0.5 = the paper's 25 of 50)");
  c->add_option(
       "--unseen-mask", a->flags.unseen_mask,
       "unseen tasks: voted (eq. 14's voted mask; MTDT/MTBC: the nearest trained task by the goal) or "
       "prompt (the trained task whose mask or id best predicts the task's prompt episode)")
      ->capture_default_str();
  c->add_option("--wave-tasks", a->flags.wave_tasks, "tasks whose episodes step together")
      ->capture_default_str();
  c->add_option("--engine", a->flags.engine,
                "the forward: packed (harmodt_infer's kernels), libtorch (the reference) or auto (packed "
                "where the CPU has AVX-512)")
      ->capture_default_str();
  c->add_option(
       "--checkpoint", a->checkpoint,
       "final (DIR/checkpoint) or best (DIR/checkpoint.best: the best periodic evaluation's weights)")
      ->capture_default_str();
  c->add_option("--out", a->out,
                "output file (default DIR/eval.json, DIR/eval_best.json for --checkpoint best)");
  c->add_option("--config", a->config_file,
                "JSON file of evaluation settings: {\"eval\": {...}, \"masks\": {\"unseen_threshold\": x}}");
  c->add_option("--set", a->sets, "override eval.KEY=VALUE or masks.unseen_threshold=VALUE (repeatable)");
  c->add_option("--render-dir", a->render_dir,
                "also render each task's first episode (first seed) as DIR/<task>.gif");
  c->add_flag("--no-batch", a->no_batch, "one episode at a time (for comparison)");
  c->add_flag("--no-prompt-cache", a->no_cache, "recompute the prompt every step (for comparison)");
  c->add_flag("--json", a->json, "print the eval.json object");
  c->add_flag("--quiet", a->quiet, "no progress bar");
  c->callback([a, c]() { RunEval(*a, *c); });
}

}  // namespace harmodt::cli
