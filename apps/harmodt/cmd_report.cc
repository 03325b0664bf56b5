// harmodt report DIR... --out OUT: tables and figures from run folders (report/report.h), and
// --collection FILE: a SAC collection's learning curves (report/collection.h). This file
// reads each masked run's task masks from its checkpoint or its masks-only file (without building the
// model) and hands them to the torch-free report library as packed bit rows.
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "commands.h"
#include "harmodt/core/error.h"
#include "harmodt/report/collection.h"
#include "harmodt/report/report.h"
#include "harmodt/run/loader.h"

namespace harmodt::cli {
namespace {

struct ReportArgs {
  std::vector<std::string> dirs, collections, eval_files = {"eval.json"}, eval_each;
  report::ReportOptions opt;
  bool no_masks = false;
};

report::MaskRows ReadMasks(const std::string& dir) {
  run::Checkpoint header;
  const masks::TaskMasks masks = run::LoadMasks(dir, &header);
  report::MaskRows m;
  if (!header.masked) return m;
  m.task_names = header.task_names;
  m.entries = masks.size();
  for (int i = 0; i < masks.num_tasks(); ++i)
    m.rows.emplace_back(masks.row(i), masks.row(i) + masks.words_per_task());
  return m;
}

void RunReport(ReportArgs& a) {
  HARMODT_REQUIRE(!a.opt.out_dir.empty(), "--out is required");
  HARMODT_REQUIRE(!a.dirs.empty() || !a.collections.empty(),
                  "give run folders (DIR...) or --collection FILE");
  for (const auto& f : a.collections) {  // SAC learning curves: OUT/<file stem>.md and .png
    const report::CollectionCurves c = report::ReadCollectionCurves(f);
    std::string name = std::filesystem::path(f).filename().string();
    for (const char* ext : {".jsonl", ".curve", ".h5"})
      if (name.size() > std::strlen(ext) &&
          name.compare(name.size() - std::strlen(ext), std::string::npos, ext) == 0)
        name.resize(name.size() - std::strlen(ext));
    std::printf("%s (%zu tasks)\n", report::WriteCollectionReport(c, a.opt.out_dir, "sac_" + name).c_str(),
                c.tasks.size());
  }
  if (a.dirs.empty()) return;
  std::vector<report::RunInfo> runs;
  const bool each = !a.eval_each.empty();
  const std::vector<std::string>& files = each ? a.eval_each : a.eval_files;
  for (const auto& d : a.dirs) {
    std::vector<report::RunInfo> evals =
        each ? report::LoadRunEvaluations(d, files) : std::vector{report::LoadRunInfo(d, files)};
    report::RunInfo& r = evals[0];
    if (!r.has_eval())
      std::fprintf(stderr, "note: %s has no %s (run `harmodt eval %s` first)\n", d.c_str(),
                   files.size() == 1 ? files[0].c_str()
                   : each            ? "file of --eval-each"
                                     : "file of --eval-file",
                   d.c_str());
    if (r.masked && !a.no_masks &&
        (std::filesystem::exists(d + "/checkpoint") || std::filesystem::exists(d + "/" + run::kMasksFile)))
      r.masks = ReadMasks(d);  // once: the other evaluations of the folder are repeats
    for (auto& e : evals) runs.push_back(std::move(e));
  }
  const report::ReportSummary s = report::WriteReport(runs, a.opt);
  for (const auto& w : s.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  for (const auto& c : s.comparisons) std::printf("%s\n", c.c_str());
  std::printf("%s/report.md (%zu figures)\n", a.opt.out_dir.c_str(), s.figures.size());
}

}  // namespace

void AddReportCommand(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  auto* c =
      app.add_subcommand("report", "write OUT/report.md and report.html with tables and figures from runs");
  c->add_option("DIR", a->dirs, "run folders (config.json, metrics.jsonl, eval.json, checkpoint)");
  c->add_option(
       "--collection", a->collections,
       "a SAC collection's learning curves (FILE.h5.curve.jsonl): OUT/sac_FILE.md and .png (repeatable)")
      ->allow_extra_args(false);
  c->add_option("--out", a->opt.out_dir, "output folder")->required();
  c->add_option("--title", a->opt.title, "report title")->capture_default_str();
  c->add_option("--tsne-iterations", a->opt.tsne_iterations, "t-SNE iterations")->capture_default_str();
  c->add_flag("--no-masks", a->no_masks, "skip the mask figures (do not read checkpoints)");
  auto* eval_file =
      c->add_option("--eval-file", a->eval_files,
                    "each run's evaluation: the first of these file names found in its folder, e.g. "
                    "eval_test_f0.5.json,eval_test.json for unseen-task evaluations (default eval.json)")
          ->delimiter(',')
          ->allow_extra_args(false)
          ->capture_default_str();
  c->add_option("--eval-each", a->eval_each,
                "every one of these file names found in a run's folder is an evaluation of its own, with "
                "its own row, e.g. eval_test_voted.json,eval_test_prompt.json: one run's conditionings side "
                "by side, paired by seed and task")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->excludes(eval_file);
  c->add_option("--baseline", a->opt.baselines,
                "a row label to compare every other row with, in a section and Holm family of its own, "
                "e.g. 'harmodt-f' or 'mtdt [oracle: nearest task by true goal]' (repeatable)")
      ->allow_extra_args(false);
  c->callback([a]() { RunReport(*a); });
}

}  // namespace harmodt::cli
