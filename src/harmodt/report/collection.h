// The learning curves of a SAC collection (`harmodt collect` writes FILE.h5.curve.jsonl: one line per
// finished episode, with "task", "env_steps" and "charts/episode_return"). Torch-free.
//
// `harmodt report --collection FILE.curve.jsonl --out DIR` draws, per file, the episode return
// against the task's environment steps: the mean over tasks with a min-max band over tasks (one
// curve, not one unlabelled line per task), and writes a per-task table of the run's start, end and
// best, and one of the reward terms over the last 10% of each task's episodes (docs/report.md).
// When the collection's report (FILE.h5.report.json, beside the curve) is there, a third table gives
// each task's final policy: its deterministic episodes after the run, with their reward terms.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "harmodt/report/plot.h"
#include "harmodt/report/runs.h"

namespace harmodt::report {

// A task's final policy as the collection's report gives it (its "final_policy" and "final_terms").
struct FinalPolicy {
  int episodes = 0;                     // deterministic episodes after the run
  double mean_return = 0;               // their mean return
  std::map<std::string, double> terms;  // each reward term's per-step mean over their steps
};

struct CollectionCurves {
  std::string source;                    // the file
  std::vector<std::string> tasks;        // in order of first appearance
  std::map<std::string, Curve> returns;  // per task: (env_steps, episode return), in file order
  // Per task and episode (file order): the episode's numeric "terms/KEY" values (per-step means of the
  // reward's terms, e.g. the velocity along the goal), keyed by KEY.
  std::map<std::string, std::vector<std::map<std::string, double>>> terms;
  std::string report;                               // the collection's report read, or empty
  std::map<std::string, FinalPolicy> final_policy;  // per task of the curve that the report holds
};

// Reads a curve file and, when the path ends in ".curve.jsonl" and the collection's report
// (".report.json" in its place) exists, the final policies from it. UsageError naming the file (and
// the line) when it cannot be read, a line is not a JSON object with the three keys, it holds no
// episode, or the report is not a collection report (a "tasks" object).
CollectionCurves ReadCollectionCurves(const std::string& path);

// The mean over tasks on `bins` equal bins of environment steps, from 0 to the largest step: in each
// bin a task's value is the mean of its episodes that end there, and tasks without an episode in the
// bin are left out of it. x is the bin's right edge; lo and hi are the minimum and maximum over tasks.
Series MeanOverTasks(const CollectionCurves& c, int bins);

struct TaskSummary {
  std::string task;
  int episodes = 0;
  double first = 0, last = 0, best = 0;  // first episode; mean of the last 10% (rounded up); maximum
  double env_steps = 0;                  // the task's last episode's env_steps
  // Each reward term's mean over the last 10% of the episodes that have it (CollectionCurves::terms).
  std::map<std::string, double> last_terms;
};
std::vector<TaskSummary> SummarizeTasks(const CollectionCurves& c);

// OUT_DIR/NAME.png (the figure) and OUT_DIR/NAME.md (the table with the figure); returns the .md path.
// UsageError when gnuplot fails.
std::string WriteCollectionReport(const CollectionCurves& c, const std::string& out_dir,
                                  const std::string& name);

}  // namespace harmodt::report
