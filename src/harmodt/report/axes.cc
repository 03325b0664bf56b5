// The report's ablation axes (see axes.h).
#include "harmodt/report/axes.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>

#include "harmodt/report/document.h"
#include "harmodt/report/plot.h"

namespace harmodt::report {
namespace {

// The ablation axis a run varies along: its swept keys ("masks.eta_max"), "masks.score" for a mask
// form other than the default (RunInfo::variant: a score form, a mask scope), or "" for a method as
// the paper's table runs it.
std::string AxisOf(const RunInfo& r) {
  std::string axis;
  for (const auto& [k, v] : r.sweep_point) axis += (axis.empty() ? "" : "+") + k;
  if (axis.empty() && !r.variant.empty()) axis = "masks.score";
  return axis;
}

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

// The reference line's legend title on an axis: the method at its configured value, inside the
// label's own brackets when it has them ("harmodt-f [score=normalized, masks.sparsity=0.2]").
std::string ReferenceTitle(const std::string& label, const RunInfo& r, const std::string& axis) {
  if (axis == "masks.score") return label + (r.method == "harmodt-r" ? " [scope=blocks]" : " [score=paper]");
  const auto it = r.settings.find(axis);  // one swept key: the run's configured value
  if (it == r.settings.end()) return label + " (not swept)";
  const std::string at = axis + "=" + it->second;
  return !label.empty() && label.back() == ']' ? label.substr(0, label.size() - 1) + ", " + at + "]"
                                               : label + " [" + at + "]";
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

}  // namespace

int MethodRank(const std::string& m) {
  // mtiql, then harmodt-s, last: a method added later keeps the others' ranks, so their colours stay as they
  // were.
  static const std::vector<std::string> order = {"mtbc",      "mtdt",      "prompt-dt", "harmodt-r",
                                                 "harmodt-m", "harmodt-f", "mtiql",     "harmodt-s"};
  auto it = std::find(order.begin(), order.end(), m);
  return it == order.end() ? 100 : static_cast<int>(it - order.begin());
}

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

bool ParseNumber(const std::string& s, double* out) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || !end || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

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
    std::vector<const RunInfo*> swept;
    for (const auto& l : s.labels) swept.push_back(by.at(l)[0]);
    // A run outside the sweeps is a reference line of the axis: on one swept key, when its config is a
    // swept run's but for that key and the seed (AblationMembers' rule, so a `normalized` line is read
    // against the `normalized` runs, not the paper form's); on the score axis or several keys at once,
    // when it is its method's paper form.
    const bool one_key = axis != "masks.score" && axis.find('+') == std::string::npos;
    auto is_reference = [&](const RunInfo& r) {
      if (!r.sweep_point.empty() || (!one_key && !AxisOf(r).empty())) return false;
      return std::any_of(swept.begin(), swept.end(), [&](const RunInfo* w) {
        return w->method == r.method && (!one_key || SameButKey(r, *w, axis));
      });
    };
    // Each method's reference lines first, then its axis lines, methods in paper order.
    std::vector<std::string> with_reference;
    std::set<std::string> references;
    std::map<std::string, size_t> method_pos;
    for (const auto& l : ordered) {
      const RunInfo& r = *by.at(l)[0];
      const bool reference = is_reference(r);
      if (!reference && AxisOf(r) != axis) continue;
      if (reference) references.insert(l), s.titles[l] = ReferenceTitle(l, r, axis);
      with_reference.push_back(l);
      method_pos.emplace(r.method, method_pos.size());
    }
    auto place = [&](const std::string& l) {
      return std::make_pair(method_pos.at(by.at(l)[0]->method), references.count(l) == 0);
    };
    std::stable_sort(with_reference.begin(), with_reference.end(),
                     [&](const std::string& a, const std::string& b) { return place(a) < place(b); });
    s.labels = with_reference;
    for (const LineSet& part : SplitToFit(s, by)) sets.push_back(part);
  }
  for (LineSet& s : sets) AssignColours(&s);
  return sets;
}

int KeyAxis::Rank(const std::string& v) const {
  return static_cast<int>(std::find(values.begin(), values.end(), v) - values.begin());
}

void AddAxisValue(KeyAxis& a, const std::string& v) {
  if (std::find(a.values.begin(), a.values.end(), v) != a.values.end()) return;
  a.values.push_back(v);
  double x = 0;
  a.numeric = a.numeric && ParseNumber(v, &x);
}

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

}  // namespace harmodt::report
