// harmodt sweep: the ablations of Section 5.3 (sweep/sweep.h does the work).
#include <memory>

#include "commands.h"
#include "harmodt/sweep/sweep.h"

namespace harmodt::cli {

void AddSweepCommand(CLI::App& app) {
  auto a = std::make_shared<sweep::SweepSpec>();
  auto* c =
      app.add_subcommand("sweep", "run train + eval over a grid of config values (Section 5.3 ablations)");
  c->add_option("--data", a->data, "dataset .h5 file ('synthetic' only with --dry-run)")->required();
  c->add_option("--method", a->methods, "comma-separated methods, e.g. harmodt-f,harmodt-m")->required();
  c->add_option("--out", a->out, "sweep folder: runs go to OUT/<method>/<key=value,...>/s<seed>")->required();
  c->add_option("--grid", a->grid,
                "KEY=V1,V2,... with KEY a train config key (repeatable; Cartesian product)")
      ->required();
  c->add_option("--seeds", a->seeds, "comma-separated training seeds")->capture_default_str();
  c->add_option("--steps", a->steps, "training iterations per run (train.steps)")->check(kCount);
  c->add_option("--threads", a->threads, "threads per train / eval process (default: theirs, all cores)")
      ->check(kThreads);
  c->add_option("--set", a->sets, "override group.key=value for every run (repeatable)");
  c->add_option("--eval-episodes", a->eval_episodes, "episodes per task and seed for `harmodt eval`");
  c->add_option("--eval-split", a->eval_split, "train, test (unseen tasks) or all")->capture_default_str();
  c->add_option("--prompt-data", a->prompt_data, "dataset with the prompt episodes for `harmodt eval`");
  c->add_option("--jobs", a->jobs, "points run at once")->capture_default_str()->check(CLI::Range(1, 64));
  c->add_flag("--dry-run", a->dry_run, "print the points and their commands; run nothing");
  c->callback([a]() { sweep::RunSweep(*a); });
}

}  // namespace harmodt::cli
