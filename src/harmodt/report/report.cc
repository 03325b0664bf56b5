// The report writer (see report.h): the results tables and the report's sections, written into a
// Document (document.h) with the ablation axes of axes.h and the paired comparisons of comparisons.h.
#include "harmodt/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <tuple>

#include "harmodt/core/error.h"
#include "harmodt/envs/env.h"
#include "harmodt/report/axes.h"
#include "harmodt/report/comparisons.h"
#include "harmodt/report/document.h"
#include "harmodt/report/mask_geometry.h"
#include "harmodt/report/plot.h"
#include "harmodt/report/stats.h"
#include "harmodt/report/tsne.h"

namespace harmodt::report {
namespace {

// A table cell of per-seed values: "mean ± std (n seeds)", the value alone for one seed, "-" for none.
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

// Row label of a run in the results tables: "method", or "method [variant, k=v, ...]".
std::string RowLabel(const RunInfo& r) { return r.Label(); }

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

// One row per evaluation; with several evaluations of one folder (--eval-each), a column names each
// row's file.
std::vector<std::vector<std::string>> RunRows(const std::vector<RunInfo>& runs) {
  const bool repeats = std::any_of(runs.begin(), runs.end(), [](const RunInfo& r) { return r.repeat; });
  std::vector<std::vector<std::string>> rows = {
      {"run", "method", "suite", "quality", "seed", "preset", "sparsity", "step", "train mean", "test mean"}};
  if (repeats) rows[0].insert(rows[0].begin() + 1, "evaluation");
  for (const auto& r : runs) {
    auto num = [](double x) { return std::isfinite(x) ? fmt::format("{:.4f}", x) : std::string("-"); };
    const std::string step = r.has_eval() ? std::to_string(r.eval.value("step", int64_t{0})) : "-";
    rows.push_back({r.name, r.method, r.suite, r.quality, std::to_string(r.seed), r.preset,
                    r.masked ? fmt::format("{:.2f}", r.sparsity) : "-", step, num(r.SuiteMean("train")),
                    num(r.SuiteMean("test"))});
    if (repeats) rows.back().insert(rows.back().begin() + 1, r.eval_file.empty() ? "-" : r.eval_file);
  }
  return rows;
}

class Writer {
 public:
  Writer(const std::vector<RunInfo>& runs, const std::vector<std::string>& left_out, const ReportOptions& opt)
      : runs_(runs), left_out_(left_out), opt_(opt) {}

  ReportSummary Write() {
    doc_.Heading(opt_.title);
    std::set<std::string> files;  // where the evaluations came from (harmodt report --eval-file)
    for (const auto& r : runs_)
      if (!r.eval_file.empty()) files.insert(r.eval_file);
    std::string from;
    const size_t repeats =
        std::count_if(runs_.begin(), runs_.end(), [](const RunInfo& r) { return r.repeat; });
    for (const auto& f : files) from += (from.empty() ? "" : repeats ? " and " : " or ") + f;
    const std::string metric =
        "Metric: success rate (manipulation) or mean episode return (locomotion) of the final checkpoint";
    if (repeats)
      doc_.Para(
          fmt::format("{} evaluations of {} runs. {}, from each of {} found in a run's folder, each "
                      "evaluation a row of its own (`--eval-each`); the figures of training draw each "
                      "run once.",
                      runs_.size(), runs_.size() - repeats, metric, from));
    else
      doc_.Para(fmt::format("{} runs. {}, from each run's {}.", runs_.size(), metric,
                            from.empty() ? "eval.json" : from));
    Numerics();
    if (!left_out_.empty()) {
      std::string list;
      for (const auto& l : left_out_) list += (list.empty() ? "" : "; ") + l;
      doc_.Para("Left out: " + std::to_string(left_out_.size()) +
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
    log_.WriteJson(opt_.out_dir + "/comparisons.json");
    doc_.WriteMarkdown(opt_.out_dir + "/report.md");
    doc_.WriteHtml(opt_.out_dir + "/report.html", opt_.title);
    sum_.comparisons = log_.Lines();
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
      doc_.Para(fmt::format("Every run trained with the numerics fingerprint {} (provenance.json).",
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
    doc_.Para(text + " Differences between methods may include differences between builds.");
    sum_.warnings.push_back("mixed numerics fingerprints: see the report's first lines");
  }

  void Image(bool ok, const std::string& name, const std::string& caption, const std::string& err) {
    if (ok) {
      doc_.Figure(caption, name + ".png");
      sum_.figures.push_back(name + ".png");
    } else {
      doc_.Para("Figure not made: " + err);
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
    doc_.Heading("Results (Table 1/2 style)");
    doc_.Para(
        "Rows: methods, and one row per sweep point (method [key=value, ...]) for runs of `harmodt sweep`; "
        "columns: suite / dataset quality; cells: mean ± std over training seeds (one run per seed) of the "
        "suite mean over the trained tasks. Best mean per column in bold.");
    doc_.Table(TableRows(BuildTable(runs_, "train")));
    for (Evaluation e : {Evaluation::kBest, Evaluation::kLate}) {
      const ResultTable t = BuildTable(runs_, "train", e);
      if (!HasValues(t)) continue;
      doc_.Para(
          e == Evaluation::kBest
              ? "Best periodic evaluation over training (eval_history.jsonl, fewer episodes per task, chosen "
                "after the fact; the paper and its code report this one):"
              : fmt::format(
                    "Mean of the last {} periodic evaluations (eval_history.jsonl; per task, then over "
                    "tasks): several checkpoints, so less swayed by one checkpoint's luck than the "
                    "final one, and not chosen after the fact:",
                    kLateEvaluations));
      doc_.Table(TableRows(t));
    }
    const ResultTable test = BuildTable(runs_, "test");
    if (HasValues(test)) {
      doc_.Heading("Unseen tasks (test split)");
      doc_.Para(
          "A row's label says how its unseen tasks were conditioned: a masked method's plain row uses the "
          "voted mask (eq. 14); \"prompt-chosen mask\" and \"prompt-chosen id\" the trained task whose "
          "policy best predicts the unseen task's prompt episode; \"oracle: nearest task by true goal\" the "
          "training task nearest by the true goal, which no other method is told.");
      doc_.Table(TableRows(test));
    }
    doc_.Heading("Runs");
    doc_.Table(RunRows(runs_));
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
  // Labels whose runs are all repeats (other evaluations of folders read before) have no line of
  // their own: their training is another label's.
  std::vector<std::pair<std::string, LineSet>> ColumnSets() const {
    std::vector<std::pair<std::string, LineSet>> out;
    for (const auto& [col, by] : Groups()) {
      std::vector<std::string> labels;
      for (const auto& l : Ordered(by))
        if (std::any_of(by.at(l).begin(), by.at(l).end(), [](const RunInfo* r) { return !r->repeat; }))
          labels.push_back(l);
      if (labels.empty()) continue;
      for (LineSet& s : LineSets(by, labels)) out.emplace_back(col, std::move(s));
    }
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
    doc_.Heading("Learning curves");
    doc_.Para(
        "Per suite / quality, a main figure with the paper's table methods, and one figure per ablation axis "
        "(score form, swept keys) with its reference: the paper-form runs on the score axis; on a swept "
        "key, the runs outside the sweep that are configured as a swept line but for that key. Lines: "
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
        doc_.Para("No periodic evaluation (eval_history.jsonl) for " + col +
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
    doc_.Heading("Harmony score over training (Figure 2a)");
    doc_.Para(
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
    if (!any)
      doc_.Para("No masks/harmony lines in metrics.jsonl (they are logged every masks.interval steps).");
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
        {"masks/pairwise_overlap", "mean pairwise Jaccard overlap between tasks", "Jaccard", false},
        {"masks/soft_density", "soft masks: effective density sum_j m_ij / n (mean over tasks)", "density",
         false},
        {"masks/soft_share", "soft masks: share of entries with 0 < m < 1 (mean over tasks)", "share", false},
        {"masks/conflicting", "soft masks: entries below the task's lower fence per update (mean over tasks)",
         "entries", true}};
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
          doc_.Heading("Mask-update diagnostics");
          doc_.Para(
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
    SoftMaskTable();
  }

  // harmodt-s: each run's per-task effective density at its last mask update.
  void SoftMaskTable() {
    std::vector<std::vector<std::string>> rows = {{"run", "tasks", "effective density: min", "median", "max",
                                                   "support density: min", "max",
                                                   "soft entries (mean share)"}};
    for (const RunInfo& run : runs_) {
      const RunInfo* r = &run;
      if (r->soft_density.empty() || r->repeat) continue;
      std::vector<double> d = r->soft_density;
      std::sort(d.begin(), d.end());
      const size_t n = d.size();
      const double median = n % 2 ? d[n / 2] : 0.5 * (d[n / 2 - 1] + d[n / 2]);
      const auto& sd = r->support_density;
      const auto [lo, hi] = std::minmax_element(sd.begin(), sd.end());
      rows.push_back(
          {r->name, std::to_string(n), fmt::format("{:.4f}", d.front()), fmt::format("{:.4f}", median),
           fmt::format("{:.4f}", d.back()), sd.empty() ? "-" : fmt::format("{:.4f}", *lo),
           sd.empty() ? "-" : fmt::format("{:.4f}", *hi), fmt::format("{:.4f}", Mean(r->soft_share))});
    }
    if (rows.size() == 1) return;
    doc_.Heading("Soft masks (harmodt-s)");
    doc_.Para(
        "Per run, at the last mask update: the effective density sum_j m_ij / n of each task's soft mask "
        "(masks/per_task/soft_density of metrics.jsonl), the density of its support (the entries with m > 0, "
        "which start at the ERK density and lose entries when fewer are recovered than fall below the "
        "floor), "
        "and the mean share of entries with a value strictly between 0 and 1.");
    doc_.Table(rows);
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

  // Differences to a baseline per (seed, task) pair with a two-way bootstrap CI, at the final, the
  // best periodic and the last periodic evaluations:
  // every method against Prompt-DT; the learned masks (HarmoDT-F/M/S, every score form) against
  // HarmoDT-R's random ones; and every masked method against MTDT, which is told the task id as the
  // masks are (Prompt-DT is not), so that what the masks add beyond the task identity shows. Each
  // is its own Holm family. On unseen tasks MTDT's label names its oracle, so that family stays on
  // the training tasks. Then one family per row label of ReportOptions::baselines: every other row
  // against it.
  void Comparisons() {
    const auto starts = [](const std::string& l, const char* prefix) { return l.rfind(prefix, 0) == 0; };
    Compare("prompt-dt", "Differences to Prompt-DT", [](const std::string&) { return true; });
    Compare("harmodt-r", "Learned masks against random ones (differences to HarmoDT-R)",
            [&](const std::string& l) {
              return starts(l, "harmodt-f") || starts(l, "harmodt-m") || starts(l, "harmodt-s");
            });
    Compare("mtdt", "Masks beyond the task id (differences to MTDT)",
            [&](const std::string& l) { return starts(l, "harmodt-"); });
    for (const auto& b : opt_.baselines)
      Compare(b, "Differences to " + b, [](const std::string&) { return true; });
  }

  void Compare(const std::string& baseline, const std::string& title,
               const std::function<bool(const std::string&)>& include) {
    bool heading = false;
    const size_t first = log_.size(), first_block = doc_.size();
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
              FillDifference(ci, diff.size(), tasks, log_.size(), &row);
              const Interval pair = PairBootstrap(diff, 10000, 0);
              log_.Record(col, split, which, label, baseline, baseline, means, ci, diff.size(), tasks, &pair);
            }
            rows.push_back(row);
          }
          if (rows.size() < 3) continue;
          if (!heading) {
            doc_.Heading(title);
            doc_.Para(fmt::format(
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
          doc_.Para(fmt::format("**{}, {} tasks, {}**", col, split,
                                e == Evaluation::kFinal  ? "final checkpoint"
                                : e == Evaluation::kBest ? "best periodic evaluation"
                                                         : EvaluationName(e) + " evaluations (mean)"));
          doc_.Table(rows);
        }
      }
    }
    if (heading) log_.HolmFamily(first, first_block, baseline, &doc_);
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
          doc_.Heading("Per-task results");
          doc_.Para("Final checkpoint, mean over training seeds, per task.");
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
        doc_.Para(fmt::format("**{}, {} tasks**", col, split));
        doc_.Table(rows);
      }
    }
  }

  // Success against the mask sparsity S (paper Figure 2b and the appendix ablation figure) when masked runs
  // of one configuration differ in masks.sparsity. One line per configuration: runs that agree in every
  // setting but masks.sparsity and the seed (so runs with another score form or lambda at one S never
  // mix), drawn when it has two or more levels, its mean over seeds with a band of ± one std. Each
  // Prompt-DT configuration (no masks: S = 0) is a grey dashed reference line across the S range.
  void SparsityFigure() {
    struct Line {
      const RunInfo* first = nullptr;
      std::map<double, std::vector<double>> at;  // S -> suite mean per seed
    };
    std::set<std::string> suites;
    for (const auto& r : runs_) suites.insert(r.suite + " / " + r.quality);
    // Everything that tells two configurations apart: the suite, the method and every setting but
    // masks.sparsity and the seed.
    auto signature = [](const RunInfo& r) {
      std::string sig = r.suite + "\n" + r.quality + "\n" + r.method;
      for (const auto& [k, v] : r.settings)
        if (k != "masks.sparsity" && k != "train.seed") sig += "\n" + k + "=" + v;
      return sig;
    };
    std::map<std::string, Line> masked, reference;
    for (const auto& r : runs_) {
      const double m = r.SuiteMean("train");
      if (!std::isfinite(m) || (!r.masked && r.method != "prompt-dt")) continue;
      Line& l = (r.masked ? masked : reference)[signature(r)];
      if (!l.first) l.first = &r;
      l.at[r.masked ? r.sparsity : 0.0].push_back(m);
    }
    for (auto it = masked.begin(); it != masked.end();)
      it = it->second.at.size() < 2 ? masked.erase(it) : ++it;
    if (masked.empty()) return;
    // A line's title: the method and score form, the suite when there are several, and the settings
    // in which it differs from another line of that title.
    auto base = [&](const RunInfo& r) {
      std::string t = r.variant.empty() ? r.method : r.method + " [" + r.variant + "]";
      return suites.size() > 1 ? t + " " + r.suite + " / " + r.quality : t;
    };
    std::vector<const Line*> lines;
    for (const auto& [sig, l] : masked) lines.push_back(&l);
    for (const auto& [sig, l] : reference) lines.push_back(&l);
    std::map<const Line*, std::string> title;
    for (const Line* l : lines) {
      std::string extra;
      for (const auto& [k, v] : l->first->settings) {
        if (k == "masks.sparsity" || k == "train.seed") continue;
        bool differs = false;
        for (const Line* o : lines)
          if (o != l && base(*o->first) == base(*l->first)) {
            const auto f = o->first->settings.find(k);
            differs = differs || f == o->first->settings.end() || f->second != v;
          }
        if (differs) extra += (extra.empty() ? "" : ", ") + k + "=" + v;
      }
      title[l] = base(*l->first) + (extra.empty() ? "" : " (" + extra + ")");
    }
    std::set<double> levels = {0.0};
    double lo = 1, hi = 0;
    for (const auto& [sig, l] : masked)
      for (const auto& [sp, v] : l.at) levels.insert(sp), lo = std::min(lo, sp), hi = std::max(hi, sp);
    doc_.Heading("Performance vs sparsity (Figure 2b)");
    std::vector<std::vector<std::string>> table = {{"line"}};
    for (double sp : levels) table[0].push_back(fmt::format("S = {}", sp));
    LinePlot p{"suite mean vs mask sparsity", "masks.sparsity (S)", "suite mean"};
    p.margin = 0.05;
    for (const Line* l : lines) {
      const bool ref = !l->first->masked;
      Series s{ref ? title[l] + ", no masks (S = 0)" : title[l]};
      s.reference = ref;
      if (ref) {
        const double m = Mean(l->at.begin()->second);
        s.points = {{lo, m}, {hi, m}};
      } else {
        for (const auto& [sp, v] : l->at) {
          const double m = Mean(v), sd = v.size() > 1 ? Std(v) : 0.0;
          s.points.push_back({sp, m}), s.lo.push_back(m - sd), s.hi.push_back(m + sd);
        }
      }
      p.series.push_back(s);
      std::vector<std::string> row = {title[l]};
      for (double sp : levels) row.push_back(l->at.count(sp) ? Cell(l->at.at(sp)) : "-");
      table.push_back(row);
    }
    doc_.Para(
        "Suite mean on the training tasks (final evaluation) against the mask sparsity S: one line per "
        "configuration of a masked method (runs that agree in every setting but S and the seed), mean over "
        "training seeds with a band of ± one standard deviation; Prompt-DT, which has no masks (S = 0), is "
        "the grey dashed reference line.");
    doc_.Table(table);
    Lines(p, "sparsity", "Suite mean (band: ± std over training seeds) against the mask sparsity S.");
  }

  // Section 5.3: one figure (and table) per swept key that takes >= 2 values among the runs.
  void AblationFigures() {
    const std::map<std::string, KeyAxis> axes = SweepAxes(runs_);
    if (axes.empty()) return;
    doc_.Heading("Ablations (Section 5.3)");
    doc_.Para(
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
    if (!any) doc_.Para("No swept key takes two or more values among these runs.");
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
    std::map<std::string, std::string> method_of;                               // label -> method
    std::map<std::string, int> joined;  // label -> value rank of the runs outside the sweep
    std::set<std::string> oracle;       // labels of MTDT/MTBC runs given the nearest task by the true goal
    std::set<std::string> chosen_id;  // labels of MTDT/MTBC runs whose unseen tasks' id came from the prompt
    for (const AblationMember* m : rs) {
      const int v = axis.Rank(m->point.at(key));
      runs_at[label(*m)][v].push_back(m->run);
      if (m->run->GoalOracle()) oracle.insert(label(*m));
      if (m->run->PromptChoice() == "prompt-id") chosen_id.insert(label(*m));
      rank[label(*m)] = MethodRank(m->run->method);
      method_of[label(*m)] = m->run->method;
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
      // On unseen tasks MTDT is given the nearest training task by the true goal: an oracle (not
      // when its id was chosen from the prompt episode, eval.unseen_mask = prompt).
      Series se{test && oracle.count(l)      ? l + " (oracle: nearest training task)"
                : test && chosen_id.count(l) ? l + " (prompt-chosen id)"
                                             : l};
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
    doc_.Para(fmt::format("**{}**{}: {} runs.", KeyTitle(key), test ? " on unseen tasks (test split)" : "",
                          rs.size()));
    doc_.Table(table);
    Lines(p, name,
          fmt::format("Suite mean{} (± std over training seeds) vs {}, one line per method.",
                      test ? " on unseen tasks" : "", key));
    AblationDifferences(key, axis, order, runs_at, joined, split);
    AgainstRandomAtEachValue(key, axis, order, runs_at, method_of, split);
  }

  // One paired comparison of an ablation table: the runs of `line` at `value` minus `base`.
  struct AxisPair {
    std::string line, value;
    std::string reference, baseline;  // the baseline's name in the table, and in the log
    const std::vector<const RunInfo*>* runs;
    const std::vector<const RunInfo*>* base;
  };

  // An ablation table of paired differences (final checkpoint): one row per pair with the 95% two-way
  // bootstrap interval over seeds and tasks, under `para`, as one Holm family named `family`.
  void AxisDifferenceTable(const std::vector<AxisPair>& pairs, const std::string& split,
                           const std::string& para, const std::string& family) {
    const TaskValuesOf values = [&](const RunInfo& r) { return r.TaskValues(Evaluation::kFinal, split); };
    std::vector<std::vector<std::string>> rows = {
        {"line", "value", "reference", "mean ± std over seeds", "difference to the reference",
         "95% CI (two-way bootstrap)", "resolved", "Holm", "pairs"}};
    const size_t first = log_.size();
    for (const AxisPair& p : pairs) {
      size_t tasks = 0;
      const auto diff = PairedDifferences(*p.runs, BySeed(*p.base, values), values, &tasks);
      if (diff.empty()) continue;
      const Interval ci = TwoWayBootstrap(diff, 10000, 0);
      const std::vector<double> means = SuiteMeans(*p.runs, values);
      std::vector<std::string> row = {p.line, p.value, p.reference, Cell(means), "", "", "", "", ""};
      FillDifference(ci, diff.size(), tasks, log_.size(), &row);
      rows.push_back(row);
      const RunInfo& b = *p.base->front();
      log_.Record(b.suite + " / " + b.quality, split, "final", p.line + " " + p.value, p.reference,
                  p.baseline, means, ci, diff.size(), tasks);
    }
    if (rows.size() < 2) return;
    doc_.Para(para);
    const size_t first_block = doc_.size();
    doc_.Table(rows);
    log_.HolmFamily(first, first_block, family, &doc_);
  }

  // Along each line of an ablation: every value against the line's reference value, paired by seed and
  // task (final checkpoint). The reference is the value of the runs outside the sweep that joined the
  // line (the setting they were run at, e.g. a study's), else the line's first value on the axis.
  void AblationDifferences(const std::string& key, const KeyAxis& axis, const std::vector<std::string>& order,
                           const std::map<std::string, std::map<int, std::vector<const RunInfo*>>>& runs_at,
                           const std::map<std::string, int>& joined, const std::string& split) {
    std::vector<AxisPair> pairs;
    for (const auto& l : order) {
      const auto& at = runs_at.at(l);
      if (at.size() < 2) continue;
      const int ref = joined.count(l) ? joined.at(l) : at.begin()->first;
      const std::string reference = key + "=" + axis.values[ref];
      for (const auto& [v, rs] : at)
        if (v != ref)
          pairs.push_back({l, key + "=" + axis.values[v], reference, l + " " + reference, &rs, &at.at(ref)});
    }
    AxisDifferenceTable(
        pairs, split,
        fmt::format("**{}{}, differences along each line** (final checkpoint): each value minus the line's "
                    "reference, per (seed, task) pair on the same training seed and task, with the 95% "
                    "two-way bootstrap interval over seeds and tasks as in the comparisons above. The "
                    "reference is the value of the runs outside the sweep that joined the line, else the "
                    "line's first value.",
                    KeyTitle(key), split == "test" ? " on unseen tasks" : ""),
        "the reference value of each line");
  }

  // Learned masks against random ones at the same value of the axis (final checkpoint): each value of
  // a HarmoDT-F/M/S line minus HarmoDT-R's line (the same suite and other swept keys) at that value,
  // paired by seed and task. The differences to HarmoDT-R in "Learned masks against random ones" are
  // to its default runs; along a sparsity axis this asks the question at every S.
  void AgainstRandomAtEachValue(
      const std::string& key, const KeyAxis& axis, const std::vector<std::string>& order,
      const std::map<std::string, std::map<int, std::vector<const RunInfo*>>>& runs_at,
      const std::map<std::string, std::string>& method_of, const std::string& split) {
    std::vector<AxisPair> pairs;
    for (const auto& l : order) {
      const std::string& m = method_of.at(l);
      if (m != "harmodt-f" && m != "harmodt-m" && m != "harmodt-s") continue;
      const auto random = runs_at.find("harmodt-r" + l.substr(m.size()));  // same suite and other keys
      if (random == runs_at.end()) continue;
      for (const auto& [v, rs] : runs_at.at(l)) {
        const auto at = random->second.find(v);
        const std::string value = key + "=" + axis.values[v];
        const std::string reference = random->first + " " + value;
        if (at != random->second.end()) pairs.push_back({l, value, reference, reference, &rs, &at->second});
      }
    }
    AxisDifferenceTable(
        pairs, split,
        fmt::format("**{}{}, learned masks against random ones at each value** (final checkpoint): each "
                    "value of a HarmoDT-F, -M or -S line minus HarmoDT-R's line at the same value, per "
                    "(seed, task) pair on the same training seed and task, with the 95% two-way bootstrap "
                    "interval over seeds and tasks.",
                    KeyTitle(key), split == "test" ? " on unseen tasks" : ""),
        "HarmoDT-R at the same value");
  }

  void MaskFigures() {
    bool any = false;
    std::vector<std::pair<const RunInfo*, MaskGeometry>> geometry;
    // Runs of the same folder name on other data (near/harmodt-f-s0, sub/harmodt-f-s0) are told apart
    // by their suite and quality, in the figure names and captions.
    std::map<std::string, int> name_count;
    for (const auto& r : runs_)
      if (!r.masks.rows.empty() && !r.repeat) ++name_count[r.name];
    for (const auto& r : runs_) {
      const MaskRows& m = r.masks;
      const int n = static_cast<int>(m.rows.size());
      if (n == 0 || r.repeat) continue;
      const bool shared = name_count[r.name] > 1;
      const std::string label = shared ? r.name + " (" + r.suite + " / " + r.quality + ")" : r.name;
      if (!any) doc_.Heading("Task masks (Figure 5 and overlap)");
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
        doc_.Para("t-SNE of " + label + " skipped: it needs at least 3 tasks.");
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
    doc_.Para(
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
    doc_.Table(table);
    for (auto& [suite, plot] : plots) {
      plot.margin = 0.05;
      Lines(
          plot, "mask_geometry_" + FileSafe(suite),
          "Mean pairwise overlap of the task masks in 8 equal bins of the goal distance, one line per run (" +
              suite + ").");
    }
  }

  const std::vector<RunInfo>& runs_;
  const std::vector<std::string>& left_out_;
  const ReportOptions& opt_;
  Document doc_;
  ComparisonLog log_;
  ReportSummary sum_;
  std::set<std::string> used_bases_;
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
  // The first evaluation kept of each folder (in each suite and quality) draws its training in the
  // figures; the others are repeats.
  std::set<std::tuple<std::string, std::string, std::string>> drawn;
  for (auto& r : kept) r.repeat = !drawn.insert({r.dir, r.suite, r.quality}).second;
  std::set<std::string> labels, seen;
  for (const auto& r : kept) labels.insert(r.Label());
  for (const auto& b : opt.baselines) {
    HARMODT_REQUIRE(b != "prompt-dt", "--baseline prompt-dt: every row is compared with prompt-dt already");
    HARMODT_REQUIRE(seen.insert(b).second, "--baseline '{}' is given twice", b);
    std::string rows;
    for (const auto& l : labels) rows += (rows.empty() ? "'" : ", '") + l + "'";
    HARMODT_REQUIRE(labels.count(b), "--baseline '{}': no row has that label (the rows: {})", b, rows);
  }
  UniqueRunNames(kept);
  return Writer(kept, left_out, opt).Write();
}

}  // namespace harmodt::report
