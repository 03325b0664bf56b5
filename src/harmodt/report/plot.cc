// gnuplot figures (see plot.h).
#include "harmodt/report/plot.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace harmodt::report {
namespace {

std::string Quote(const std::string& s) {  // a gnuplot double-quoted string
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

std::string Label(std::string s) {  // a data-file string column: no quotes inside
  for (char& c : s)
    if (c == '"') c = '\'';
  return s;
}

bool RunGnuplot(const std::string& script_path, std::string* err) {
  const std::string cmd = "gnuplot " + script_path + " 2>" + script_path + ".log";
  if (std::system(cmd.c_str()) == 0) return true;
  std::ifstream in(script_path + ".log");
  std::stringstream ss;
  ss << in.rdbuf();
  if (err) *err = "gnuplot failed on " + script_path + ": " + ss.str();
  return false;
}

bool Finish(const std::string& script, const std::string& out_dir, const std::string& name,
            std::string* err) {
  if (PngTerminal().empty()) {
    if (err) *err = "gnuplot is not installed (apt-get install gnuplot-nox)";
    return false;
  }
  const std::string gp = out_dir + "/" + name + ".gp";
  std::ofstream(gp) << "set terminal " << PngTerminal() << "\nset output "
                    << Quote(out_dir + "/" + name + ".png") << "\n"
                    << script;
  return RunGnuplot(gp, err);
}

}  // namespace

const std::string& PngTerminal() {
  static const std::string term = [] {
    for (const char* t : {"pngcairo noenhanced size 900,600 font 'Sans,10'", "png noenhanced size 900,600"}) {
      const std::string cmd = std::string("gnuplot -e \"set terminal ") + t + "\" >/dev/null 2>&1";
      if (std::system(cmd.c_str()) == 0) return std::string(t);
    }
    return std::string();
  }();
  return term;
}

const std::vector<std::string>& Palette() {
  static const std::vector<std::string> okabe_ito = {"#E69F00", "#56B4E9", "#009E73", "#0072B2",
                                                     "#D55E00", "#CC79A7", "#000000"};
  return okabe_ito;
}

int CurveCount(const LinePlot& p) {
  int n = 0;
  for (const Series& se : p.series) n += !se.marks && !se.reference;
  return n;
}

std::vector<LinePlot> SplitCurves(const LinePlot& p) {
  if (CurveCount(p) <= kMaxCurves) return {p};
  std::vector<LinePlot> parts;
  LinePlot blank = p;
  blank.series.clear();
  for (const Series& se : p.series) {
    if (se.reference) continue;
    if (!se.marks && (parts.empty() || CurveCount(parts.back()) == kMaxCurves)) parts.push_back(blank);
    if (parts.empty()) parts.push_back(blank);  // marks before any curve
    parts.back().series.push_back(se);
  }
  for (LinePlot& part : parts)
    for (const Series& se : p.series)
      if (se.reference) part.series.push_back(se);
  return parts;
}

namespace {

// Each curve's palette index: its own colour when set, else the first one no other curve has. The
// marks take their colour as set (they mark a curve's points); -1 when no colour is left.
std::vector<int> CurveColours(const LinePlot& p) {
  std::vector<int> c(p.series.size(), -1);
  std::vector<bool> taken(Palette().size(), false);
  for (size_t i = 0; i < p.series.size(); ++i)
    if (p.series[i].color >= 0 && p.series[i].color < static_cast<int>(Palette().size())) {
      c[i] = p.series[i].color;
      if (!p.series[i].marks && !p.series[i].reference) taken[c[i]] = true;
    }
  for (size_t i = 0; i < p.series.size(); ++i) {
    if (c[i] >= 0 || p.series[i].reference || p.series[i].marks) continue;
    for (size_t k = 0; k < taken.size(); ++k)
      if (!taken[k]) {
        c[i] = static_cast<int>(k), taken[k] = true;
        break;
      }
  }
  return c;
}

// "" when every curve has a colour of its own, else why the figure is refused.
std::string ColourProblem(const LinePlot& p, const std::vector<int>& colours) {
  if (CurveCount(p) > kMaxCurves)
    return "'" + p.title + "' has " + std::to_string(CurveCount(p)) + " curves; at most " +
           std::to_string(kMaxCurves) + " fit one figure";
  std::vector<int> seen;
  for (size_t i = 0; i < p.series.size(); ++i) {
    if (p.series[i].marks || p.series[i].reference) continue;
    if (std::find(seen.begin(), seen.end(), colours[i]) != seen.end())
      return "'" + p.title + "': two curves share the colour " + Palette()[colours[i]];
    seen.push_back(colours[i]);
  }
  return "";
}

std::string LineStyle(const Series& se, int colour) {
  const std::string c = se.reference ? "#777777" : Palette()[std::max(0, colour)];
  return " lw 2 lc rgb " + Quote(c) + (se.reference ? " dt 2" : "");
}

// The axes, the legend below the plot and the fixed plot area (kPlotLeft..kPlotRight).
std::string Frame(const LinePlot& p) {
  std::ostringstream s;
  s << "set title " << Quote(p.title) << "\nset xlabel " << Quote(p.xlabel) << "\nset ylabel "
    << Quote(p.ylabel)
    << "\nset key below center horizontal Left reverse samplen 2 width 1\nset lmargin at screen " << kPlotLeft
    << "\nset rmargin at screen " << kPlotRight << "\nset grid\n";
  if (p.logy) s << "set logscale y\n";
  if (p.logx) s << "set logscale x\n";
  if (!p.xtic_labels.empty()) {
    s << "set xtics (";
    for (size_t i = 0; i < p.xtic_labels.size(); ++i)
      s << (i ? ", " : "") << Quote(p.xtic_labels[i]) << " " << i;
    s << ")\nset xrange [-0.5:" << p.xtic_labels.size() - 0.5 << "]\n";
  }
  if (p.margin > 0)  // widens autoscaled axes only
    s << "set offsets graph " << p.margin << ", graph " << p.margin << ", graph " << p.margin << ", graph "
      << p.margin << "\n";
  else if (std::any_of(p.series.begin(), p.series.end(), [](const Series& se) { return se.marks; }))
    s << "set autoscale xfixmax\nset offsets graph 0, graph 0.03, graph 0, graph 0\n";  // marks stay inside
  return s.str();
}

}  // namespace

bool PlotLines(const LinePlot& p, const std::string& out_dir, const std::string& name, std::string* err) {
  const std::vector<int> colours = CurveColours(p);
  if (const std::string why = ColourProblem(p, colours); !why.empty()) {
    if (err) *err = why;
    return false;
  }
  const std::string dat = out_dir + "/" + name + ".dat";
  std::ofstream d(dat);
  std::ostringstream s;
  s << Frame(p) << "plot ";
  bool first = true, marks = false;
  for (size_t i = 0; i < p.series.size(); ++i) {
    const Series& se = p.series[i];
    const bool bars = se.err.size() == se.points.size() && !se.err.empty();
    const bool band = se.lo.size() == se.points.size() && se.hi.size() == se.points.size() && !se.lo.empty();
    for (size_t k = 0; k < se.points.size(); ++k)
      d << se.points[k].first << " " << se.points[k].second << " " << (bars ? se.err[k] : 0.0) << " "
        << (band ? se.lo[k] : 0.0) << " " << (band ? se.hi[k] : 0.0) << "\n";
    d << "\n\n";
    const std::string colour = Quote(se.reference ? "#777777" : Palette()[std::max(0, colours[i])]);
    if (band) {
      s << (first ? "" : ", ") << Quote(dat) << " index " << i
        << " using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb " << colour
        << " notitle";
      first = false;
    }
    marks = marks || se.marks;
    s << (first ? "" : ", ") << Quote(dat) << " index " << i
      << (bars                          ? " using 1:2:3 with yerrorlines" + LineStyle(se, colours[i])
          : (p.points_only || se.marks) ? " using 1:2 with points pt 7 ps 1.5 lc rgb " + colour
                                        : " using 1:2 with lines" + LineStyle(se, colours[i]))
      << (se.title.empty() ? std::string(" notitle") : " title " + Quote(se.title));
    first = false;
  }
  if (marks && !p.marks_title.empty())  // one legend entry for every curve's marks
    s << ", NaN with points pt 7 ps 1.5 lc rgb \"#555555\" title " << Quote(p.marks_title);
  if (p.series.empty()) s << "NaN notitle";
  s << "\n";
  d.close();  // gnuplot reads the data file
  return Finish(s.str(), out_dir, name, err);
}

bool PlotHeatmap(const std::string& title, const std::vector<std::string>& labels,
                 const std::vector<double>& m, const std::string& out_dir, const std::string& name,
                 std::string* err) {
  const int n = static_cast<int>(labels.size());
  std::ofstream d(out_dir + "/" + name + ".dat");
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      d << j << " " << i << " " << m[size_t(i) * n + j] << (j + 1 == n ? "\n\n" : "\n");
  std::ostringstream s, tics;
  for (int i = 0; i < n; ++i) tics << (i ? ", " : "") << Quote(labels[i]) << " " << i;
  s << "set title " << Quote(title) << "\nset xtics (" << tics.str() << ") rotate by 60 right\nset ytics ("
    << tics.str() << ")\nset xrange [-0.5:" << n - 0.5 << "]\nset yrange [-0.5:" << n - 0.5
    << "] reverse\nset palette rgb 33,13,10\nset cblabel \"Jaccard overlap\"\nset view map\n"
    << "plot " << Quote(out_dir + "/" + name + ".dat") << " using 1:2:3 with image notitle";
  if (n <= 16) s << ", '' using 1:2:(sprintf('%.2f', $3)) with labels notitle";
  s << "\n";
  d.close();  // gnuplot reads the data file
  return Finish(s.str(), out_dir, name, err);
}

bool PlotScatter(const std::string& title, const std::vector<std::string>& labels,
                 const std::vector<double>& xy, const std::string& out_dir, const std::string& name,
                 std::string* err) {
  std::ofstream d(out_dir + "/" + name + ".dat");
  for (size_t i = 0; i < labels.size(); ++i)
    d << xy[2 * i] << " " << xy[2 * i + 1] << " \"" << Label(labels[i]) << "\"\n";
  std::ostringstream s;
  s << "set title " << Quote(title)
    << "\nset xlabel \"t-SNE 1\"\nset ylabel \"t-SNE 2\"\nset offsets graph 0.15, graph 0.15, graph 0.1, "
       "graph 0.1\n"
    << "plot " << Quote(out_dir + "/" + name + ".dat")
    << " using 1:2 with points pt 7 ps 1.5 notitle, '' using 1:2:3 with labels offset 0,1 notitle\n";
  d.close();
  return Finish(s.str(), out_dir, name, err);
}

}  // namespace harmodt::report
