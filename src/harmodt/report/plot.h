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

struct Series {
  explicit Series(std::string t, Curve p = {}) : title(std::move(t)), points(std::move(p)) {}
  std::string title;
  Curve points;
  std::vector<double> err;  // optional error bars (same length as points)
  // Optional band drawn under the line (same length as points): e.g. min-max over seeds.
  std::vector<double> lo, hi;
  bool marks = false;  // draw as marks (e.g. the final evaluation) instead of a line
  int color = 0;       // gnuplot line type / colour index; 0 = the series' position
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
  double margin = 0;  // empty space around the data on autoscaled axes, as a share of the graph
};

// Writes OUT_DIR/NAME.png (and NAME.dat / NAME.gp); false (and a reason in *err) when gnuplot fails.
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
