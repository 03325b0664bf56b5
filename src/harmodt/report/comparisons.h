// The report's paired comparisons: per (seed, task) differences of a method to a reference, the
// table cells that show them, and the log of every comparison a report makes (its summary lines and
// OUT/comparisons.json) with the Holm adjustment over each family. Private to src/harmodt/report.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harmodt/report/document.h"
#include "harmodt/report/runs.h"
#include "harmodt/report/stats.h"

namespace harmodt::report {

// A run's values per task, of one evaluation and split.
using TaskValuesOf = std::function<std::map<std::string, double>(const RunInfo&)>;

// Per (seed, task) differences of `runs` to `base` (training seed -> task -> value), paired by seed
// and task: diff[s][t] for TwoWayBootstrap. A run whose seed has no baseline run, or whose paired task
// count differs from the first pair's, is left out. *tasks: the paired task count (0: no pair).
std::vector<std::vector<double>> PairedDifferences(
    const std::vector<const RunInfo*>& runs, const std::map<int64_t, std::map<std::string, double>>& base,
    const TaskValuesOf& values, size_t* tasks);

// The runs' task values by training seed (the `base` of PairedDifferences).
std::map<int64_t, std::map<std::string, double>> BySeed(const std::vector<const RunInfo*>& runs,
                                                        const TaskValuesOf& values);

// The suite mean of each run that has task values.
std::vector<double> SuiteMeans(const std::vector<const RunInfo*>& runs, const TaskValuesOf& values);

// "3 seeds x 10 tasks".
std::string PairsText(size_t seeds, size_t tasks);

// A comparison row's last five cells: difference, interval, resolved, Holm-adjusted verdict (a
// placeholder for comparison number `index` until ComparisonLog::HolmFamily fills it), pairs. With
// one training seed the interval resamples tasks only, and the comparison is not judged: neither
// resolved nor Holm-resolved, here, in the summary line or in comparisons.json.
void FillDifference(const Interval& ci, size_t seeds, size_t tasks, size_t index,
                    std::vector<std::string>* row);

// Every comparison of a report, in order: its summary line and its comparisons.json entry.
class ComparisonLog {
 public:
  // The number of comparisons so far: the index the next one gets.
  size_t size() const { return entries_.size(); }

  // One comparison of `method` to `baseline` (named `shown_baseline` in the summary line). `pair`:
  // the (seed, task)-pair bootstrap interval, recorded beside the two-way one when given.
  void Record(const std::string& group, const std::string& split, const std::string& which,
              const std::string& method, const std::string& shown_baseline, const std::string& baseline,
              const std::vector<double>& means, const Interval& ci, size_t seeds, size_t tasks,
              const Interval* pair = nullptr);

  // The Holm adjustment over comparisons [first, size()) (one family: the comparisons to one
  // reference): fills their placeholders in the tables of `doc` from block `first_block` on, their
  // comparisons.json entries and summary lines, and states the family's size in a paragraph.
  void HolmFamily(size_t first, size_t first_block, const std::string& reference, Document* doc);

  const std::vector<std::string>& Lines() const { return lines_; }
  void WriteJson(const std::string& path) const;

 private:
  std::vector<std::string> lines_;
  std::vector<nlohmann::json> entries_;
};

}  // namespace harmodt::report
