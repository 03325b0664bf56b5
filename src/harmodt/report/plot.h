// Figures as PNG through gnuplot (Debian gnuplot-nox, pngcairo terminal, falling back to png):
// each figure writes its data file and script beside the PNG, then runs gnuplot on the script.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "harmodt/report/runs.h"

namespace harmodt::report {

// The terminal line that works here ("pngcairo ..." or "png ..."), or "" when gnuplot is missing.
const std::string& PngTerminal();

// The Okabe-Ito palette without its yellow (too faint on white): 7 colours that readers with a
// colour-vision deficiency tell apart. A line plot draws at most this many coloured curves, so no
// colour repeats within a figure.
const std::vector<std::string>& Palette();
constexpr int kMaxCurves = 7;
// The plot area's left and right edges as shares of the figure's width; the legend sits below the
// plot, so the plot keeps kPlotRight - kPlotLeft (>= 2/3) of the width.
constexpr double kPlotLeft = 0.09, kPlotRight = 0.97;

struct Series {
  explicit Series(std::string t, Curve p = {}) : title(std::move(t)), points(std::move(p)) {}
  std::string title;
  Curve points;
  std::vector<double> err;  // optional error bars (same length as points)
  // Optional band drawn under the line (same length as points): e.g. min-max over seeds.
  std::vector<double> lo, hi;
  bool marks = false;      // draw as marks (e.g. the final evaluation) instead of a line
  bool reference = false;  // a grey dashed line (e.g. an expected value); not counted as a curve
  int color = -1;          // index into Palette(); -1 = the next colour not taken
};

struct LinePlot {
  LinePlot(std::string t, std::string x, std::string y)
      : title(std::move(t)), xlabel(std::move(x)), ylabel(std::move(y)) {}
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  bool points_only = false;
  bool logy = false;
  bool logx = false;
  std::vector<std::string> xtic_labels;  // categorical x axis: label i at x = i
  double margin = 0;        // empty space around the data on autoscaled axes, as a share of the graph
  std::string marks_title;  // legend entry for the marks series (e.g. "final evaluation"); "" = none
};

// The coloured curves of `p`: the series that are neither marks nor reference lines.
int CurveCount(const LinePlot& p);
// `p` as one plot, or cut into consecutive parts of at most kMaxCurves curves each (a curve's marks
// stay with it; the reference lines are in every part).
std::vector<LinePlot> SplitCurves(const LinePlot& p);

// Writes OUT_DIR/NAME.png (and NAME.dat / NAME.gp); false (and a reason in *err) when gnuplot fails
// or when `p` has more than kMaxCurves curves or two curves of one colour (a figure nobody can read).
bool PlotLines(const LinePlot& p, const std::string& out_dir, const std::string& name, std::string* err);
// Heatmap of a [n, n] matrix with row/column labels.
bool PlotHeatmap(const std::string& title, const std::vector<std::string>& labels,
                 const std::vector<double>& m, const std::string& out_dir, const std::string& name,
                 std::string* err);
// Labelled scatter of [n, 2] points.
bool PlotScatter(const std::string& title, const std::vector<std::string>& labels,
                 const std::vector<double>& xy, const std::string& out_dir, const std::string& name,
                 std::string* err);

}  // namespace harmodt::report
