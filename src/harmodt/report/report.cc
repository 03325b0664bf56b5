// The report writer (see report.h): a small document model rendered to Markdown and HTML.
#include "harmodt/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>

#include "harmodt/core/error.h"
#include "harmodt/envs/env.h"
#include "harmodt/report/mask_geometry.h"
#include "harmodt/report/plot.h"
#include "harmodt/report/stats.h"
#include "harmodt/report/tsne.h"

namespace harmodt::report {
namespace {

struct Block {
  enum Kind { kHeading, kPara, kTable, kImage };
  Block(Kind k, std::string t, std::vector<std::vector<std::string>> r = {}, std::string s = "")
      : kind(k), text(std::move(t)), rows(std::move(r)), src(std::move(s)) {}
  Kind kind;
  std::string text;                            // heading, paragraph or image caption
  std::vector<std::vector<std::string>> rows;  // table: first row is the header
  std::string src;                             // image file
};

int MethodRank(const std::string& m) {
  static const std::vector<std::string> order = {"mtbc",      "mtdt",      "prompt-dt",
                                                 "harmodt-r", "harmodt-m", "harmodt-f"};
  auto it = std::find(order.begin(), order.end(), m);
  return it == order.end() ? 100 : static_cast<int>(it - order.begin());
}

std::string Cell(const std::vector<double>& v) {
  if (v.empty()) return "-";
  if (v.size() == 1) return fmt::format("{:.3f} (1 seed)", v[0]);
  return fmt::format("{:.3f} ± {:.3f} ({} seeds)", Mean(v), Std(v), v.size());
}

// Whether any cell of `t` holds a value.
bool HasValues(const ResultTable& t) {
  for (const auto& m : t.values)
    for (const auto& c : m)
      if (!c.empty()) return true;
  return false;
}

// A file-name part: letters, digits, '-' and '_' only, one '_' for each run of other characters
// ("mt10 / near-optimal" -> "mt10_near-optimal").
std::string FileSafe(const std::string& s) {
  std::string o;
  for (char c : s) {
    const bool keep = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
    if (keep || (!o.empty() && o.back() != '_')) o += keep ? c : '_';
  }
  while (!o.empty() && o.back() == '_') o.pop_back();
  return o;
}

// The ablation axis a run varies along: its swept keys ("masks.eta_max"), "masks.score" for a
// HarmoDT-F/M score form other than the paper's, or "" for a method as the paper's table runs it.
std::string AxisOf(const RunInfo& r) {
  std::string axis;
  for (const auto& [k, v] : r.sweep_point) axis += (axis.empty() ? "" : "+") + k;
  if (axis.empty() && !r.variant.empty()) axis = "masks.score";
  return axis;
}

// The lines of one per-column figure: the main figure (each method of the paper's table, in the
// paper's form, in its own fixed colour) or one ablation axis (its runs, plus the paper-form runs of
// their methods as the reference each is read against).
struct LineSet {
  std::string axis;                           // "" for the main figure
  std::string tag;                            // the file-name part after the column ("" for main)
  std::vector<std::string> labels;            // row labels of the column, in paper order
  std::map<std::string, std::string> titles;  // legend title per label
  std::map<std::string, int> colours;         // palette index per label, no two alike
};

// Gives every label of `set` a palette colour: the fixed ones kept (the main figure's per-method
// colours), the others the first colours not taken, in order. `set` holds at most kMaxCurves labels.
void AssignColours(LineSet* set) {
  std::vector<bool> taken(Palette().size(), false);
  for (const auto& [l, c] : set->colours) taken[c] = true;
  for (const auto& l : set->labels) {
    if (set->colours.count(l)) continue;
    const size_t k = std::find(taken.begin(), taken.end(), false) - taken.begin();
    set->colours[l] = static_cast<int>(k), taken[k] = true;
  }
}

using LabelRuns = std::map<std::string, std::vector<const RunInfo*>>;

// The reference line's legend title on an axis: the method at its configured value.
std::string ReferenceTitle(const std::string& label, const RunInfo& r, const std::string& axis) {
  if (axis == "masks.score") return label + " [score=paper]";
  const auto it = r.settings.find(axis);  // one swept key: the run's configured value
  return it == r.settings.end() ? label + " (not swept)" : label + " [" + axis + "=" + it->second + "]";
}

// An axis's lines split so that no figure holds more than kMaxCurves: one figure per method when
// they do not fit together, and consecutive parts of a method's lines when those do not fit either.
std::vector<LineSet> SplitToFit(const LineSet& set, const LabelRuns& by) {
  if (set.labels.size() <= static_cast<size_t>(kMaxCurves)) return {set};
  std::map<std::string, std::vector<std::string>> per_method;
  std::vector<std::string> methods;
  for (const auto& l : set.labels) {
    const std::string& m = by.at(l)[0]->method;
    if (!per_method.count(m)) methods.push_back(m);
    per_method[m].push_back(l);
  }
  std::vector<LineSet> out;
  for (const auto& m : methods) {
    const auto& ls = per_method[m];
    for (size_t start = 0, part = 1; start < ls.size(); start += kMaxCurves, ++part) {
      const std::string tag = (set.tag.empty() ? "" : set.tag + "_") + m;
      LineSet s{set.axis, tag + (part > 1 ? "_part" + std::to_string(part) : ""), {}, {}, {}};
      for (size_t k = start; k < std::min(ls.size(), start + kMaxCurves); ++k) {
        s.labels.push_back(ls[k]);
        s.titles[ls[k]] = set.titles.at(ls[k]);
        if (set.colours.count(ls[k])) s.colours[ls[k]] = set.colours.at(ls[k]);
      }
      out.push_back(s);
    }
  }
  return out;
}

// The main figure's set and one set per ablation axis of a column (`ordered`: its labels in paper
// order).
std::vector<LineSet> LineSets(const LabelRuns& by, const std::vector<std::string>& ordered) {
  LineSet main{"", "", {}, {}, {}};
  std::map<std::string, LineSet> axes;
  for (const auto& l : ordered) {
    const std::string axis = AxisOf(*by.at(l)[0]);
    if (axis.empty()) {
      main.labels.push_back(l);
      main.titles[l] = l;
      const int rank = MethodRank(by.at(l)[0]->method);
      if (rank < static_cast<int>(Palette().size())) main.colours[l] = rank;
      continue;
    }
    LineSet& s = axes.try_emplace(axis, LineSet{axis, "by_" + FileSafe(axis), {}, {}, {}}).first->second;
    s.labels.push_back(l);
    s.titles[l] = l;
  }
  std::vector<LineSet> sets;
  if (!main.labels.empty())
    for (const LineSet& part : SplitToFit(main, by)) sets.push_back(part);
  for (auto& [axis, s] : axes) {
    std::set<std::string> methods;
    for (const auto& l : s.labels) methods.insert(by.at(l)[0]->method);
    std::vector<std::string> with_reference;
    for (const auto& l : ordered) {
      const RunInfo& r = *by.at(l)[0];
      if (AxisOf(r).empty() && methods.count(r.method)) {
        with_reference.push_back(l);
        s.titles[l] = ReferenceTitle(l, r, axis);
      } else if (AxisOf(r) == axis) {
        with_reference.push_back(l);
      }
    }
    s.labels = with_reference;
    for (const LineSet& part : SplitToFit(s, by)) sets.push_back(part);
  }
  for (LineSet& s : sets) AssignColours(&s);
  return sets;
}

// Parses `s` in full as a finite number.
bool ParseNumber(const std::string& s, double* out) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || !end || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

// The values one sweep key takes among the runs, in axis order: ascending when all are numeric,
// else in the order given to --grid (sweep_grid), then in order of appearance.
struct KeyAxis {
  std::vector<std::string> values;
  bool numeric = true;
  // Position of `v` in `values` (values.size() when absent).
  int Rank(const std::string& v) const {
    return static_cast<int>(std::find(values.begin(), values.end(), v) - values.begin());
  }
};

// Orders `a.values`: ascending when all are numeric, else as in `grid` (then as they came).
void SortAxis(KeyAxis& a, const std::vector<std::string>& grid) {
  if (a.numeric) {
    std::sort(a.values.begin(), a.values.end(), [](const std::string& x, const std::string& y) {
      double u = 0, w = 0;
      ParseNumber(x, &u), ParseNumber(y, &w);
      return u < w;
    });
    return;
  }
  auto pos = [&](const std::string& v) {
    return static_cast<size_t>(std::find(grid.begin(), grid.end(), v) - grid.begin());
  };
  std::stable_sort(a.values.begin(), a.values.end(),
                   [&](const std::string& x, const std::string& y) { return pos(x) < pos(y); });
}

void AddAxisValue(KeyAxis& a, const std::string& v) {
  if (std::find(a.values.begin(), a.values.end(), v) != a.values.end()) return;
  a.values.push_back(v);
  double x = 0;
  a.numeric = a.numeric && ParseNumber(v, &x);
}

// The first --grid order seen per key.
std::map<std::string, std::vector<std::string>> SweepGrids(const std::vector<RunInfo>& runs) {
  std::map<std::string, std::vector<std::string>> grid;
  for (const auto& r : runs)
    for (const auto& [k, vs] : r.sweep_grid)
      if (!grid.count(k)) grid[k] = vs;
  return grid;
}

std::map<std::string, KeyAxis> SweepAxes(const std::vector<RunInfo>& runs) {
  std::map<std::string, KeyAxis> axes;
  for (const auto& r : runs)
    for (const auto& [k, v] : r.sweep_point) AddAxisValue(axes[k], v);
  const auto grid = SweepGrids(runs);
  for (auto& [k, a] : axes) SortAxis(a, grid.count(k) ? grid.at(k) : std::vector<std::string>{});
  return axes;
}

// A run of a swept key's ablation and its point (swept key -> value text).
struct AblationMember {
  const RunInfo* run;
  std::map<std::string, std::string> point;
};

// `plain` (a run outside any sweep) is at sweep run `s`'s point but for `key` when both configs have
// every swept key of `s`, and agree on every key that both have except `key` and train.seed. (A key
// that only one of them has, e.g. one added by a later version, is not compared.)
bool SameButKey(const RunInfo& plain, const RunInfo& s, const std::string& key) {
  for (const auto& [k, v] : s.sweep_point)
    if (!plain.settings.count(k) || !s.settings.count(k)) return false;
  for (const auto& [k, v] : plain.settings) {
    if (k == key || k == "train.seed") continue;
    const auto it = s.settings.find(k);
    if (it != s.settings.end() && it->second != v) return false;
  }
  return true;
}

// The runs of `key`'s ablation: the sweep runs that swept it, and every run outside a sweep that
// SameButKey matches to one of them, at its configured value of `key`.
std::vector<AblationMember> AblationMembers(const std::vector<RunInfo>& runs, const std::string& key) {
  std::vector<AblationMember> m;
  std::vector<const RunInfo*> swept;
  for (const auto& r : runs)
    if (r.sweep_point.count(key)) m.push_back({&r, r.sweep_point}), swept.push_back(&r);
  for (const auto& r : runs) {
    if (!r.sweep_point.empty()) continue;
    for (const RunInfo* s : swept)
      if (SameButKey(r, *s, key)) {
        AblationMember a{&r, s->sweep_point};
        a.point[key] = r.settings.at(key);
        m.push_back(std::move(a));
        break;
      }
  }
  return m;
}

// Row label of a run in the results tables: "method", or "method [variant, k=v, ...]".
std::string RowLabel(const RunInfo& r) { return r.Label(); }

// The paper's names for the keys of its Section 5.3 ablations (axis labels).
std::string KeyTitle(const std::string& key) {
  static const std::map<std::string, std::string> names = {
      {"masks.sparsity", "S, mask sparsity"},
      {"masks.eta_max", "eta_max, upper bound of alpha_t"},
      {"masks.lambda", "lambda, balance factor of eq. 11"},
      {"masks.interval", "t_m, iterations between mask updates"},
      {"model.preset", "model size"}};
  auto it = names.find(key);
  return it == names.end() ? key : key + " (" + it->second + ")";
}

std::vector<std::vector<std::string>> TableRows(const ResultTable& t) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> head = {"method"};
  head.insert(head.end(), t.columns.begin(), t.columns.end());
  rows.push_back(head);
  for (size_t m = 0; m < t.methods.size(); ++m) {
    std::vector<std::string> r = {t.methods[m]};
    for (size_t c = 0; c < t.columns.size(); ++c) {
      // Best mean of the column in bold.
      double best = -1e300;
      for (size_t k = 0; k < t.methods.size(); ++k)
        if (!t.values[k][c].empty()) best = std::max(best, Mean(t.values[k][c]));
      std::string cell = Cell(t.values[m][c]);
      if (!t.values[m][c].empty() && Mean(t.values[m][c]) == best && t.methods.size() > 1)
        cell = "**" + cell + "**";
      r.push_back(cell);
    }
    rows.push_back(r);
  }
  return rows;
}

std::vector<std::vector<std::string>> RunRows(const std::vector<RunInfo>& runs) {
  std::vector<std::vector<std::string>> rows = {
      {"run", "method", "suite", "quality", "seed", "preset", "sparsity", "step", "train mean", "test mean"}};
  for (const auto& r : runs) {
    auto num = [](double x) { return std::isfinite(x) ? fmt::format("{:.4f}", x) : std::string("-"); };
    const std::string step = r.has_eval() ? std::to_string(r.eval.value("step", int64_t{0})) : "-";
    rows.push_back({r.name, r.method, r.suite, r.quality, std::to_string(r.seed), r.preset,
                    r.masked ? fmt::format("{:.2f}", r.sparsity) : "-", step, num(r.SuiteMean("train")),
                    num(r.SuiteMean("test"))});
  }
  return rows;
}

using TaskValuesOf = std::function<std::map<std::string, double>(const RunInfo&)>;

// Per (seed, task) differences of `runs` to `base` (training seed -> task -> value), paired by seed
// and task: diff[s][t] for TwoWayBootstrap. A run whose seed has no baseline run, or whose paired task
// count differs from the first pair's, is left out. *tasks: the paired task count (0: no pair).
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

std::string Verdict(const Interval& ci) {
  return ci.Resolved() ? (ci.estimate > 0 ? "resolved, better" : "resolved, worse") : "not resolved";
}

// The table cell a comparison's Holm-adjusted verdict goes into once its family is complete.
std::string HolmPlaceholder(size_t comparison) { return "\x01holm:" + std::to_string(comparison); }

std::string PairsText(size_t seeds, size_t tasks) {
  return fmt::format("{} seed{} x {} tasks", seeds, seeds == 1 ? "" : "s", tasks);
}

// The suite mean of each run that has task values.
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

// A comparison row's last five cells: difference, interval, resolved, Holm-adjusted verdict (a
// placeholder for comparison number `index` until its family is complete), pairs.
void FillDifference(const Interval& ci, const std::string& pairs, size_t index,
                    std::vector<std::string>* row) {
  const size_t n = row->size();
  (*row)[n - 5] = fmt::format("{:+.3f}", ci.estimate);
  (*row)[n - 4] = fmt::format("[{:+.3f}, {:+.3f}]", ci.lo, ci.hi);
  (*row)[n - 3] = ci.Resolved() ? (ci.estimate > 0 ? "yes, better" : "yes, worse") : "no";
  (*row)[n - 2] = HolmPlaceholder(index);
  (*row)[n - 1] = pairs;
}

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
          {"resolved", ci.Resolved()},
          {"interval", "two-way bootstrap over seeds and tasks"},
          {"p", ci.p},
          {"tolerance", ci.tolerance},
          {"seeds", seeds},
          {"tasks", tasks}};
}

class Writer {
 public:
  Writer(const std::vector<RunInfo>& runs, const std::vector<std::string>& left_out, const ReportOptions& opt)
      : runs_(runs), left_out_(left_out), opt_(opt) {}

  ReportSummary Write() {
    blocks_.push_back({Block::kHeading, opt_.title});
    std::set<std::string> files;  // where the evaluations came from (harmodt report --eval-file)
    for (const auto& r : runs_)
      if (!r.eval_file.empty()) files.insert(r.eval_file);
    std::string from;
    for (const auto& f : files) from += (from.empty() ? "" : " or ") + f;
    blocks_.push_back(
        {Block::kPara, fmt::format("{} runs. Metric: success rate (manipulation) or mean episode return "
                                   "(locomotion) of the final checkpoint, from each run's {}.",
                                   runs_.size(), from.empty() ? "eval.json" : from)});
    Numerics();
    if (!left_out_.empty()) {
      std::string list;
      for (const auto& l : left_out_) list += (list.empty() ? "" : "; ") + l;
      Para("Left out: " + std::to_string(left_out_.size()) +
           " run(s) whose evaluation is of an unfinished training (the final checkpoint at an earlier "
           "step than the configured train.steps): " +
           list + ".");
      for (const auto& l : left_out_) sum_.warnings.push_back("left out, training unfinished: " + l);
    }
    Tables();
    Comparisons();
    PerTaskTables();
    Curves();
    HarmonyFigure();
    DiagnosticsFigures();
    SparsityFigure();
    AblationFigures();
    MaskFigures();
    std::ofstream(opt_.out_dir + "/comparisons.json") << nlohmann::json(comparisons_).dump(2) << "\n";
    RenderMarkdown();
    RenderHtml();
    return sum_;
  }

 private:
  // The builds the runs came from: one numerics fingerprint (harmodt study's provenance.json), or
  // the mix, named in the report's first lines.
  void Numerics() {
    std::map<std::string, std::vector<std::string>> by;  // fingerprint -> runs
    size_t unknown = 0;
    for (const auto& r : runs_) {
      if (r.fingerprints.empty()) ++unknown;
      for (const auto& f : r.fingerprints) by[f].push_back(r.dir);
    }
    if (by.empty()) return;
    if (by.size() == 1 && unknown == 0) {
      Para(fmt::format("Every run trained with the numerics fingerprint {} (provenance.json).",
                       by.begin()->first));
      return;
    }
    std::string text = fmt::format(
        "**Mixed numerics.** The runs come from {} builds of different numerics "
        "fingerprints (provenance.json):",
        by.size() + (unknown ? 1 : 0));
    for (const auto& [f, dirs] : by) text += fmt::format(" {} ({} runs);", f, dirs.size());
    if (unknown) text += fmt::format(" no provenance ({} runs);", unknown);
    text.back() = '.';
    Para(text + " Differences between methods may include differences between builds.");
    sum_.warnings.push_back("mixed numerics fingerprints: see the report's first lines");
  }

  void Heading(const std::string& t) { blocks_.push_back({Block::kHeading, t}); }
  void Para(const std::string& t) { blocks_.push_back({Block::kPara, t}); }
  void Image(bool ok, const std::string& name, const std::string& caption, const std::string& err) {
    if (ok) {
      blocks_.push_back({Block::kImage, caption, {}, name + ".png"});
      sum_.figures.push_back(name + ".png");
    } else {
      Para("Figure not made: " + err);
      sum_.warnings.push_back(name + ": " + err);
    }
  }

  // `p` as one figure, or in parts of at most kMaxCurves curves (NAME, NAME_part2, ...).
  void Lines(const LinePlot& p, const std::string& name, const std::string& caption) {
    const std::vector<LinePlot> parts = SplitCurves(p);
    for (size_t k = 0; k < parts.size(); ++k) {
      const std::string n = k == 0 ? name : name + "_part" + std::to_string(k + 1);
      std::string err;
      Image(PlotLines(parts[k], opt_.out_dir, n, &err), n,
            parts.size() == 1 ? caption : fmt::format("{} Part {} of {}.", caption, k + 1, parts.size()),
            err);
    }
  }

  void Tables() {
    Heading("Results (Table 1/2 style)");
    Para(
        "Rows: methods, and one row per sweep point (method [key=value, ...]) for runs of `harmodt sweep`; "
        "columns: suite / dataset quality; cells: mean ± std over training seeds (one run per seed) of the "
        "suite mean over the trained tasks. Best mean per column in bold.");
    blocks_.push_back({Block::kTable, "", TableRows(BuildTable(runs_, "train"))});
    for (Evaluation e : {Evaluation::kBest, Evaluation::kLate}) {
      const ResultTable t = BuildTable(runs_, "train", e);
      if (!HasValues(t)) continue;
      Para(
          e == Evaluation::kBest
              ? "Best periodic evaluation over training (eval_history.jsonl, fewer episodes per task, chosen "
                "after the fact; the paper and its code report this one):"
              : fmt::format(
                    "Mean of the last {} periodic evaluations (eval_history.jsonl; per task, then over "
                    "tasks): several checkpoints, so less swayed by one checkpoint's luck than the "
                    "final one, and not chosen after the fact:",
                    kLateEvaluations));
      blocks_.push_back({Block::kTable, "", TableRows(t)});
    }
    const ResultTable test = BuildTable(runs_, "test");
    if (HasValues(test)) {
      Heading("Unseen tasks (test split, voted mask eq. 14)");
      blocks_.push_back({Block::kTable, "", TableRows(test)});
    }
    Heading("Runs");
    blocks_.push_back({Block::kTable, "", RunRows(runs_)});
  }

  // Runs by column ("suite / quality") and row label, both in order.
  std::map<std::string, std::map<std::string, std::vector<const RunInfo*>>> Groups() const {
    std::map<std::string, std::map<std::string, std::vector<const RunInfo*>>> g;
    for (const auto& r : runs_) g[r.suite + " / " + r.quality][r.Label()].push_back(&r);
    return g;
  }
  // Row labels of one column in paper order.
  static std::vector<std::string> Ordered(const std::map<std::string, std::vector<const RunInfo*>>& by) {
    std::vector<std::string> l;
    for (const auto& [k, v] : by) l.push_back(k);
    std::stable_sort(l.begin(), l.end(), [&](const std::string& a, const std::string& b) {
      const int ra = MethodRank(by.at(a)[0]->method), rb = MethodRank(by.at(b)[0]->method);
      return ra != rb ? ra < rb : a < b;
    });
    return l;
  }
  // One line per method: the mean over its runs (seeds) at each step, with the min-max band.
  static Series Band(const std::string& title, const std::vector<const RunInfo*>& rs,
                     const std::function<const Curve*(const RunInfo&)>& curve, int color) {
    std::map<double, std::vector<double>> at;
    for (const RunInfo* r : rs)
      if (const Curve* c = curve(*r))
        for (const auto& [x, y] : *c)
          if (std::isfinite(y)) at[x].push_back(y);
    Series se{title};
    se.color = color;
    for (const auto& [x, ys] : at) {
      se.points.push_back({x, Mean(ys)});
      se.lo.push_back(*std::min_element(ys.begin(), ys.end()));
      se.hi.push_back(*std::max_element(ys.begin(), ys.end()));
    }
    return se;
  }
  static std::string SeedNote(const std::vector<const RunInfo*>& rs) {
    return rs.size() == 1 ? "1 seed" : fmt::format("{} seeds", rs.size());
  }

  // Every column's line sets (LineSets): (column, set), columns in order.
  std::vector<std::pair<std::string, LineSet>> ColumnSets() const {
    std::vector<std::pair<std::string, LineSet>> out;
    for (const auto& [col, by] : Groups())
      for (LineSet& s : LineSets(by, Ordered(by))) out.emplace_back(col, std::move(s));
    return out;
  }
  static std::string FigureName(const std::string& kind, const std::string& col, const LineSet& set) {
    return kind + "_" + FileSafe(col) + (set.tag.empty() ? "" : "_" + set.tag);
  }
  static std::string SetTitle(const LineSet& set) { return set.axis.empty() ? "" : ", by " + set.axis; }
  static std::string SetNote(const LineSet& set) {
    return set.axis.empty() ? " The paper's table methods." : " Ablation along " + set.axis + ".";
  }
  static int ColourOf(const LineSet& set, const std::string& label) { return set.colours.at(label); }

  // Per column: the loss, and the periodic evaluation with the final one marked; the main figure
  // and one per ablation axis.
  void Curves() {
    Heading("Learning curves");
    Para(
        "Per suite / quality, a main figure with the paper's table methods, and one figure per ablation axis "
        "(score form, swept keys) with the paper-form runs of the same methods as reference. Lines: "
        "mean over training seeds; bands: min to max over seeds. On the evaluation figures a dot marks "
        "each line's final evaluation of the last checkpoint (eval.json, more episodes than the periodic "
        "ones).");
    std::set<std::string> without_history;
    const auto groups = Groups();
    for (const auto& [col, set] : ColumnSets()) {
      const auto& by = groups.at(col);
      const RunInfo& first = *by.at(set.labels[0])[0];
      const std::string metric = first.has_eval() ? first.eval.value("metric", "suite mean") : "suite mean";
      LinePlot e{"evaluation during training, " + col + SetTitle(set), "step", metric + " (suite mean)"};
      LinePlot l{"training loss, " + col + SetTitle(set), "step", "train/loss (action MSE)"};
      e.marks_title = "final evaluation (last checkpoint)";
      for (const auto& label : set.labels) CurveLines(by.at(label), set, label, &l, &e);
      std::string err;
      const std::string loss = FigureName("loss", col, set), eval = FigureName("eval", col, set);
      if (!l.series.empty())
        Image(PlotLines(l, opt_.out_dir, loss, &err), loss,
              "Training loss vs step, " + col + " (metrics.jsonl)." + SetNote(set), err);
      if (!e.series.empty())
        Image(PlotLines(e, opt_.out_dir, eval, &err), eval,
              "Suite " + metric + " of the periodic evaluations vs step, " + col +
                  " (eval_history.jsonl); dots: final evaluation." + SetNote(set),
              err);
      else if (without_history.insert(col).second)
        Para("No periodic evaluation (eval_history.jsonl) for " + col +
             ": only the final checkpoint was evaluated.");
    }
  }
  // One label's loss line, evaluation line and final-evaluation mark.
  static void CurveLines(const std::vector<const RunInfo*>& rs, const LineSet& set, const std::string& label,
                         LinePlot* loss, LinePlot* eval) {
    const int colour = ColourOf(set, label);
    const std::string title = set.titles.at(label) + " (" + SeedNote(rs) + ")";
    Series ls = Band(
        title, rs, [](const RunInfo& r) { return r.loss.empty() ? nullptr : &r.loss; }, colour);
    if (!ls.points.empty()) loss->series.push_back(ls);
    Series es = Band(
        title, rs, [](const RunInfo& r) { return r.eval_curve.empty() ? nullptr : &r.eval_curve; }, colour);
    if (es.points.empty()) return;
    eval->series.push_back(es);
    std::vector<double> fin;
    double step = 0;
    for (const RunInfo* r : rs)
      if (std::isfinite(r->SuiteMean("train")))
        fin.push_back(r->SuiteMean("train")), step = std::max(step, r->eval.value("step", 0.0));
    if (fin.empty()) return;
    Series mark{""};
    mark.points = {{step, Mean(fin)}};
    mark.marks = true;
    mark.color = colour;  // its line's
    eval->series.push_back(mark);
  }

  // Figure 2a: averaged harmony score over training, with masks (HarmoDT) against without.
  void HarmonyFigure() {
    Heading("Harmony score over training (Figure 2a)");
    Para(
        "Averaged harmony score (Definition 3.2) at every mask-update step, for every method on the same "
        "schedule and sampler draws: masked gradients g_bar_i for HarmoDT-R/M/F (with masks), dense "
        "gradients for the others (without masks). Mean over seeds, band min to max.");
    bool any = false;
    const auto groups = Groups();
    for (const auto& [col, set] : ColumnSets()) {
      const auto& by = groups.at(col);
      LinePlot p{"averaged harmony score, " + col + SetTitle(set), "step", "harmony score"};
      for (const auto& label : set.labels) {
        const auto& rs = by.at(label);
        Series se = Band(
            set.titles.at(label) + (rs[0]->masked ? " (with masks)" : " (without masks)"), rs,
            [](const RunInfo& r) { return r.harmony.empty() ? nullptr : &r.harmony; }, ColourOf(set, label));
        if (!se.points.empty()) p.series.push_back(se);
      }
      if (p.series.empty()) continue;
      any = true;
      std::string err;
      const std::string name = FigureName("harmony", col, set);
      Image(PlotLines(p, opt_.out_dir, name, &err), name,
            "Averaged harmony score over training, " + col + "." + SetNote(set), err);
    }
    if (!any) Para("No masks/harmony lines in metrics.jsonl (they are logged every masks.interval steps).");
  }

  struct DiagnosticKey {
    const char* key;
    const char* title;
    const char* ylabel;
    bool logy;
  };
  static const std::vector<DiagnosticKey>& DiagnosticKeys() {
    static const std::vector<DiagnosticKey> keys = {
        {"masks/agreement_share", "share of pruned entries decided by the agreement A",
         "share of the prune set", false},
        {"masks/a_part", "mean |a A| over active entries (agreement part of H)", "mean |a A|", true},
        {"masks/i_part", "mean b I over active entries (importance part of H)", "mean b I", true},
        {"masks/changed_since_init", "entries that differ from the ERK initialisation (mean over tasks)",
         "entries", false},
        {"masks/self_overlap", "Jaccard overlap of each mask with its own initialisation", "Jaccard", false},
        {"masks/pairwise_overlap", "mean pairwise Jaccard overlap between tasks", "Jaccard", false}};
    return keys;
  }

  // The mask-update diagnostics: the parts of H, the agreement share, mask movement.
  void DiagnosticsFigures() {
    bool heading = false;
    const auto groups = Groups();
    for (const auto& [col, set] : ColumnSets()) {
      for (const DiagnosticKey& k : DiagnosticKeys()) {
        LinePlot p = DiagnosticPlot(groups.at(col), set, k, col);
        if (p.series.empty()) continue;
        if (!heading) {
          Heading("Mask-update diagnostics");
          Para(
              "At every mask update, per task then averaged: the two parts of the harmony score "
              "H = a A + b I (a, b as the run's masks.score form sets them), the share of the pruned "
              "entries that the importance term alone would not have pruned (0: the agreement changes "
              "nothing), and how far the masks moved. Mean over seeds, band min to max.");
          heading = true;
        }
        std::string err;
        const std::string name = FigureName(FileSafe(std::string(k.key).substr(6)), col, set);
        Image(PlotLines(p, opt_.out_dir, name, &err), name,
              std::string(k.title) + ", " + col + "." + SetNote(set), err);
      }
    }
  }
  static LinePlot DiagnosticPlot(const LabelRuns& by, const LineSet& set, const DiagnosticKey& k,
                                 const std::string& col) {
    LinePlot p{std::string(k.title) + ", " + col + SetTitle(set), "step", k.ylabel};
    p.logy = k.logy;
    const Curve* random = nullptr;
    const std::string key = k.key;
    for (const auto& label : set.labels) {
      const auto& rs = by.at(label);
      Series se = Band(
          set.titles.at(label), rs,
          [&](const RunInfo& r) {
            auto it = r.mask_metrics.find(key);
            return it == r.mask_metrics.end() ? nullptr : &it->second;
          },
          ColourOf(set, label));
      if (se.points.empty()) continue;
      p.series.push_back(se);
      auto it = rs[0]->mask_metrics.find("masks/random_overlap");
      if (it != rs[0]->mask_metrics.end()) random = &it->second;
    }
    if (!p.series.empty() && key == "masks/pairwise_overlap" && random) {
      Series rnd{"two independent random ERK masks (expected)", *random};
      rnd.reference = true;
      p.series.push_back(rnd);
    }
    return p;
  }

  // Differences to a baseline with a paired bootstrap CI, final and best periodic evaluation:
  // every method against Prompt-DT, and the learned masks (HarmoDT-F/M, every score form) against
  // HarmoDT-R's random ones.
  void Comparisons() {
    Compare("prompt-dt", "Differences to Prompt-DT", [](const std::string&) { return true; });
    Compare(
        "harmodt-r", "Learned masks against random ones (differences to HarmoDT-R)",
        [](const std::string& l) { return l.rfind("harmodt-f", 0) == 0 || l.rfind("harmodt-m", 0) == 0; });
  }

  // One comparison into the printed summary (with `shown_baseline`) and comparisons.json.
  void Record(const std::string& group, const std::string& split, const std::string& which,
              const std::string& method, const std::string& shown_baseline, const std::string& baseline,
              const std::vector<double>& means, const Interval& ci, size_t seeds, size_t tasks,
              const Interval* pair = nullptr) {
    sum_.comparisons.push_back(
        fmt::format("{}, {}, {}: {} - {} = {:+.3f}, 95% CI [{:+.3f}, {:+.3f}] ({}): {}", group, split, which,
                    method, shown_baseline, ci.estimate, ci.lo, ci.hi, PairsText(seeds, tasks), Verdict(ci)));
    comparisons_.push_back(ComparisonJson(group, split, which, method, baseline, means, ci, seeds, tasks));
    if (pair) {  // the (seed, task)-pair bootstrap, for comparison with the two-way interval
      comparisons_.back()["pair_bootstrap_ci_low"] = pair->lo;
      comparisons_.back()["pair_bootstrap_ci_high"] = pair->hi;
    }
  }

  // The Holm adjustment over comparisons [first, end) (one family: the comparisons to one reference):
  // fills their placeholders in the tables since `first_block`, their comparisons.json entries and
  // summary lines, and states the family's size.
  void HolmFamily(size_t first, size_t first_block, const std::string& reference) {
    const size_t m = comparisons_.size() - first;
    if (m == 0) return;
    std::vector<double> p;
    for (size_t k = first; k < comparisons_.size(); ++k) p.push_back(comparisons_[k]["p"].get<double>());
    const std::vector<double> adj = HolmAdjust(p);
    std::map<std::string, std::string> cell;
    size_t resolved = 0, holm_resolved = 0;
    for (size_t k = first; k < comparisons_.size(); ++k) {
      nlohmann::json& c = comparisons_[k];
      const double a = adj[k - first];
      const bool raw = c["resolved"].get<bool>();
      const bool holm = raw && a < 1 - c["level"].get<double>();
      resolved += raw, holm_resolved += holm;
      c["holm_p"] = a, c["holm_family"] = m, c["holm_resolved"] = holm;
      const std::string sign = c["difference"].get<double>() > 0 ? "better" : "worse";
      cell[HolmPlaceholder(k)] = fmt::format("{} (p {:.3f})", holm ? "yes, " + sign : "no", a);
      sum_.comparisons[k] +=
          fmt::format("; Holm over {}: p {:.3f}, {}", m, a, holm ? "resolved" : "not resolved");
    }
    for (size_t b = first_block; b < blocks_.size(); ++b)
      for (auto& row : blocks_[b].rows)
        for (auto& c : row)
          if (auto it = cell.find(c); it != cell.end()) c = it->second;
    Para(
        fmt::format("This section makes {} comparisons to {}. {} of them are resolved on their own; beside "
                    "each raw verdict, \"Holm\" adjusts its two-sided bootstrap p-value for all {} (Holm's "
                    "step-down method, family-wise error 5%), and {} stay resolved. An interval end within "
                    "1e-9 x the largest difference of 0 counts as 0 (round-off).",
                    m, reference, resolved, m, holm_resolved));
  }

  void Compare(const std::string& baseline, const std::string& title,
               const std::function<bool(const std::string&)>& include) {
    bool heading = false;
    const size_t first = comparisons_.size(), first_block = blocks_.size();
    for (const auto& [col, by] : Groups()) {
      for (const char* split : {"train", "test"}) {
        for (Evaluation e : {Evaluation::kFinal, Evaluation::kBest, Evaluation::kLate}) {
          if (e != Evaluation::kFinal && std::string(split) == "test") continue;  // periodic: train split
          const TaskValuesOf values = [&](const RunInfo& r) { return r.TaskValues(e, split); };
          auto base_it = by.find(baseline);
          if (base_it == by.end()) continue;
          const auto base = BySeed(base_it->second, values);
          std::vector<std::vector<std::string>> rows = {
              {"method", "mean ± std over seeds", "difference to " + baseline, "95% CI (two-way bootstrap)",
               "resolved", "Holm", "pairs"}};
          for (const auto& label : Ordered(by)) {
            if (label != baseline && !include(label)) continue;
            const std::vector<double> means = SuiteMeans(by.at(label), values);
            if (means.empty()) continue;
            size_t tasks = 0;
            const auto diff = label == baseline ? std::vector<std::vector<double>>{}
                                                : PairedDifferences(by.at(label), base, values, &tasks);
            std::vector<std::string> row = {label, Cell(means), "-", "-", "-", "-", "-"};
            if (!diff.empty()) {
              const Interval ci = TwoWayBootstrap(diff, 10000, 0);
              const std::string which = EvaluationName(e);
              FillDifference(ci, PairsText(diff.size(), tasks), comparisons_.size(), &row);
              const Interval pair = PairBootstrap(diff, 10000, 0);
              Record(col, split, which, label, baseline, baseline, means, ci, diff.size(), tasks, &pair);
            }
            rows.push_back(row);
          }
          if (rows.size() < 3) continue;
          if (!heading) {
            Heading(title);
            Para(fmt::format(
                "Per (seed, task) pair: method minus {} on the same training seed and task. The 95% interval "
                "is a two-way bootstrap: each of 10,000 resamples draws the training seeds and, "
                "independently, "
                "the tasks with replacement (percentile interval), so that both the spread between training "
                "runs and the spread between tasks count; a difference is resolved when its interval "
                "excludes "
                "0 by more than round-off. \"best\" uses each run's best periodic evaluation "
                "(fewer episodes, chosen after the fact, as the paper reports), \"final\" the last "
                "checkpoint, and \"last {} periodic\" each task's mean over the last {} periodic "
                "evaluations.",
                baseline, kLateEvaluations, kLateEvaluations));
            heading = true;
          }
          Para(fmt::format("**{}, {} tasks, {}**", col, split,
                           e == Evaluation::kFinal  ? "final checkpoint"
                           : e == Evaluation::kBest ? "best periodic evaluation"
                                                    : EvaluationName(e) + " evaluations (mean)"));
          blocks_.push_back({Block::kTable, "", rows});
        }
      }
    }
    if (heading) HolmFamily(first, first_block, baseline);
  }

  // Per-task final metric, mean over seeds, one column per method.
  void PerTaskTables() {
    bool heading = false;
    for (const auto& [col, by] : Groups()) {
      for (const char* split : {"train", "test"}) {
        const auto labels = Ordered(by);
        std::map<std::string, std::map<std::string, std::vector<double>>> cell;  // task -> label -> seeds
        for (const auto& label : labels)
          for (const RunInfo* r : by.at(label))
            for (const auto& [t, v] : r->TaskMetrics(split)) cell[t][label].push_back(v);
        if (cell.empty()) continue;
        if (!heading) {
          Heading("Per-task results");
          Para("Final checkpoint, mean over training seeds, per task.");
          heading = true;
        }
        std::vector<std::vector<std::string>> rows = {{"task"}};
        for (const auto& l : labels) rows[0].push_back(l);
        for (const auto& [t, by_label] : cell) {
          std::vector<std::string> row = {t};
          for (const auto& l : labels) {
            auto it = by_label.find(l);
            row.push_back(it == by_label.end() ? "-" : fmt::format("{:.3f}", Mean(it->second)));
          }
          rows.push_back(row);
        }
        Para(fmt::format("**{}, {} tasks**", col, split));
        blocks_.push_back({Block::kTable, "", rows});
      }
    }
  }

  // Figure 2b: success vs sparsity when masked runs differ in masks.sparsity.
  void SparsityFigure() {
    std::map<std::string, std::map<double, std::vector<double>>> pts;
    std::set<double> levels;
    for (const auto& r : runs_)
      if (r.masked && std::isfinite(r.SuiteMean("train"))) {
        pts[r.method][r.sparsity].push_back(r.SuiteMean("train"));
        levels.insert(r.sparsity);
      }
    if (levels.size() < 2) return;
    Heading("Performance vs sparsity (Figure 2b)");
    LinePlot p{"suite mean vs mask sparsity", "masks.sparsity", "suite mean"};
    for (const auto& [m, by] : pts) {
      Series s{m};
      for (const auto& [sp, v] : by) s.points.push_back({sp, Mean(v)}), s.err.push_back(Std(v));
      p.series.push_back(s);
    }
    std::string err;
    Image(PlotLines(p, opt_.out_dir, "sparsity", &err), "sparsity",
          "Suite mean (± std over seeds) of masked runs at each sparsity S.", err);
  }

  // Section 5.3: one figure (and table) per swept key that takes >= 2 values among the runs.
  void AblationFigures() {
    const std::map<std::string, KeyAxis> axes = SweepAxes(runs_);
    if (axes.empty()) return;
    Heading("Ablations (Section 5.3)");
    Para(
        "Runs of `harmodt sweep` (sweep_point.json): for each swept key, the suite mean (± std over training "
        "seeds) against the key's value, one line per method; other swept keys, and the suite, appear in the "
        "line label when they vary. A run outside the sweep joins a key's figure at its configured value "
        "when "
        "its config.json agrees with a sweep run's in every other key but the seed.");
    const auto grid = SweepGrids(runs_);
    bool any = false;
    for (const auto& entry : axes) {
      const std::string& key = entry.first;
      // The members hold every sweep run of the key, so their values are the sweep's and the joiners'.
      const std::vector<AblationMember> members = AblationMembers(runs_, key);
      KeyAxis axis;
      for (const auto& m : members) AddAxisValue(axis, m.point.at(key));
      SortAxis(axis, grid.count(key) ? grid.at(key) : std::vector<std::string>{});
      if (axis.values.size() < 2) continue;
      any = true;
      for (const char* split : {"train", "test"}) AblationFigure(key, axis, members, split);
    }
    if (!any) Para("No swept key takes two or more values among these runs.");
  }

  void AblationFigure(const std::string& key, const KeyAxis& axis, const std::vector<AblationMember>& members,
                      const std::string& split) {
    std::vector<const AblationMember*> rs;
    for (const auto& m : members)
      if (std::isfinite(m.run->SuiteMean(split))) rs.push_back(&m);
    if (rs.empty()) return;
    // Which of the other swept keys (missing = "-") and suites vary among these runs.
    std::map<std::string, std::set<std::string>> others;
    std::set<std::string> suites;
    for (const AblationMember* m : rs) {
      suites.insert(m->run->suite + " / " + m->run->quality);
      for (const auto& [k, v] : m->point)
        if (k != key) others[k];
    }
    for (const AblationMember* m : rs)
      for (auto& [k, vals] : others) vals.insert(m->point.count(k) ? m->point.at(k) : "-");
    auto label = [&](const AblationMember& m) {
      const RunInfo& r = *m.run;
      std::string l = r.method;
      if (suites.size() > 1) l += " " + r.suite + " / " + r.quality;
      std::string rest;
      for (const auto& [k, vals] : others)
        if (vals.size() > 1)
          rest += (rest.empty() ? "" : ", ") + k + "=" + (m.point.count(k) ? m.point.at(k) : "-");
      return rest.empty() ? l : l + " [" + rest + "]";
    };
    std::map<std::string, std::map<int, std::vector<const RunInfo*>>> runs_at;  // label -> value rank -> runs
    std::map<std::string, int> rank;                                            // label -> method rank
    std::map<std::string, int> joined;  // label -> value rank of the runs outside the sweep
    for (const AblationMember* m : rs) {
      const int v = axis.Rank(m->point.at(key));
      runs_at[label(*m)][v].push_back(m->run);
      rank[label(*m)] = MethodRank(m->run->method);
      if (m->run->sweep_point.empty()) joined.emplace(label(*m), v);
    }
    std::vector<std::string> order;
    for (const auto& [l, at] : runs_at) order.push_back(l);
    std::stable_sort(order.begin(), order.end(),
                     [&](const std::string& a, const std::string& b) { return rank[a] < rank[b]; });
    const bool test = split == "test";
    LinePlot p{fmt::format("suite mean vs {}{}", key, test ? " (unseen tasks)" : ""), KeyTitle(key),
               test ? "suite mean, unseen tasks" : "suite mean"};
    p.margin = 0.05;
    std::vector<double> xs;
    for (const auto& v : axis.values) {
      double x = 0;
      xs.push_back(axis.numeric && ParseNumber(v, &x) ? x : static_cast<double>(xs.size()));
    }
    if (!axis.numeric) p.xtic_labels = axis.values;
    p.logx = axis.numeric && xs.front() > 0 && xs.back() / xs.front() >= 50;
    std::vector<std::vector<std::string>> table = {{"line"}};
    for (const auto& v : axis.values) table[0].push_back(key + "=" + v);
    for (const auto& l : order) {
      // On unseen tasks MTDT is given the nearest training task by the true goal: an oracle.
      Series se{test && l.rfind("mtdt", 0) == 0 ? l + " (oracle: nearest training task)" : l};
      std::vector<std::string> row = {l};
      for (size_t i = 0; i < axis.values.size(); ++i) {
        auto it = runs_at.at(l).find(static_cast<int>(i));
        if (it == runs_at.at(l).end()) {
          row.push_back("-");
          continue;
        }
        std::vector<double> means;  // per seed
        for (const RunInfo* r : it->second) means.push_back(r->SuiteMean(split));
        row.push_back(Cell(means));
        se.points.push_back({xs[i], Mean(means)});
        se.err.push_back(Std(means));
      }
      p.series.push_back(se);
      table.push_back(row);
    }
    const std::string name = "ablation_" + FileSafe(key) + (test ? "_test" : "");
    Para(fmt::format("**{}**{}: {} runs.", KeyTitle(key), test ? " on unseen tasks (test split)" : "",
                     rs.size()));
    blocks_.push_back({Block::kTable, "", table});
    Lines(p, name,
          fmt::format("Suite mean{} (± std over training seeds) vs {}, one line per method.",
                      test ? " on unseen tasks" : "", key));
    AblationDifferences(key, axis, order, runs_at, joined, split);
  }

  // Along each line of an ablation: every value against the line's reference value, paired by seed and
  // task (final checkpoint). The reference is the value of the runs outside the sweep that joined the
  // line (the setting they were run at, e.g. a study's), else the line's first value on the axis.
  void AblationDifferences(const std::string& key, const KeyAxis& axis, const std::vector<std::string>& order,
                           const std::map<std::string, std::map<int, std::vector<const RunInfo*>>>& runs_at,
                           const std::map<std::string, int>& joined, const std::string& split) {
    const TaskValuesOf values = [&](const RunInfo& r) { return r.TaskValues(Evaluation::kFinal, split); };
    std::vector<std::vector<std::string>> rows = {
        {"line", "value", "reference", "mean ± std over seeds", "difference to the reference",
         "95% CI (two-way bootstrap)", "resolved", "Holm", "pairs"}};
    const size_t first = comparisons_.size();
    for (const auto& l : order) {
      const auto& at = runs_at.at(l);
      if (at.size() < 2) continue;
      const int ref = joined.count(l) ? joined.at(l) : at.begin()->first;
      const auto base = BySeed(at.at(ref), values);
      const std::string group = at.at(ref).front()->suite + " / " + at.at(ref).front()->quality;
      for (const auto& [v, rs] : at) {
        if (v == ref) continue;
        size_t tasks = 0;
        const auto diff = PairedDifferences(rs, base, values, &tasks);
        if (diff.empty()) continue;
        const Interval ci = TwoWayBootstrap(diff, 10000, 0);
        const std::string value = key + "=" + axis.values[v], reference = key + "=" + axis.values[ref];
        const std::vector<double> means = SuiteMeans(rs, values);
        std::vector<std::string> row = {l, value, reference, Cell(means), "", "", "", "", ""};
        FillDifference(ci, PairsText(diff.size(), tasks), comparisons_.size(), &row);
        rows.push_back(row);
        Record(group, split, "final", l + " " + value, reference, l + " " + reference, means, ci, diff.size(),
               tasks);
      }
    }
    if (rows.size() < 2) return;
    Para(fmt::format(
        "**{}{}, differences along each line** (final checkpoint): each value minus the line's reference, "
        "per (seed, task) pair on the same training seed and task, with the 95% two-way bootstrap interval "
        "over seeds and tasks as in the comparisons above. The reference is the value of the runs outside "
        "the sweep that joined the line, else the line's first value.",
        KeyTitle(key), split == "test" ? " on unseen tasks" : ""));
    const size_t first_block = blocks_.size();
    blocks_.push_back({Block::kTable, "", rows});
    HolmFamily(first, first_block, "the reference value of each line");
  }

  void MaskFigures() {
    bool any = false;
    std::vector<std::pair<const RunInfo*, MaskGeometry>> geometry;
    // Runs of the same folder name on other data (near/harmodt-f-s0, sub/harmodt-f-s0) are told apart
    // by their suite and quality, in the figure names and captions.
    std::map<std::string, int> name_count;
    for (const auto& r : runs_)
      if (!r.masks.rows.empty()) ++name_count[r.name];
    for (const auto& r : runs_) {
      const MaskRows& m = r.masks;
      const int n = static_cast<int>(m.rows.size());
      if (n == 0) continue;
      const bool shared = name_count[r.name] > 1;
      const std::string label = shared ? r.name + " (" + r.suite + " / " + r.quality + ")" : r.name;
      if (!any) Heading("Task masks (Figure 5 and overlap)");
      any = true;
      if (const envs::Family* fam = envs::TryFindFamily(r.suite))
        if (auto g = MaskOverlapVsTaskDistance(m, *fam)) geometry.emplace_back(&r, std::move(*g));
      std::vector<double> jac(size_t(n) * n), d2(size_t(n) * n);
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          jac[size_t(a) * n + b] = Jaccard(m.rows[a], m.rows[b]);
          const double d =
              static_cast<double>(Hamming(m.rows[a], m.rows[b])) / std::max<int64_t>(1, m.entries);
          d2[size_t(a) * n + b] = d * d;
        }
      const std::string stem = FileSafe(shared ? r.name + "_" + r.suite + "_" + r.quality : r.name);
      std::string base = stem;  // unique file names even when two runs share name, suite and quality
      for (int k = 2; !used_bases_.insert(base).second; ++k) base = stem + "_" + std::to_string(k);
      std::string err;
      Image(PlotHeatmap("mask overlap " + label, m.task_names, jac, opt_.out_dir, "overlap_" + base, &err),
            "overlap_" + base,
            "Pairwise Jaccard overlap |Ma ∧ Mb| / |Ma ∨ Mb| of the task masks of " + label + ".", err);
      if (n < 3) {
        Para("t-SNE of " + label + " skipped: it needs at least 3 tasks.");
        continue;
      }
      TsneConfig tc;
      tc.iterations = opt_.tsne_iterations;
      const std::vector<double> y = Tsne(d2, n, tc);
      Image(PlotScatter("t-SNE of task masks, " + label, m.task_names, y, opt_.out_dir, "tsne_" + base, &err),
            "tsne_" + base,
            fmt::format("Exact t-SNE of the task masks of {} (Hamming distances, KL {:.3f}).", label,
                        TsneKl(d2, n, y, tc.perplexity)),
            err);
    }
    if (!geometry.empty()) MaskGeometrySection(geometry);
  }

  // Do close tasks share more of their masks? One table row per masked run of a family with a goal
  // geometry, and per suite a figure of the mean overlap against the goal distance.
  void MaskGeometrySection(const std::vector<std::pair<const RunInfo*, MaskGeometry>>& geometry) {
    Para(
        "**Mask overlap and task distance.** Pairwise Jaccard overlap of the final task masks against the "
        "distance between the tasks' goals (velocity difference; angle between directions), over every task "
        "pair. r: Pearson's correlation; p: two-sided Mantel permutation test (the tasks relabelled: every "
        "relabelling for up to 7 tasks, else 9,999 random ones and the identity, so p >= 1 / 10,000). "
        "Independent random masks give r = 0 whatever their density, so r < 0 with a small p "
        "means close tasks share more of their masks: structure that training put there.");
    std::vector<std::vector<std::string>> table = {{"run", "data", "tasks", "r (overlap, distance)",
                                                    "Mantel p", "overlap, closest quarter of pairs",
                                                    "overlap, farthest quarter"}};
    std::map<std::string, LinePlot> plots;  // by suite
    for (const auto& [r, g] : geometry) {
      const int n = static_cast<int>(r->masks.rows.size());
      table.push_back({r->name, r->suite + " / " + r->quality, std::to_string(n),
                       fmt::format("{:+.3f}", g.mantel.r), fmt::format("{:.4f}", g.mantel.p),
                       fmt::format("{:.4f}", g.near_overlap), fmt::format("{:.4f}", g.far_overlap)});
      auto it = plots
                    .try_emplace(r->suite, "mask overlap vs task distance, " + r->suite, "goal distance",
                                 "mean pairwise Jaccard overlap")
                    .first;
      const double top = *std::max_element(g.distance.begin(), g.distance.end());
      constexpr int kBins = 8;
      std::vector<double> sum(kBins, 0.0), count(kBins, 0.0);
      for (size_t k = 0; k < g.distance.size(); ++k) {
        const int b = std::min(kBins - 1, static_cast<int>(kBins * g.distance[k] / std::max(top, 1e-300)));
        sum[b] += g.overlap[k], count[b] += 1;
      }
      Series line(r->name + ", " + r->quality);
      for (int b = 0; b < kBins; ++b)
        if (count[b] > 0) line.points.emplace_back(top * (b + 0.5) / kBins, sum[b] / count[b]);
      it->second.series.push_back(std::move(line));
    }
    blocks_.push_back({Block::kTable, "", table});
    for (auto& [suite, plot] : plots) {
      plot.margin = 0.05;
      Lines(
          plot, "mask_geometry_" + FileSafe(suite),
          "Mean pairwise overlap of the task masks in 8 equal bins of the goal distance, one line per run (" +
              suite + ").");
    }
  }

  void RenderMarkdown() {
    std::ofstream o(opt_.out_dir + "/report.md");
    for (const Block& b : blocks_) {
      if (b.kind == Block::kHeading) o << (&b == &blocks_[0] ? "# " : "## ") << b.text << "\n\n";
      if (b.kind == Block::kPara) o << b.text << "\n\n";
      if (b.kind == Block::kImage) o << "![" << b.text << "](" << b.src << ")\n\n*" << b.text << "*\n\n";
      if (b.kind != Block::kTable) continue;
      for (size_t i = 0; i < b.rows.size(); ++i) {
        o << "|";
        for (const auto& c : b.rows[i]) o << " " << c << " |";
        o << "\n";
        if (i == 0) {
          o << "|";
          for (size_t k = 0; k < b.rows[0].size(); ++k) o << "---|";
          o << "\n";
        }
      }
      o << "\n";
    }
  }

  static std::string Html(const std::string& s) {
    std::string o;
    bool bold = false;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s.compare(i, 2, "**") == 0) {
        o += bold ? "</b>" : "<b>";
        bold = !bold, ++i;
      } else if (s[i] == '<')
        o += "&lt;";
      else if (s[i] == '>')
        o += "&gt;";
      else if (s[i] == '&')
        o += "&amp;";
      else
        o += s[i];
    }
    return o;
  }

  void RenderHtml() {
    std::ofstream o(opt_.out_dir + "/report.html");
    o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << Html(opt_.title)
      << "</"
         "title><style>body{font-family:sans-serif;max-width:1000px;margin:auto}table{border-collapse:"
         "collapse}"
         "td,th{border:1px solid #999;padding:3px 8px}img{max-width:100%}</style></head><body>\n";
    for (const Block& b : blocks_) {
      if (b.kind == Block::kHeading)
        o << (&b == &blocks_[0] ? "<h1>" : "<h2>") << Html(b.text)
          << (&b == &blocks_[0] ? "</h1>\n" : "</h2>\n");
      if (b.kind == Block::kPara) o << "<p>" << Html(b.text) << "</p>\n";
      if (b.kind == Block::kImage)
        o << "<figure><img src=\"" << b.src << "\" alt=\"" << Html(b.text) << "\"><figcaption>"
          << Html(b.text) << "</figcaption></figure>\n";
      if (b.kind != Block::kTable) continue;
      o << "<table>\n";
      for (size_t i = 0; i < b.rows.size(); ++i) {
        o << "<tr>";
        for (const auto& c : b.rows[i]) o << (i ? "<td>" : "<th>") << Html(c) << (i ? "</td>" : "</th>");
        o << "</tr>\n";
      }
      o << "</table>\n";
    }
    o << "</body></html>\n";
  }

  const std::vector<RunInfo>& runs_;
  const std::vector<std::string>& left_out_;
  const ReportOptions& opt_;
  std::vector<Block> blocks_;
  ReportSummary sum_;
  std::set<std::string> used_bases_;
  std::vector<nlohmann::json> comparisons_;
};

}  // namespace

ResultTable BuildTable(const std::vector<RunInfo>& runs, const std::string& split, Evaluation e) {
  ResultTable t;
  std::set<std::string> cols;
  // One row per method and sweep point, in paper order, then by the points' values (axis order).
  const std::map<std::string, KeyAxis> axes = SweepAxes(runs);
  auto point_key = [&](const RunInfo& r) {
    std::vector<std::pair<std::string, int>> k;
    for (const auto& [key, v] : r.sweep_point) k.push_back({key, axes.at(key).Rank(v)});
    return k;
  };
  std::vector<const RunInfo*> firsts;  // the first run of each row
  std::set<std::string> labels;
  for (const auto& r : runs) {
    cols.insert(r.suite + " / " + r.quality);
    if (labels.insert(RowLabel(r)).second) firsts.push_back(&r);
  }
  std::stable_sort(firsts.begin(), firsts.end(), [&](const RunInfo* a, const RunInfo* b) {
    if (MethodRank(a->method) != MethodRank(b->method)) return MethodRank(a->method) < MethodRank(b->method);
    if (a->method != b->method) return a->method < b->method;
    return point_key(*a) < point_key(*b);
  });
  for (const RunInfo* r : firsts) t.methods.push_back(RowLabel(*r));
  t.columns.assign(cols.begin(), cols.end());
  t.values.assign(t.methods.size(), std::vector<std::vector<double>>(t.columns.size()));
  for (const auto& r : runs) {
    const double v = r.Mean(e, split);
    if (!std::isfinite(v)) continue;
    const size_t m = std::find(t.methods.begin(), t.methods.end(), RowLabel(r)) - t.methods.begin();
    const size_t c =
        std::find(t.columns.begin(), t.columns.end(), r.suite + " / " + r.quality) - t.columns.begin();
    t.values[m][c].push_back(v);
  }
  return t;
}

ReportSummary WriteReport(const std::vector<RunInfo>& runs, const ReportOptions& opt) {
  HARMODT_REQUIRE(!runs.empty(), "harmodt report: give at least one run folder");
  std::error_code ec;
  std::filesystem::create_directories(opt.out_dir, ec);
  HARMODT_REQUIRE(!ec, "--out '{}': cannot create the folder ({})", opt.out_dir, ec.message());
  // An evaluation of an unfinished training is not a result of the configured budget: such runs are
  // left out of every table, comparison and figure, and named at the top.
  std::vector<RunInfo> kept;
  std::vector<std::string> left_out;
  for (const auto& r : runs)
    if (r.EvalUnfinished())
      left_out.push_back(
          fmt::format("{} (step {} of {})", r.dir, r.eval.value("step", int64_t{0}), r.planned_steps));
    else
      kept.push_back(r);
  HARMODT_REQUIRE(!kept.empty(), "harmodt report: every run given is unfinished ({})", left_out[0]);
  return Writer(kept, left_out, opt).Write();
}

}  // namespace harmodt::report
