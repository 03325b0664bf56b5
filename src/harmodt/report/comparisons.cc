// The report's paired comparisons (see comparisons.h).
#include "harmodt/report/comparisons.h"

#include <fmt/format.h>

#include <fstream>
#include <utility>

namespace harmodt::report {
namespace {

// One training seed leaves the two-way bootstrap only the tasks to resample: its interval has no
// seed-to-seed variation in it, so it cannot tell a method's effect from one training run's luck.
// Such a comparison is shown and kept in its Holm family, and never judged resolved.
bool Judged(size_t seeds) { return seeds >= 2; }

bool ResolvedOver(const Interval& ci, size_t seeds) { return Judged(seeds) && ci.Resolved(); }

std::string Verdict(const Interval& ci, size_t seeds) {
  if (!Judged(seeds)) return "not judged (one training seed)";
  return ci.Resolved() ? (ci.estimate > 0 ? "resolved, better" : "resolved, worse") : "not resolved";
}

// The table cell a comparison's Holm-adjusted verdict goes into once its family is complete.
std::string HolmPlaceholder(size_t comparison) { return "\x01holm:" + std::to_string(comparison); }

nlohmann::json ComparisonJson(const std::string& group, const std::string& split, const std::string& which,
                              const std::string& method, const std::string& baseline,
                              const std::vector<double>& means, const Interval& ci, size_t seeds,
                              size_t tasks) {
  return {{"group", group},
          {"split", split},
          {"evaluation", which},
          {"method", method},
          {"baseline", baseline},
          {"mean", Mean(means)},
          {"std", Std(means)},
          {"difference", ci.estimate},
          {"ci_low", ci.lo},
          {"ci_high", ci.hi},
          {"level", ci.level},
          {"resolved", ResolvedOver(ci, seeds)},
          {"interval", Judged(seeds) ? "two-way bootstrap over seeds and tasks"
                                     : "bootstrap over tasks (one training seed; not judged)"},
          {"p", ci.p},
          {"tolerance", ci.tolerance},
          {"seeds", seeds},
          {"tasks", tasks}};
}

}  // namespace

std::vector<std::vector<double>> PairedDifferences(
    const std::vector<const RunInfo*>& runs, const std::map<int64_t, std::map<std::string, double>>& base,
    const TaskValuesOf& values, size_t* tasks) {
  std::vector<std::vector<double>> diff;
  *tasks = 0;
  for (const RunInfo* r : runs) {
    const auto b = base.find(r->seed);
    if (b == base.end()) continue;
    std::vector<double> d;
    for (const auto& [t, x] : values(*r))
      if (b->second.count(t)) d.push_back(x - b->second.at(t));
    if (d.empty() || (*tasks && d.size() != *tasks)) continue;
    *tasks = d.size();
    diff.push_back(std::move(d));
  }
  return diff;
}

std::map<int64_t, std::map<std::string, double>> BySeed(const std::vector<const RunInfo*>& runs,
                                                        const TaskValuesOf& values) {
  std::map<int64_t, std::map<std::string, double>> m;
  for (const RunInfo* r : runs) m[r->seed] = values(*r);
  return m;
}

std::vector<double> SuiteMeans(const std::vector<const RunInfo*>& runs, const TaskValuesOf& values) {
  std::vector<double> means;
  for (const RunInfo* r : runs) {
    const auto v = values(*r);
    if (v.empty()) continue;
    double sum = 0;
    for (const auto& [t, x] : v) sum += x;
    means.push_back(sum / v.size());
  }
  return means;
}

std::string PairsText(size_t seeds, size_t tasks) {
  return fmt::format("{} seed{} x {} tasks", seeds, seeds == 1 ? "" : "s", tasks);
}

void FillDifference(const Interval& ci, size_t seeds, size_t tasks, size_t index,
                    std::vector<std::string>* row) {
  const size_t n = row->size();
  (*row)[n - 5] = fmt::format("{:+.3f}", ci.estimate);
  (*row)[n - 4] = fmt::format("[{:+.3f}, {:+.3f}]", ci.lo, ci.hi);
  (*row)[n - 3] = !Judged(seeds)  ? "not judged (one seed)"
                  : ci.Resolved() ? (ci.estimate > 0 ? "yes, better" : "yes, worse")
                                  : "no";
  (*row)[n - 2] = HolmPlaceholder(index);
  (*row)[n - 1] = PairsText(seeds, tasks);
}

void ComparisonLog::Record(const std::string& group, const std::string& split, const std::string& which,
                           const std::string& method, const std::string& shown_baseline,
                           const std::string& baseline, const std::vector<double>& means, const Interval& ci,
                           size_t seeds, size_t tasks, const Interval* pair) {
  lines_.push_back(fmt::format("{}, {}, {}: {} - {} = {:+.3f}, 95% CI [{:+.3f}, {:+.3f}] ({}): {}", group,
                               split, which, method, shown_baseline, ci.estimate, ci.lo, ci.hi,
                               PairsText(seeds, tasks), Verdict(ci, seeds)));
  entries_.push_back(ComparisonJson(group, split, which, method, baseline, means, ci, seeds, tasks));
  if (pair) {  // the (seed, task)-pair bootstrap, for comparison with the two-way interval
    entries_.back()["pair_bootstrap_ci_low"] = pair->lo;
    entries_.back()["pair_bootstrap_ci_high"] = pair->hi;
  }
}

void ComparisonLog::HolmFamily(size_t first, size_t first_block, const std::string& reference,
                               Document* doc) {
  const size_t m = entries_.size() - first;
  if (m == 0) return;
  std::vector<double> p;
  for (size_t k = first; k < entries_.size(); ++k) p.push_back(entries_[k]["p"].get<double>());
  const std::vector<double> adj = HolmAdjust(p);
  std::map<std::string, std::string> cell;
  size_t resolved = 0, holm_resolved = 0, unjudged = 0;
  for (size_t k = first; k < entries_.size(); ++k) {
    nlohmann::json& c = entries_[k];
    const double a = adj[k - first];
    const bool raw = c["resolved"].get<bool>();
    const bool holm = raw && a < 1 - c["level"].get<double>();
    resolved += raw, holm_resolved += holm;
    unjudged += !Judged(c["seeds"].get<size_t>());
    c["holm_p"] = a, c["holm_family"] = m, c["holm_resolved"] = holm;
    const std::string sign = c["difference"].get<double>() > 0 ? "better" : "worse";
    cell[HolmPlaceholder(k)] = fmt::format("{} (p {:.3f})", holm ? "yes, " + sign : "no", a);
    lines_[k] += fmt::format("; Holm over {}: p {:.3f}, {}", m, a, holm ? "resolved" : "not resolved");
  }
  doc->ReplaceCells(first_block, cell);
  doc->Para(fmt::format(
      "This section makes {} comparisons to {}. {} of them are resolved on their own; beside "
      "each raw verdict, \"Holm\" adjusts its two-sided bootstrap p-value for all {} (Holm's "
      "step-down method, family-wise error 5%), and {} stay resolved.{} An interval end within "
      "1e-9 x the largest difference of 0 counts as 0 (round-off).",
      m, reference, resolved, m, holm_resolved,
      unjudged ? fmt::format(" {} rest on one training seed, so their intervals resample the tasks "
                             "only, and they are not judged.",
                             unjudged)
               : ""));
}

void ComparisonLog::WriteJson(const std::string& path) const {
  std::ofstream(path) << nlohmann::json(entries_).dump(2) << "\n";
}

}  // namespace harmodt::report
