// gnuplot figures (see plot.h).
#include "harmodt/report/plot.h"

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
    for (const char* t : {"pngcairo noenhanced size 800,520 font 'Sans,10'", "png noenhanced size 800,520"}) {
      const std::string cmd = std::string("gnuplot -e \"set terminal ") + t + "\" >/dev/null 2>&1";
      if (std::system(cmd.c_str()) == 0) return std::string(t);
    }
    return std::string();
  }();
  return term;
}

bool PlotLines(const LinePlot& p, const std::string& out_dir, const std::string& name, std::string* err) {
  const std::string dat = out_dir + "/" + name + ".dat";
  std::ofstream d(dat);
  std::ostringstream s;
  s << "set title " << Quote(p.title) << "\nset xlabel " << Quote(p.xlabel) << "\nset ylabel "
    << Quote(p.ylabel) << "\nset key outside right\nset grid\n";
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
  s << "plot ";
  bool first = true;
  for (size_t i = 0; i < p.series.size(); ++i) {
    const Series& se = p.series[i];
    const bool bars = se.err.size() == se.points.size() && !se.err.empty();
    const bool band = se.lo.size() == se.points.size() && se.hi.size() == se.points.size() && !se.lo.empty();
    for (size_t k = 0; k < se.points.size(); ++k)
      d << se.points[k].first << " " << se.points[k].second << " " << (bars ? se.err[k] : 0.0) << " "
        << (band ? se.lo[k] : 0.0) << " " << (band ? se.hi[k] : 0.0) << "\n";
    d << "\n\n";
    const int lt = se.color > 0 ? se.color : static_cast<int>(i) + 1;
    if (band) {
      s << (first ? "" : ", ") << Quote(dat) << " index " << i
        << " using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt " << lt << " notitle";
      first = false;
    }
    s << (first ? "" : ", ") << Quote(dat) << " index " << i
      << (bars                          ? " using 1:2:3 with yerrorlines"
          : (p.points_only || se.marks) ? " using 1:2 with points pt 7 ps 1.4"
                                        : " using 1:2 with lines lw 2")
      << " lt " << lt << (se.title.empty() ? std::string(" notitle") : " title " + Quote(se.title));
    first = false;
  }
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
