// harmodt report: from run folders (runs.h) to OUT/report.md and OUT/report.html with the paper's
// comparisons at this project's scale: a Table 1/2-style table (methods x suites x quality, mean
// +- std over training seeds), learning curves, the averaged harmony score with and without masks
// (Figure 2a), success vs sparsity (Figure 2b), the Section 5.3 ablations from `harmodt sweep` runs
// (suite mean vs each swept key), a t-SNE of the task masks (Figure 5) and per-task mask overlap
// heatmaps. Torch-free.
#pragma once
#include <string>
#include <vector>

#include "harmodt/report/runs.h"

namespace harmodt::report {

struct ReportOptions {
  std::string out_dir;
  std::string title = "harmodt report";
  int tsne_iterations = 1000;
  // Row labels ("harmodt-f", "mtdt [oracle: nearest task by true goal]") to compare every other row
  // with, each its own section and Holm family, after the built-in ones (Prompt-DT, HarmoDT-R, MTDT).
  // UsageError when no run has the label, or for prompt-dt (every row is compared with it already).
  std::vector<std::string> baselines;
};

struct ReportSummary {
  std::vector<std::string> figures;   // PNG file names written (relative to out_dir)
  std::vector<std::string> warnings;  // figures that could not be made, and why
  // One line per method and group compared with Prompt-DT, e.g. "mt10 / near-optimal, train,
  // final: harmodt-f - prompt-dt = +0.120, 95% CI [+0.050, +0.190] (3 seeds x 10 tasks): resolved,
  // better". Also written to OUT/comparisons.json.
  std::vector<std::string> comparisons;
};

// Writes the report; UsageError when `runs` is empty or out_dir cannot be created.
ReportSummary WriteReport(const std::vector<RunInfo>& runs, const ReportOptions& opt);

// "mean +- std (n)" cells: runs grouped by method (and sweep point) and by (suite, quality), values =
// suite means of `split` per run (one run = one training seed). Rows in paper order (MTDT ...
// HarmoDT-F); a method's sweep points follow its plain row, ordered by their values.
struct ResultTable {
  std::vector<std::string> columns;  // "suite / quality"
  std::vector<std::string> methods;  // row labels: "method" or "method [k=v, ...]" for a sweep point
  std::vector<std::vector<std::vector<double>>> values;  // [method][column] -> per-run values
};
// `e`: which evaluation fills the cells (RunInfo::Mean): the final checkpoint, the best periodic
// evaluation or the mean of the last periodic ones (those two: train split only).
ResultTable BuildTable(const std::vector<RunInfo>& runs, const std::string& split,
                       Evaluation e = Evaluation::kFinal);

}  // namespace harmodt::report
