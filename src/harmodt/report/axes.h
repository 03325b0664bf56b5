// The report's ablation axes: which overrides a run differs in from the paper's form of its method,
// the per-column line sets of the figures (the paper's methods, then one set per axis with its
// reference lines), and the values each swept key takes in axis order. Private to
// src/harmodt/report.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "harmodt/report/runs.h"

namespace harmodt::report {

// A method's place in the paper's order (MTBC, MTDT, Prompt-DT, HarmoDT-R/M/F); 100 for others.
int MethodRank(const std::string& method);

// The paper's names for the keys of its Section 5.3 ablations (axis labels): "key (name)", or the
// key alone when the paper does not name it.
std::string KeyTitle(const std::string& key);

// Parses `s` in full as a finite number.
bool ParseNumber(const std::string& s, double* out);

// The runs of one column ("suite / quality") by row label.
using LabelRuns = std::map<std::string, std::vector<const RunInfo*>>;

// The lines of one per-column figure: the main figure (each method of the paper's table, in the
// paper's form, in its own fixed colour) or one ablation axis (its runs, plus the reference each is
// read against: on one swept key, the runs outside the sweep whose config is a swept run's but for
// that key, as the ablation tables join them; on the score axis, the paper-form runs).
struct LineSet {
  std::string axis;                           // "" for the main figure
  std::string tag;                            // the file-name part after the column ("" for main)
  std::vector<std::string> labels;            // row labels of the column, in paper order
  std::map<std::string, std::string> titles;  // legend title per label
  std::map<std::string, int> colours;         // palette index per label, no two alike
};

// The main figure's sets and each ablation axis's sets of a column (`ordered`: its labels in paper
// order), none with more than kMaxCurves lines, every label with its palette colour.
std::vector<LineSet> LineSets(const LabelRuns& by, const std::vector<std::string>& ordered);

// The values one sweep key takes among the runs, in axis order: ascending when all are numeric,
// else in the order given to --grid (sweep_grid), then in order of appearance.
struct KeyAxis {
  std::vector<std::string> values;
  bool numeric = true;
  // Position of `v` in `values` (values.size() when absent).
  int Rank(const std::string& v) const;
};

// Adds `v` to `a.values` unless it is there.
void AddAxisValue(KeyAxis& a, const std::string& v);
// Orders `a.values`: ascending when all are numeric, else as in `grid` (then as they came).
void SortAxis(KeyAxis& a, const std::vector<std::string>& grid);
// The first --grid order seen per key.
std::map<std::string, std::vector<std::string>> SweepGrids(const std::vector<RunInfo>& runs);
// Every swept key's values among the sweep runs, in axis order.
std::map<std::string, KeyAxis> SweepAxes(const std::vector<RunInfo>& runs);

// A run of a swept key's ablation and its point (swept key -> value text).
struct AblationMember {
  const RunInfo* run;
  std::map<std::string, std::string> point;
};

// The runs of `key`'s ablation: the sweep runs that swept it, and every run outside a sweep whose
// config matches one of them but for `key` and the seed, at its configured value of `key`.
std::vector<AblationMember> AblationMembers(const std::vector<RunInfo>& runs, const std::string& key);

}  // namespace harmodt::report
