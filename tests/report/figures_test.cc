// The report's figures: at most 7 curves in colours that never repeat, the legend below a plot that
// keeps at least 2/3 of the width, the final evaluation marked, readable file names, one main figure
// per suite with the paper's table methods and one figure per ablation axis.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "harmodt/report/plot.h"
#include "harmodt/report/report.h"
#include "support/temp_dir.h"

namespace harmodt::report {
namespace {

std::string TmpDir(const std::string& name) {
  return harmodt::testing::FreshTempDir("figures_" + name, harmodt::testing::Create::kYes);
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The legend titles of a gnuplot script's plot line, in order.
std::vector<std::string> Titles(const std::string& script) {
  const std::string gp = script.substr(script.find("\nplot "));  // not the figure's own title
  std::vector<std::string> t;
  std::regex title(R"re(title "([^"]*)")re");
  for (std::sregex_iterator it(gp.begin(), gp.end(), title), end; it != end; ++it) t.push_back((*it)[1]);
  return t;
}

// The colours of the script's lines (not its bands or marks).
std::vector<std::string> LineColours(const std::string& gp) {
  std::vector<std::string> c;
  std::regex line(R"re(with (?:lines|yerrorlines) lw 2 lc rgb "(#[0-9A-Fa-f]{6})"(?! dt))re");
  for (std::sregex_iterator it(gp.begin(), gp.end(), line), end; it != end; ++it) c.push_back((*it)[1]);
  return c;
}

LinePlot Plot(int curves) {
  LinePlot p{"t", "x", "y"};
  for (int i = 0; i < curves; ++i)
    p.series.emplace_back("c" + std::to_string(i), Curve{{0, i}, {1, i + 1.0}});
  return p;
}

TEST(Figures, PaletteHasSevenDistinctColours) {
  ASSERT_EQ(Palette().size(), static_cast<size_t>(kMaxCurves));
  EXPECT_EQ(std::set<std::string>(Palette().begin(), Palette().end()).size(), Palette().size());
  EXPECT_GE(kPlotRight - kPlotLeft, 2.0 / 3.0);
}

TEST(Figures, LinePlotHasDistinctColoursLegendBelowAndMarksEntry) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string out = TmpDir("seven");
  LinePlot p = Plot(7);
  p.series[3].color = 0;  // a fixed colour: the automatic ones go around it
  Series mark{""};
  mark.points = {{1, 2}};
  mark.marks = true;
  mark.color = 0;
  p.series.push_back(mark);
  Series ref{"expected", Curve{{0, 0.5}, {1, 0.5}}};
  ref.reference = true;
  p.series.push_back(ref);
  p.marks_title = "final evaluation";
  std::string err;
  ASSERT_TRUE(PlotLines(p, out, "seven", &err)) << err;
  const std::string gp = Slurp(out + "/seven.gp");
  const auto colours = LineColours(gp);
  ASSERT_EQ(colours.size(), 7u) << gp;
  EXPECT_EQ(std::set<std::string>(colours.begin(), colours.end()).size(), 7u) << gp;
  EXPECT_EQ(colours[3], Palette()[0]);
  EXPECT_EQ(colours[0], Palette()[1]);  // the first colour not fixed elsewhere
  EXPECT_NE(gp.find("set key below"), std::string::npos) << gp;
  EXPECT_NE(gp.find("set lmargin at screen 0.09\nset rmargin at screen 0.97"), std::string::npos) << gp;
  EXPECT_NE(gp.find("with points pt 7 ps 1.5 lc rgb \"" + Palette()[0] + "\" notitle"), std::string::npos)
      << gp;
  EXPECT_NE(gp.find("title \"final evaluation\""), std::string::npos) << gp;
  EXPECT_NE(gp.find("lc rgb \"#777777\" dt 2 title \"expected\""), std::string::npos) << gp;
}

TEST(Figures, LinePlotRefusesEightCurvesAndRepeatedColours) {
  const std::string out = TmpDir("eight");
  std::string err;
  EXPECT_FALSE(PlotLines(Plot(8), out, "eight", &err));
  EXPECT_NE(err.find("8 curves; at most 7"), std::string::npos) << err;
  LinePlot twice = Plot(2);
  twice.series[0].color = twice.series[1].color = 4;
  EXPECT_FALSE(PlotLines(twice, out, "twice", &err));
  EXPECT_NE(err.find("two curves share the colour " + Palette()[4]), std::string::npos) << err;
}

TEST(Figures, SplitCurvesKeepsMarksWithTheirCurveAndReferencesInEveryPart) {
  LinePlot p = Plot(9);
  Series mark{""};
  mark.marks = true;
  p.series.insert(p.series.begin() + 7, mark);  // the mark of curve 6
  Series ref{"expected"};
  ref.reference = true;
  p.series.push_back(ref);
  const std::vector<LinePlot> parts = SplitCurves(p);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(CurveCount(parts[0]), 7);
  EXPECT_EQ(CurveCount(parts[1]), 2);
  ASSERT_EQ(parts[0].series.size(), 9u);  // 7 curves, curve 6's mark, the reference
  EXPECT_TRUE(parts[0].series[7].marks);
  EXPECT_TRUE(parts[0].series[8].reference);
  EXPECT_EQ(parts[1].series[0].title, "c7");
  EXPECT_TRUE(parts[1].series.back().reference);
  EXPECT_EQ(SplitCurves(Plot(7)).size(), 1u);
}

// A run folder with a config, a loss, a periodic evaluation and a final one (suite mean `mean`).
std::string RunFolder(const std::string& root, const std::string& name, const std::string& method, int seed,
                      double mean, const std::string& score = "paper",
                      const nlohmann::json& point = nullptr) {
  const std::string dir = root + "/" + name;
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/config.json") << nlohmann::json{
      {"method", method},
      {"dataset", "runs/mt-test-near.h5"},
      {"masks", {{"score", score}, {"eta_max", 2500}}},
      {"train",
       {{"seed", seed}, {"steps", 2}}}}.dump();
  std::ofstream(dir + "/metrics.jsonl") << R"({"step": 1, "train/loss": 1.0})"
                                        << "\n"
                                        << R"({"step": 2, "train/loss": 0.5})"
                                        << "\n";
  std::ofstream(dir + "/eval_history.jsonl")
      << nlohmann::json{{"step", 1}, {"split", "train"}, {"mean", mean / 2}} << "\n"
      << nlohmann::json{{"step", 2}, {"split", "train"}, {"mean", mean}} << "\n";
  std::ofstream(dir + "/eval.json") << nlohmann::json{
      {"family", "mt-test"},
      {"quality", "near-optimal"},
      {"step", 2},
      {"metric", "success"},
      {"suite", {{"train", {{"mean", mean}}}}},
      {"tasks", nlohmann::json::array()}}.dump();
  if (point.is_object())
    std::ofstream(dir + "/sweep_point.json")
        << nlohmann::json{{"sweep", "sw"}, {"point", point}, {"grid", {{"masks.eta_max", {500}}}}}.dump();
  return dir;
}

TEST(Figures, OneMainFigurePerSuiteAndOnePerAblationAxis) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string root = TmpDir("runs");
  std::vector<RunInfo> runs;
  const std::vector<std::string> methods = {"harmodt-f", "harmodt-m", "harmodt-r",
                                            "prompt-dt", "mtdt",      "mtbc"};
  for (size_t i = 0; i < methods.size(); ++i)
    runs.push_back(LoadRunInfo(RunFolder(root, methods[i], methods[i], 0, 0.1 * i)));
  for (const char* form : {"reference", "normalized"})
    runs.push_back(LoadRunInfo(RunFolder(root, std::string("f-") + form, "harmodt-f", 0, 0.5, form)));
  runs.push_back(LoadRunInfo(
      RunFolder(root, "sw/harmodt-f/p/s0", "harmodt-f", 0, 0.7, "paper", {{"masks.eta_max", 500}})));
  ReportOptions o;
  o.out_dir = TmpDir("out");
  const ReportSummary s = WriteReport(runs, o);
  for (const auto& w : s.warnings) ADD_FAILURE() << w;
  for (const auto& f : s.figures) EXPECT_EQ(f.find("__"), std::string::npos) << f;

  // The main figure: the six methods of the paper's table, in their fixed colours, each marked.
  const std::string main = Slurp(o.out_dir + "/eval_mt-test_near-optimal.gp");
  const std::vector<std::string> want = {"mtbc (1 seed)",
                                         "mtdt (1 seed)",
                                         "prompt-dt (1 seed)",
                                         "harmodt-r (1 seed)",
                                         "harmodt-m (1 seed)",
                                         "harmodt-f (1 seed)",
                                         "final evaluation (last checkpoint)"};
  EXPECT_EQ(Titles(main), want) << main;
  const auto colours = LineColours(main);
  EXPECT_EQ(colours, std::vector<std::string>(Palette().begin(), Palette().begin() + 6)) << main;
  EXPECT_EQ(std::regex_search(main, std::regex("with points pt 7")), true) << main;

  // The score-form axis: the paper form as reference, then the other forms; the same for eta_max.
  const std::string score = Slurp(o.out_dir + "/eval_mt-test_near-optimal_by_masks_score.gp");
  EXPECT_EQ(Titles(score), (std::vector<std::string>{
                               "harmodt-f [score=paper] (1 seed)", "harmodt-f [score=normalized] (1 seed)",
                               "harmodt-f [score=reference] (1 seed)", "final evaluation (last checkpoint)"}))
      << score;
  const std::string eta = Slurp(o.out_dir + "/eval_mt-test_near-optimal_by_masks_eta_max.gp");
  EXPECT_EQ(Titles(eta), (std::vector<std::string>{"harmodt-f [masks.eta_max=2500] (1 seed)",
                                                   "harmodt-f [masks.eta_max=500] (1 seed)",
                                                   "final evaluation (last checkpoint)"}))
      << eta;
  for (const std::string f :
       {"loss_mt-test_near-optimal.png", "loss_mt-test_near-optimal_by_masks_score.png"})
    EXPECT_NE(std::find(s.figures.begin(), s.figures.end(), f), s.figures.end()) << f;
}

// A sweep of a `normalized` line is read against the `normalized` run at the configured value, as the
// ablation tables read it, not against the method's paper form.
TEST(Figures, ASweptLineOfAScoreFormHasThatFormAsItsReference) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string root = TmpDir("form_sweep");
  std::vector<RunInfo> runs;
  runs.push_back(LoadRunInfo(RunFolder(root, "f", "harmodt-f", 0, 0.6)));
  runs.push_back(LoadRunInfo(RunFolder(root, "f-normalized", "harmodt-f", 0, 0.7, "normalized")));
  runs.push_back(LoadRunInfo(
      RunFolder(root, "sw/harmodt-f/n/s0", "harmodt-f", 0, 0.5, "normalized", {{"masks.eta_max", 500}})));
  ReportOptions o;
  o.out_dir = TmpDir("form_sweep_out");
  const ReportSummary s = WriteReport(runs, o);
  for (const auto& w : s.warnings) ADD_FAILURE() << w;
  const std::string eta = Slurp(o.out_dir + "/eval_mt-test_near-optimal_by_masks_eta_max.gp");
  EXPECT_EQ(Titles(eta),
            (std::vector<std::string>{"harmodt-f [score=normalized, masks.eta_max=2500] (1 seed)",
                                      "harmodt-f [score=normalized, masks.eta_max=500] (1 seed)",
                                      "final evaluation (last checkpoint)"}))
      << eta;
  // The score axis still has the paper form as its reference.
  const std::string score = Slurp(o.out_dir + "/eval_mt-test_near-optimal_by_masks_score.gp");
  EXPECT_EQ(Titles(score), (std::vector<std::string>{"harmodt-f [score=paper] (1 seed)",
                                                     "harmodt-f [score=normalized] (1 seed)",
                                                     "final evaluation (last checkpoint)"}))
      << score;
}

TEST(Figures, AnAxisWithMoreThanSevenLinesGetsOneFigurePerMethod) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string root = TmpDir("many");
  std::vector<RunInfo> runs;
  for (const char* m : {"harmodt-f", "harmodt-m"}) {
    runs.push_back(LoadRunInfo(RunFolder(root, m, m, 0, 0.5)));
    for (const char* form : {"reference", "normalized", "rank"})
      runs.push_back(LoadRunInfo(RunFolder(root, std::string(m) + "-" + form, m, 0, 0.4, form)));
  }
  ReportOptions o;
  o.out_dir = TmpDir("many_out");
  const ReportSummary s = WriteReport(runs, o);
  for (const auto& w : s.warnings) ADD_FAILURE() << w;
  for (const char* m : {"harmodt-f", "harmodt-m"}) {
    const std::string gp = Slurp(o.out_dir + "/eval_mt-test_near-optimal_by_masks_score_" + m + ".gp");
    ASSERT_EQ(Titles(gp).size(), 5u) << m << "\n" << gp;  // 4 forms and the marks entry
    EXPECT_EQ(Titles(gp)[0], std::string(m) + " [score=paper] (1 seed)") << gp;
  }
}

// The masked set is part of a run's mask form: HarmoDT-F with the same score on the block matrices
// only, and HarmoDT-R so, are rows of their own in the tables and lines of their own on the form
// figure, not seeds of the default-scope rows.
TEST(Figures, AMaskScopeOtherThanTheDefaultIsItsOwnRow) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string root = TmpDir("scope");
  auto with_scope = [](const std::string& dir) {
    nlohmann::json cfg = nlohmann::json::parse(Slurp(dir + "/config.json"));
    cfg["masks"]["scope"] = "block_weights";
    std::ofstream(dir + "/config.json") << cfg.dump();
    return dir;
  };
  std::vector<RunInfo> runs;
  runs.push_back(LoadRunInfo(RunFolder(root, "r", "harmodt-r", 0, 0.6)));
  runs.push_back(LoadRunInfo(with_scope(RunFolder(root, "r-bw", "harmodt-r", 0, 0.5))));
  runs.push_back(LoadRunInfo(RunFolder(root, "f", "harmodt-f", 0, 0.7, "normalized")));
  runs.push_back(LoadRunInfo(with_scope(RunFolder(root, "f-bw", "harmodt-f", 0, 0.4, "normalized"))));
  EXPECT_EQ(runs[0].Label(), "harmodt-r");
  EXPECT_EQ(runs[1].Label(), "harmodt-r [scope=block_weights]");
  EXPECT_EQ(runs[2].Label(), "harmodt-f [score=normalized]");
  EXPECT_EQ(runs[3].Label(), "harmodt-f [score=normalized, scope=block_weights]");
  ReportOptions o;
  o.out_dir = TmpDir("scope_out");
  const ReportSummary s = WriteReport(runs, o);
  for (const auto& w : s.warnings) ADD_FAILURE() << w;
  const std::string md = Slurp(o.out_dir + "/report.md");
  for (const char* row :
       {"| harmodt-r | 0.600 (1 seed) |", "| harmodt-r [scope=block_weights] | 0.500 (1 seed) |",
        "| harmodt-f [score=normalized] | **0.700 (1 seed)** |",
        "| harmodt-f [score=normalized, scope=block_weights] | 0.400 (1 seed) |"})
    EXPECT_NE(md.find(row), std::string::npos) << row << "\n" << md.substr(0, 1500);
  const std::string form = Slurp(o.out_dir + "/eval_mt-test_near-optimal_by_masks_score.gp");
  EXPECT_EQ(Titles(form), (std::vector<std::string>{
                              "harmodt-r [scope=blocks] (1 seed)", "harmodt-r [scope=block_weights] (1 seed)",
                              "harmodt-f [score=normalized, scope=block_weights] (1 seed)",
                              "harmodt-f [score=normalized] (1 seed)", "final evaluation (last checkpoint)"}))
      << form;
}

}  // namespace
}  // namespace harmodt::report
