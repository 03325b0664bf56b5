// harmodt export RUN --task T --out FILE: one task's policy as a .hdtp file for harmodt_infer
// (eval/export.h, docs/export.md). The file is read back through harmodt_infer before the command
// reports it, so a file that harmodt_infer cannot load is never left behind.
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/eval/conditioning.h"
#include "harmodt/eval/export.h"
#include "harmodt/eval/prompt_choice.h"
#include "harmodt/infer/policy.h"
#include "harmodt/run/dataset_record.h"
#include "harmodt/run/loader.h"

namespace harmodt::cli {
namespace {

struct ExportArgs {
  std::string dir, task, out, prompt_data, checkpoint = "final", unseen_mask = "voted";
  double unseen_threshold = -1, unseen_fraction = -1;
  int verify = 0;
};

// The policy of `a.task` of run folder `a.dir`, with its prompt data, checkpoint and vote threshold;
// with a.verify > 0 also the largest action difference over that many steps (eval::VerifyExport).
// `chosen`, when given, receives a line on the prompt choice of an unseen task (--unseen-mask prompt).
infer::PolicyFile FromRun(const ExportArgs& a, double* verified = nullptr, std::string* chosen = nullptr) {
  eval::CheckUnseenMask(a.unseen_mask, "--unseen-mask");
  HARMODT_REQUIRE(a.unseen_threshold < 0 || a.unseen_fraction < 0,
                  "--unseen-threshold and --unseen-fraction: give one of them");
  HARMODT_REQUIRE(a.unseen_fraction < 1,
                  "--unseen-fraction {}: expected a share in [0, 1) of the training tasks",
                  a.unseen_fraction);
  core::ConfigureTorch(1);
  const std::string ckpt = CheckpointPath(a.dir, a.checkpoint);
  run::LoadedRun run = run::LoadRun(ckpt);
  run::Snapshot view = run.Snapshot();
  if (a.unseen_threshold >= 0) view.cfg.masks.unseen_threshold = a.unseen_threshold;
  if (a.unseen_fraction >= 0)
    view.cfg.masks.unseen_threshold = a.unseen_fraction * static_cast<double>(run.task_names().size());
  eval::SelectTask(view, eval::FamilyOf(view.family), a.task);  // a mistyped task before any data error
  const data::Dataset ds = data::ReadHdf5(run::FindRunDataset(a.dir, run.cfg().data, a.prompt_data));
  const std::string src = std::filesystem::is_directory(ckpt) ? ckpt + "/checkpoint" : ckpt;
  eval::TaskConditioning c;
  infer::PolicyFile p = eval::ExportPolicy(view, ds, a.task, src, a.unseen_mask, &c);
  if (chosen && c.chosen >= 0)
    *chosen = fmt::format("chosen from the prompt episode: trained task {} (index {}, action loss {:.4g})",
                          view.task_names[c.chosen], c.chosen, c.prompt_losses[c.chosen]);
  if (a.verify > 0 && verified) *verified = eval::VerifyExport(view, ds, p, a.verify);
  return p;
}

void RunExport(const ExportArgs& a) {
  double diff = 0;
  std::string chosen;
  const infer::PolicyFile p = FromRun(a, &diff, &chosen);
  const std::string bytes = infer::Serialize(p);
  infer::Policy check(infer::Parse(bytes, a.out));  // what harmodt_infer will read
  core::WriteFileAtomic(a.out, [&](std::ostream& o) { o.write(bytes.data(), bytes.size()); });
  int64_t dropped_rows = 0, dropped_cols = 0, kept = 0, full = 0;
  for (const auto& [name, arr] : p.arrays) {
    if (arr.shape.size() == 2 && (!arr.rows.empty() || !arr.cols.empty()))
      dropped_rows += arr.shape[0] - arr.KeptRows(), dropped_cols += arr.shape[1] - arr.KeptCols();
    int64_t n = 1;
    for (int64_t d : arr.shape) n *= d;
    full += n, kept += static_cast<int64_t>(arr.data.size());
  }
  std::printf("%s %s (%s, step %lld) -> %s\n", p.method.c_str(), p.task.c_str(), p.conditioning.c_str(),
              static_cast<long long>(p.step), a.out.c_str());
  if (!chosen.empty()) std::printf("  %s\n", chosen.c_str());
  std::printf(
      "  mask density %.3f; %lld rows and %lld columns of the block matrices dropped; %lld of %lld values "
      "kept\n",
      p.density, static_cast<long long>(dropped_rows), static_cast<long long>(dropped_cols),
      static_cast<long long>(kept), static_cast<long long>(full));
  std::printf("  %.2f MB (checkpoint %s: %.2f MB)\n", bytes.size() / 1e6, p.source.c_str(),
              std::filesystem::file_size(p.source) / 1e6);
  if (a.verify > 0) {
    std::printf("  verified: max |a_infer - a_libtorch| = %.3g over %d steps in the environment%s\n", diff,
                a.verify, diff <= 1e-5 ? "" : " (above the 1e-5 bound)");
    if (diff > 1e-5)
      throw core::CommandFailed(
          fmt::format("export --verify: the exported policy differs from the run's by {:.3g}", diff));
  }
}

}  // namespace

infer::PolicyFile LearnedPolicyFile(const std::string& policy, const std::string& task,
                                    const std::string& prompt_data) {
  if (std::filesystem::is_directory(policy)) {
    ExportArgs a;
    a.dir = policy, a.task = task, a.prompt_data = prompt_data;
    return FromRun(a);
  }
  infer::PolicyFile f;
  try {
    f = infer::ReadPolicyFile(policy);
  } catch (const infer::Error& e) {
    core::FailUsage("--policy: {}", e.what());
  }
  HARMODT_REQUIRE(prompt_data.empty(), "--prompt-data: an exported policy '{}' holds its prompt already",
                  policy);
  HARMODT_REQUIRE(task.empty() || task == f.task, "--task '{}': the policy file '{}' holds task '{}'", task,
                  policy, f.task);
  return f;
}

void AddExportCommand(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  auto* c = app.add_subcommand("export", "write one task's policy as a .hdtp file for harmodt_infer");
  c->add_option("RUN", a->dir, "run folder")->required();
  c->add_option("--task", a->task, "task name (a trained task, or an unseen test task: voted mask)")
      ->required();
  c->add_option("--out", a->out, "output file (.hdtp)")->required();
  c->add_option("--prompt-data", a->prompt_data,
                "dataset holding the prompt episodes (default: the run's dataset)");
  c->add_option("--checkpoint", a->checkpoint, "final or best (the best periodic evaluation's weights)")
      ->capture_default_str();
  c->add_option("--unseen-threshold", a->unseen_threshold, "eq. 14 vote threshold for an unseen task");
  c->add_option(
       "--unseen-mask", a->unseen_mask,
       "an unseen task: voted (eq. 14's voted mask; MTDT/MTBC: the nearest trained task by the goal) "
       "or prompt (the trained task whose mask or id best predicts the task's prompt episode)")
      ->capture_default_str();
  c->add_option("--verify", a->verify,
                "replay STEPS steps of the run's policy in the environment through the exported file and "
                "report the largest action difference (fails above 1e-5)")
      ->check(kCountOrZero);
  c->add_option("--unseen-fraction", a->unseen_fraction,
                "eq. 14 vote threshold as a share of the training tasks (0.5 = the paper's 25 of 50)");
  c->callback([a]() { RunExport(*a); });
}

}  // namespace harmodt::cli
