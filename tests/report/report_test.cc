// The report: the exact t-SNE separates clusters and lowers its KL divergence; a report built from
// tiny runs holds the results table and every figure it references (files exist, are PNGs).
#include "harmodt/report/report.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "harmodt/data/synthetic.h"
#include "harmodt/eval/results.h"
#include "harmodt/report/plot.h"
#include "harmodt/report/tsne.h"
#include "harmodt/train/run_loader.h"
#include "harmodt/train/trainer.h"

namespace harmodt::report {
namespace {

std::string TmpDir(const std::string& name) {
  auto d = std::filesystem::path(::testing::TempDir()) / ("report_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Tsne, SeparatesTwoClustersAndLowersKl) {
  const int n = 12;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0, 0.1);
  std::vector<double> x(n * 5);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 5; ++d) x[i * 5 + d] = g(rng) + (i < n / 2 ? 0.0 : 3.0);
  std::vector<double> d2(n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double s = 0;
      for (int d = 0; d < 5; ++d) s += (x[i * 5 + d] - x[j * 5 + d]) * (x[i * 5 + d] - x[j * 5 + d]);
      d2[i * n + j] = s;
    }
  TsneConfig c;
  c.perplexity = 3;
  const std::vector<double> y = Tsne(d2, n, c);
  double intra = 0, inter = 1e300;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double d = std::hypot(y[2 * i] - y[2 * j], y[2 * i + 1] - y[2 * j + 1]);
      if ((i < n / 2) == (j < n / 2))
        intra = std::max(intra, d);
      else
        inter = std::min(inter, d);
    }
  EXPECT_LT(intra, inter);
  c.iterations = 1;
  EXPECT_LT(TsneKl(d2, n, y, 3), TsneKl(d2, n, Tsne(d2, n, c), 3));
  EXPECT_EQ(Tsne(d2, n), Tsne(d2, n));  // deterministic
}

// A tiny synthetic run plus an eval.json written by the eval library from a given suite mean
// (synthetic data has no environment, so the evaluation itself is not what is tested here).
std::string TinyRun(const std::string& name, const std::string& method, double sparsity, double mean) {
  const std::string dir = TmpDir(name);
  train::RunConfig c;
  c.method = method;
  c.model.ApplyPreset("tiny");
  c.model.context = 4, c.model.prompt_length = 2, c.model.max_ep_len = 64;
  c.train.steps = 12, c.train.batch_size = 4, c.train.warmup = 2, c.train.threads = 2;
  c.train.log_every = 3, c.train.checkpoint_every = 1000;
  c.masks.sparsity = sparsity, c.masks.interval = 4, c.masks.eta_max = 20, c.masks.harmony_every = 4;
  data::SyntheticConfig sc;
  sc.tasks = 4, sc.episodes = 8, sc.horizon = 16;
  const data::Dataset ds = data::MakeSyntheticDataset(sc);
  train::Trainer(c, ds).Run(dir, false);
  eval::EvalResult r;
  r.family = "mt-test", r.method = method, r.metric = "success", r.split = "train", r.step = 12;
  r.quality = "near-optimal", r.episodes_per_seed = 2, r.seeds = {0};
  for (int i = 0; i < 4; ++i) {
    eval::TaskResult t;
    t.name = ds.tasks[i].name, t.split = "train", t.metric = mean, t.per_seed = {mean}, t.episodes = 2;
    r.tasks.push_back(t);
  }
  std::ofstream(dir + "/eval.json") << eval::EvalJson(r, {}, dir).dump(2);
  return dir;
}

// Every image named in report.md exists as a PNG file in `out`; returns the names.
std::vector<std::string> CheckImages(const std::string& out) {
  const std::string md = Slurp(out + "/report.md"), html = Slurp(out + "/report.html");
  std::vector<std::string> names;
  std::regex img(R"(!\[[^\]]*\]\(([^)]+)\))");
  for (std::sregex_iterator it(md.begin(), md.end(), img), end; it != end; ++it) {
    const std::string f = (*it)[1];
    names.push_back(f);
    const std::string png = Slurp(out + "/" + f);
    EXPECT_GT(png.size(), 1000u) << f;
    EXPECT_EQ(png.substr(1, 3), "PNG") << f;
    EXPECT_NE(html.find("src=\"" + f + "\""), std::string::npos) << f;
  }
  return names;
}

struct Runs {
  std::vector<std::string> dirs = {TinyRun("f20", "harmodt-f", 0.2, 0.6),
                                   TinyRun("f50", "harmodt-f", 0.5, 0.4),
                                   TinyRun("pdt", "prompt-dt", 0.2, 0.3)};
};
Runs& R() {
  static Runs r;
  return r;
}

bool Has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(Report, LibraryWritesTableAndEveryFigure) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  std::vector<RunInfo> runs;
  for (const auto& d : R().dirs) {
    RunInfo r = LoadRunInfo(d);
    if (r.masked) {
      const train::LoadedRun lr = train::LoadRun(d);
      r.masks.task_names = lr.task_names, r.masks.entries = lr.masks.size();
      for (int i = 0; i < lr.masks.num_tasks(); ++i)
        r.masks.rows.emplace_back(lr.masks.row(i), lr.masks.row(i) + lr.masks.words_per_task());
    }
    runs.push_back(r);
  }
  EXPECT_EQ(runs[0].quality, "near-optimal");
  EXPECT_FALSE(runs[0].loss.empty());
  EXPECT_FALSE(runs[2].harmony.empty());
  const std::string out = TmpDir("out");
  ReportOptions o;
  o.out_dir = out, o.tsne_iterations = 300;
  const ReportSummary s = WriteReport(runs, o);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
  const std::string md = Slurp(out + "/report.md");
  EXPECT_NE(md.find("| method | mt-test / near-optimal |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **0.500 ± 0.100 (2 seeds)** |"), std::string::npos) << md;  // harmodt-f: 0.6 and 0.4
  EXPECT_NE(md.find("| prompt-dt | 0.300 (1 seed) |"), std::string::npos) << md;
  const auto imgs = CheckImages(out);
  for (const char* f : {"loss.png", "harmony.png", "sparsity.png", "overlap_report_f20.png",
                        "tsne_report_f20.png", "tsne_report_f50.png"})
    EXPECT_TRUE(Has(imgs, f)) << f;
  EXPECT_EQ(imgs.size(), s.figures.size());
}

TEST(Report, CommandWritesReport) {
  const char* bin = std::getenv("HARMODT_BIN");
  if (!bin) GTEST_SKIP() << "HARMODT_BIN not set (run through ctest)";
  const std::string out = TmpDir("cli");
  std::string cmd = std::string(bin) + " report";
  for (const auto& d : R().dirs) cmd += " " + d;
  cmd += " --out " + out + " --tsne-iterations 200 > " + out + "/log.txt 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << Slurp(out + "/log.txt");
  const auto imgs = CheckImages(out);
  EXPECT_TRUE(Has(imgs, "tsne_report_f20.png"));
  EXPECT_TRUE(Has(imgs, "overlap_report_f50.png"));
  const std::string bad = std::string(bin) + " report /nonexistent --out " + out + " > /dev/null 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
}

}  // namespace
}  // namespace harmodt::report
