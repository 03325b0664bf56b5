// The report: the exact t-SNE separates clusters and lowers its KL divergence; a report built from
// tiny runs holds the results table and every figure it references (files exist, are PNGs); sweep
// runs (sweep_point.json) get their own table rows and the Section 5.3 ablation figures.
#include "harmodt/report/report.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>

#include "harmodt/core/error.h"
#include "harmodt/data/synthetic.h"
#include "harmodt/eval/results.h"
#include "harmodt/report/plot.h"
#include "harmodt/report/tsne.h"
#include "harmodt/run/loader.h"
#include "harmodt/train/trainer.h"
#include "support/cli.h"
#include "support/temp_dir.h"
#include "support/tiny_run.h"

namespace harmodt::report {
namespace {

std::string TmpDir(const std::string& name) {
  return harmodt::testing::FreshTempDir("report_" + name, harmodt::testing::Create::kYes);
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
  run::RunConfig c = harmodt::testing::TinyRunConfig(method, 12);
  c.train.log_every = 3;
  c.masks.sparsity = sparsity;
  c.masks.interval = 4;
  c.masks.eta_max = 20;
  c.masks.harmony_every = 4;
  data::SyntheticConfig sc;
  sc.tasks = 4;
  sc.episodes = 8;
  sc.horizon = 16;
  const data::Dataset ds = data::MakeSyntheticDataset(sc);
  train::Trainer(c, ds).Run(dir, false);
  eval::EvalResult r;
  r.family = "mt-test";
  r.method = method;
  r.metric = "success";
  r.split = "train";
  r.step = 12;
  r.quality = "near-optimal";
  r.episodes_per_seed = 2;
  r.seeds = {0};
  for (int i = 0; i < 4; ++i) {
    eval::TaskResult t;
    t.name = ds.tasks[i].name;
    t.split = "train";
    t.metric = mean;
    t.per_seed = {mean};
    t.episodes = 2;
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
      run::Checkpoint h;
      const masks::TaskMasks m = run::LoadMasks(d, &h);
      r.masks.task_names = h.task_names;
      r.masks.entries = m.size();
      for (int i = 0; i < m.num_tasks(); ++i)
        r.masks.rows.emplace_back(m.row(i), m.row(i) + m.words_per_task());
    }
    runs.push_back(r);
  }
  EXPECT_EQ(runs[0].quality, "near-optimal");
  EXPECT_FALSE(runs[0].loss.empty());
  EXPECT_FALSE(runs[2].harmony.empty());
  const std::string out = TmpDir("out");
  ReportOptions o;
  o.out_dir = out;
  o.tsne_iterations = 300;
  const ReportSummary s = WriteReport(runs, o);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
  const std::string md = Slurp(out + "/report.md");
  EXPECT_NE(md.find("| method | mt-test / near-optimal |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **0.500 ± 0.100 (2 seeds)** |"), std::string::npos) << md;  // harmodt-f: 0.6 and 0.4
  EXPECT_NE(md.find("| prompt-dt | 0.300 (1 seed) |"), std::string::npos) << md;
  // The difference to Prompt-DT over (seed, task) pairs: harmodt-f is 0.6 and 0.4 on every task of
  // its two seed-0 runs against 0.3, so +0.2 with a bootstrap interval [0.1, 0.3] (resampling the two
  // runs' rows), resolved.
  EXPECT_NE(md.find("## Differences to Prompt-DT"), std::string::npos) << md;
  // No resample reaches 0, so p = 0; one comparison in the family: Holm leaves it as it is.
  EXPECT_NE(md.find("| harmodt-f | 0.500 ± 0.100 (2 seeds) | +0.200 | [+0.100, +0.300] | yes, better | "
                    "yes, better (p 0.000) | 2 seeds x 4 tasks |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("This section makes 1 comparisons to prompt-dt."), std::string::npos) << md;
  EXPECT_NE(md.find("## Per-task results"), std::string::npos) << md;
  ASSERT_FALSE(s.comparisons.empty());
  EXPECT_NE(s.comparisons[0].find("harmodt-f - prompt-dt = +0.200, 95% CI [+0.100, +0.300]"),
            std::string::npos)
      << s.comparisons[0];
  const auto cj = nlohmann::json::parse(Slurp(out + "/comparisons.json"));
  ASSERT_TRUE(cj.is_array());
  EXPECT_TRUE(cj[0]["resolved"].get<bool>());
  EXPECT_EQ(cj[0]["interval"], "two-way bootstrap over seeds and tasks");
  EXPECT_DOUBLE_EQ(cj[0]["p"].get<double>(), 0.0);
  EXPECT_EQ(cj[0]["holm_family"], 1);
  EXPECT_DOUBLE_EQ(cj[0]["holm_p"].get<double>(), 0.0);
  EXPECT_TRUE(cj[0]["holm_resolved"].get<bool>());
  EXPECT_LE(cj[0]["pair_bootstrap_ci_low"].get<double>(), 0.2);
  EXPECT_GE(cj[0]["pair_bootstrap_ci_high"].get<double>(), 0.2);
  const auto imgs = CheckImages(out);
  for (const char* f :
       {"loss_mt-test_near-optimal.png", "harmony_mt-test_near-optimal.png", "sparsity.png",
        "agreement_share_mt-test_near-optimal.png", "pairwise_overlap_mt-test_near-optimal.png",
        "overlap_report_f20.png", "tsne_report_f20.png", "tsne_report_f50.png"})
    EXPECT_TRUE(Has(imgs, f)) << f;
  EXPECT_EQ(imgs.size(), s.figures.size());
}

TEST(Report, MaskedMethodsAgainstMtdtAreTheirOwnFamily) {
  // MTDT is told the task id, as the masks are: the masked runs (harmodt-f at 0.6 and 0.4 on every
  // task, both seed 0) against MTDT at 0.35 differ by +0.25 and +0.05 per pair, so +0.150 with the
  // bootstrap interval [+0.050, +0.250] over the two runs' rows. Prompt-DT is not masked, so that
  // family has one comparison; MTDT joins the Prompt-DT family as a second one.
  std::vector<RunInfo> runs;
  for (const auto& d : R().dirs) runs.push_back(LoadRunInfo(d));
  runs.push_back(LoadRunInfo(TinyRun("mtdt", "mtdt", 0.0, 0.35)));
  ReportOptions o;
  o.out_dir = TmpDir("mtdt_family");
  o.tsne_iterations = 50;
  const ReportSummary s = WriteReport(runs, o);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
  const std::string md = Slurp(o.out_dir + "/report.md");
  const size_t at = md.find("## Masks beyond the task id (differences to MTDT)");
  ASSERT_NE(at, std::string::npos) << md;
  EXPECT_NE(md.find("| harmodt-f | 0.500 ± 0.100 (2 seeds) | +0.150 | [+0.050, +0.250] | yes, better | ", at),
            std::string::npos)
      << md.substr(at);
  const std::string section = md.substr(at, md.find("\n## ", at + 1) - at);
  EXPECT_EQ(section.find("| prompt-dt |"), std::string::npos) << section;
  EXPECT_NE(md.find("This section makes 1 comparisons to mtdt."), std::string::npos) << md;
  EXPECT_NE(md.find("This section makes 2 comparisons to prompt-dt."), std::string::npos) << md;
}

TEST(Report, MaskOverlapAgainstTaskDistanceForFamiliesWithGoals) {
  // A masked run relabelled as cheetah-vel with 4 constructed masks (mask_geometry_test.cc): windows
  // of 32 bits shifted 4 per task index, so r = -0.997, the exact Mantel p = 2 / 24, and the closest
  // and farthest pairs overlap 7/9 and 4/12. The synthetic runs (no goal geometry) get no such table.
  RunInfo r = LoadRunInfo(R().dirs[0]);
  ASSERT_TRUE(r.masked);
  r.suite = "cheetah-vel";
  r.masks = {};
  r.masks.entries = 64;
  for (int i : {0, 1, 3, 4}) {
    r.masks.task_names.push_back(fmt::format("vel-{:02d}", i));
    r.masks.rows.push_back({0xFFFFFFFFull << (4 * i)});
  }
  const std::string out = TmpDir("geometry");
  ReportOptions o;
  o.out_dir = out;
  o.tsne_iterations = 50;
  const ReportSummary s = WriteReport({r}, o);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
  const std::string md = Slurp(out + "/report.md");
  EXPECT_NE(md.find("**Mask overlap and task distance.**"), std::string::npos) << md;
  EXPECT_NE(md.find("| report_f20 | cheetah-vel / near-optimal | 4 | -0.997 | 0.0833 | 0.7778 | 0.3333 |"),
            std::string::npos)
      << md;
  EXPECT_TRUE(Has(CheckImages(out), "mask_geometry_cheetah-vel.png"));
  EXPECT_TRUE(Has(CheckImages(out), "overlap_report_f20.png"));  // one run of that name: the plain name

  // The same folder name on sub-optimal data (near/X and sub/X): figure names and captions say which.
  RunInfo sub = r;
  sub.quality = "sub-optimal";
  o.out_dir = TmpDir("geometry_two");
  WriteReport({r, sub}, o);
  const std::string md2 = Slurp(o.out_dir + "/report.md");
  const std::vector<std::string> imgs = CheckImages(o.out_dir);
  for (const std::string q : {"near-optimal", "sub-optimal"}) {
    const std::string base = "report_f20_cheetah-vel_" + q;
    EXPECT_TRUE(Has(imgs, "overlap_" + base + ".png")) << base;
    EXPECT_TRUE(Has(imgs, "tsne_" + base + ".png")) << base;
    EXPECT_NE(md2.find("task masks of report_f20 (cheetah-vel / " + q + ")."), std::string::npos) << md2;
  }
  r.suite = "mt-test";  // no such family, so no goal geometry
  o.out_dir = TmpDir("geometry_none");
  WriteReport({r}, o);
  EXPECT_EQ(Slurp(o.out_dir + "/report.md").find("Mask overlap and task distance"), std::string::npos);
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

// A hand-written run folder: `config` as config.json, metrics.jsonl, eval.json with suite mean `mean`
// (and, when `spread` > 0, two training tasks at mean -/+ spread) and, when `point` is an object,
// sweep_point.json with it and `grid`.
void WriteRun(const std::string& dir, const nlohmann::json& config, double mean, const nlohmann::json& point,
              const nlohmann::json& grid, double spread = 0) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/config.json") << config.dump();
  std::ofstream(dir + "/metrics.jsonl") << R"({"step": 1, "train/loss": 1.0})"
                                        << "\n"
                                        << R"({"step": 2, "train/loss": 0.5})"
                                        << "\n";
  std::ofstream(dir + "/eval.json") << nlohmann::json{
      {"family", "mt-test"},
      {"quality", "near-optimal"},
      {"step", 2},
      {"suite", {{"train", {{"mean", mean}}}}},
      {"tasks",
       spread > 0
           ? nlohmann::json{{{"name", "t0"}, {"split", "train"}, {"metric", mean - spread}},
                            {{"name", "t1"}, {"split", "train"}, {"metric", mean + spread}}}
           : nlohmann::json::array()}}.dump();
  if (point.is_object())
    std::ofstream(dir + "/sweep_point.json")
        << nlohmann::json{{"sweep", "sw"}, {"point", point}, {"grid", grid}}.dump();
}

void FakeRun(const std::string& dir, const std::string& method, int seed, double sparsity, double mean,
             const nlohmann::json& point = nullptr, const nlohmann::json& grid = nullptr) {
  WriteRun(dir,
           {{"method", method},
            {"dataset", "runs/mt-test-near.h5"},
            {"masks", {{"sparsity", sparsity}}},
            {"train", {{"seed", seed}}},
            {"model", {{"preset", "small"}}}},
           mean, point, grid);
}

// A run with a full masks config (as `harmodt train` writes it), in an eta_max sweep when `point` is set,
// with two training tasks at mean -/+ 0.1.
void ConfigRun(const std::string& dir, const std::string& method, int seed, const nlohmann::json& masks,
               double mean, const nlohmann::json& point = nullptr, const nlohmann::json& train_extra = {}) {
  nlohmann::json train = {{"seed", seed}, {"steps", 2}};
  for (auto it = train_extra.begin(); it != train_extra.end(); ++it) train[it.key()] = it.value();
  WriteRun(dir, {{"method", method}, {"dataset", "runs/mt-test-near.h5"}, {"masks", masks}, {"train", train}},
           mean, point, {{"masks.eta_max", {500, 100}}}, 0.1);
}

TEST(Report, RunsOutsideASweepJoinItsAblationAtTheirConfiguredValue) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string base = TmpDir("sweep_join");
  auto masks = [](double eta, const std::string& score) {
    return nlohmann::json{{"eta_max", eta}, {"score", score}, {"lambda", 10.0}, {"sparsity", 0.2}};
  };
  std::vector<std::string> dirs;
  // The sweep: masks.eta_max = 500 (2 seeds) and 100 (1 seed).
  for (int s : {0, 1}) {
    dirs.push_back(base + "/sw/harmodt-f/masks.eta_max=500/s" + std::to_string(s));
    ConfigRun(dirs.back(), "harmodt-f", s, masks(500, "paper"), s ? 0.8 : 0.6, {{"masks.eta_max", 500}});
  }
  dirs.push_back(base + "/sw/harmodt-f/masks.eta_max=100/s0");
  ConfigRun(dirs.back(), "harmodt-f", 0, masks(100, "paper"), 0.5, {{"masks.eta_max", 100}});
  // Study runs at eta_max 2500 (written as 2500.0): they join at "2500", also the one whose config has
  // a key the sweep's configs lack (a later version's).
  dirs.push_back(base + "/plain/harmodt-f-s0");
  ConfigRun(dirs.back(), "harmodt-f", 0, masks(2500, "paper"), 0.3);
  dirs.push_back(base + "/plain/harmodt-f-s1");
  ConfigRun(dirs.back(), "harmodt-f", 1, masks(2500, "paper"), 0.5, nullptr, {{"tasks_per_iter", 1}});
  // Runs that differ in something else stay out: another score form, another method, other steps.
  dirs.push_back(base + "/plain/harmodt-f-reference-s0");
  ConfigRun(dirs.back(), "harmodt-f", 0, masks(2500, "reference"), 0.9);
  dirs.push_back(base + "/plain/harmodt-r-s0");
  ConfigRun(dirs.back(), "harmodt-r", 0, masks(2500, "paper"), 0.9);
  dirs.push_back(base + "/plain/harmodt-f-long-s0");
  ConfigRun(dirs.back(), "harmodt-f", 0, masks(2500, "paper"), 0.9, nullptr, {{"steps", 4}});
  std::vector<RunInfo> runs;
  for (const auto& d : dirs) runs.push_back(LoadRunInfo(d));
  EXPECT_EQ(runs[3].settings.at("masks.eta_max"), "2500");
  EXPECT_EQ(runs[0].settings.at("masks.eta_max"), "500");
  EXPECT_EQ(runs[0].settings.at("method"), "harmodt-f");

  const std::string out = TmpDir("sweep_join_out");
  ReportOptions o;
  o.out_dir = out;
  WriteReport(runs, o);
  const std::string md = Slurp(out + "/report.md");
  EXPECT_NE(md.find("| line | masks.eta_max=100 | masks.eta_max=500 | masks.eta_max=2500 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| harmodt-f | 0.500 (1 seed) | 0.700 ± 0.100 (2 seeds) | 0.400 ± 0.100 (2 seeds) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find(": 5 runs."), std::string::npos) << md;
  EXPECT_TRUE(Has(CheckImages(out), "ablation_masks_eta_max.png"));
  // The tables keep the study runs in their own row: joining changes only the ablation figure.
  EXPECT_NE(md.find("| harmodt-f | 0.400 ± 0.100 (2 seeds) |"), std::string::npos) << md;
  // Along the line, each value against the joined runs' 2500 (not the axis's first value, 100), paired
  // by seed and task: 500 - 2500 is 0.6 - 0.3 (seed 0) and 0.8 - 0.5 (seed 1) on both tasks; 100 - 2500
  // is 0.5 - 0.3 on seed 0, the only seed both have: one training seed, so the interval has no seed
  // variation and the difference is shown but not judged, even though its interval excludes 0.
  EXPECT_NE(md.find("| harmodt-f | masks.eta_max=100 | masks.eta_max=2500 | 0.500 (1 seed) | +0.200 | "
                    "[+0.200, +0.200] | not judged (one seed) | no (p 0.000) | 1 seed x 2 tasks |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("1 rest on one training seed, so their intervals resample the tasks only, and they are "
                    "not judged."),
            std::string::npos)
      << md;
  EXPECT_NE(
      md.find("| harmodt-f | masks.eta_max=500 | masks.eta_max=2500 | 0.700 ± 0.100 (2 seeds) | +0.300 | "
              "[+0.300, +0.300] | yes, better | yes, better (p 0.000) | 2 seeds x 2 tasks |"),
      std::string::npos)
      << md;
  const nlohmann::json cmp = nlohmann::json::parse(Slurp(out + "/comparisons.json"));
  bool found = false;
  for (const auto& c : cmp)
    if (c["method"] == "harmodt-f masks.eta_max=500" && c["baseline"] == "harmodt-f masks.eta_max=2500")
      found = c["seeds"] == 2 && c["tasks"] == 2 && std::abs(c["difference"].get<double>() - 0.3) < 1e-12;
  EXPECT_TRUE(found) << cmp.dump(2);
  found = false;
  for (const auto& c : cmp)
    if (c["method"] == "harmodt-f masks.eta_max=100" && c["baseline"] == "harmodt-f masks.eta_max=2500") {
      found = true;
      EXPECT_FALSE(c["resolved"].get<bool>());  // its interval [0.2, 0.2] excludes 0, on one seed
      EXPECT_FALSE(c["holm_resolved"].get<bool>());
      EXPECT_EQ(c["interval"], "bootstrap over tasks (one training seed; not judged)");
    }
  EXPECT_TRUE(found) << cmp.dump(2);
}

// Along a sparsity axis that HarmoDT-R and HarmoDT-F both sweep, each HarmoDT-F value is compared
// with HarmoDT-R at the same value (not only with its default runs). Hand-computed: at S = 0.1,
// HarmoDT-F has 0.6 and 0.8 (seeds 0, 1) against HarmoDT-R's 0.5 and 0.5, on both tasks alike, so the
// pairs are +0.1 (seed 0) and +0.3 (seed 1): mean +0.2, and the seed resamples' means are 0.1, 0.2
// or 0.3, so the 95% percentile interval is [0.1, 0.3]. At S = 0.4 HarmoDT-R has no runs: no row.
TEST(Report, LearnedMasksAreComparedWithRandomOnesAtTheSameSparsity) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string base = TmpDir("against_random");
  const nlohmann::json grid = {{"masks.sparsity", {0.1, 0.2, 0.4}}};
  std::vector<std::string> dirs;
  auto run = [&](const std::string& method, double sparsity, int seed, double mean) {
    const std::string s = fmt::format("{}", sparsity);
    dirs.push_back(base + "/" + method + "/masks.sparsity=" + s + "/s" + std::to_string(seed));
    WriteRun(dirs.back(),
             {{"method", method},
              {"dataset", "runs/mt-test-near.h5"},
              {"masks", {{"sparsity", sparsity}, {"score", "paper"}}},
              {"train", {{"seed", seed}, {"steps", 2}}}},
             mean, {{"masks.sparsity", s}}, grid, 0.1);
  };
  run("harmodt-r", 0.1, 0, 0.5), run("harmodt-r", 0.1, 1, 0.5);
  run("harmodt-r", 0.2, 0, 0.4), run("harmodt-r", 0.2, 1, 0.6);
  run("harmodt-f", 0.1, 0, 0.6), run("harmodt-f", 0.1, 1, 0.8);
  run("harmodt-f", 0.2, 0, 0.4), run("harmodt-f", 0.2, 1, 0.6);
  run("harmodt-f", 0.4, 0, 0.3), run("harmodt-f", 0.4, 1, 0.3);
  std::vector<RunInfo> runs;
  for (const auto& d : dirs) runs.push_back(LoadRunInfo(d));
  const std::string out = TmpDir("against_random_out");
  ReportOptions o;
  o.out_dir = out;
  WriteReport(runs, o);
  const std::string md = Slurp(out + "/report.md");
  EXPECT_NE(md.find("learned masks against random ones at each value"), std::string::npos) << md;
  EXPECT_NE(
      md.find("| harmodt-f | masks.sparsity=0.1 | harmodt-r masks.sparsity=0.1 | 0.700 ± 0.100 (2 seeds) | "
              "+0.200 | [+0.100, +0.300] | yes, better |"),
      std::string::npos)
      << md;
  EXPECT_NE(
      md.find("| harmodt-f | masks.sparsity=0.2 | harmodt-r masks.sparsity=0.2 | 0.500 ± 0.100 (2 seeds) | "
              "+0.000 |"),
      std::string::npos)
      << md;
  EXPECT_EQ(md.find("| harmodt-f | masks.sparsity=0.4 | harmodt-r"), std::string::npos) << md;
  EXPECT_NE(md.find("This section makes 2 comparisons to HarmoDT-R at the same value."), std::string::npos)
      << md;
  const nlohmann::json cmp = nlohmann::json::parse(Slurp(out + "/comparisons.json"));
  bool found = false;
  for (const auto& c : cmp)
    if (c["method"] == "harmodt-f masks.sparsity=0.1" && c["baseline"] == "harmodt-r masks.sparsity=0.1")
      found = c["seeds"] == 2 && c["tasks"] == 2 && std::abs(c["difference"].get<double>() - 0.2) < 1e-12;
  EXPECT_TRUE(found) << cmp.dump(2);
}

// A study's run folders are all named s0, s1, ...: the report names them by as many of their last
// folders as tell them apart, and leaves unique names alone.
TEST(Report, RunsThatShareANameGetTheirLastFolders) {
  auto run = [](const std::string& dir) {
    RunInfo r;
    r.dir = dir;
    r.name = std::filesystem::path(dir).filename().string();
    return r;
  };
  std::vector<RunInfo> runs = {run("/w/runs/near/prompt-dt/s0"),       run("/w/runs/near/harmodt-r/s0/"),
                               run("results/x/runs/sub/prompt-dt/s0"), run("/w/runs/near/prompt-dt/s1"),
                               run("/w/runs/near/harmodt-r/s1"),       run("/w/mt10/harmodt-r-s0")};
  runs[1].name = "s0";
  UniqueRunNames(runs);
  EXPECT_EQ(runs[0].name, "near/prompt-dt/s0");
  EXPECT_EQ(runs[1].name, "near/harmodt-r/s0");
  EXPECT_EQ(runs[2].name, "sub/prompt-dt/s0");
  EXPECT_EQ(runs[3].name, "prompt-dt/s1");
  EXPECT_EQ(runs[4].name, "harmodt-r/s1");
  EXPECT_EQ(runs[5].name, "harmodt-r-s0");
  // The same name in another quality is told apart by the quality: left alone.
  std::vector<RunInfo> qualities = {run("/w/near/harmodt-r-s0"), run("/w/sub/harmodt-r-s0")};
  qualities[1].quality = "sub-optimal";
  UniqueRunNames(qualities);
  EXPECT_EQ(qualities[0].name, "harmodt-r-s0");
  EXPECT_EQ(qualities[1].name, "harmodt-r-s0");
  // One folder read twice: its paths cannot tell the two apart, so both keep the name.
  std::vector<RunInfo> twice = {run("/w/runs/f20"), run("/w/runs/f20")};
  UniqueRunNames(twice);
  EXPECT_EQ(twice[0].name, "f20");
  EXPECT_EQ(twice[1].name, "f20");
}

// The sparsity figure: one line per configuration of a masked method (runs that agree in all but S and
// the seed), so HarmoDT-F at lambda 1 and at lambda 10 are two lines told apart by their lambda, a
// configuration at one S alone draws no line, and Prompt-DT is the S = 0 reference.
TEST(Report, SparsityFigureKeepsConfigurationsApartWithPromptDtAsReference) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string base = TmpDir("sparsity_axis");
  auto masks = [](double sparsity, double lambda) {
    return nlohmann::json{{"sparsity", sparsity}, {"lambda", lambda}, {"score", "paper"}};
  };
  std::vector<std::string> dirs;
  auto run = [&](const std::string& name, const std::string& method, int seed, double sp, double lambda,
                 double mean) {
    dirs.push_back(base + "/" + name);
    ConfigRun(dirs.back(), method, seed, masks(sp, lambda), mean);
  };
  run("r-0.2-s0", "harmodt-r", 0, 0.2, 10, 0.5);
  run("r-0.2-s1", "harmodt-r", 1, 0.2, 10, 0.7);
  run("r-0.6-s0", "harmodt-r", 0, 0.6, 10, 0.4);
  run("f10-0.2", "harmodt-f", 0, 0.2, 10, 0.3);
  run("f10-0.6", "harmodt-f", 0, 0.6, 10, 0.2);
  run("f1-0.2", "harmodt-f", 0, 0.2, 1, 0.9);
  run("f1-0.6", "harmodt-f", 0, 0.6, 1, 0.8);
  run("f100-0.2", "harmodt-f", 0, 0.2, 100, 0.05);  // one level: no line
  run("p-s0", "prompt-dt", 0, 0.2, 10, 0.1);
  run("p-s1", "prompt-dt", 1, 0.2, 10, 0.3);
  std::vector<RunInfo> runs;
  for (const auto& d : dirs) runs.push_back(LoadRunInfo(d));
  const std::string out = TmpDir("sparsity_axis_out");
  ReportOptions o;
  o.out_dir = out;
  WriteReport(runs, o);
  const std::string md = Slurp(out + "/report.md");
  EXPECT_NE(md.find("| line | S = 0 | S = 0.2 | S = 0.6 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| harmodt-r | - | 0.600 ± 0.100 (2 seeds) | 0.400 (1 seed) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| harmodt-f (masks.lambda=1) | - | 0.900 (1 seed) | 0.800 (1 seed) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| harmodt-f (masks.lambda=10) | - | 0.300 (1 seed) | 0.200 (1 seed) |"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("masks.lambda=100"), std::string::npos) << md;
  EXPECT_NE(md.find("| prompt-dt | 0.200 ± 0.100 (2 seeds) | - | - |"), std::string::npos) << md;
  EXPECT_TRUE(Has(CheckImages(out), "sparsity.png"));
  // Prompt-DT is drawn as a flat line across the S range, at its mean.
  const std::string dat = Slurp(out + "/sparsity.dat");
  EXPECT_NE(dat.find("0.2 0.2 0 0 0\n0.6 0.2 0 0 0\n"), std::string::npos) << dat;
}

TEST(Report, SweepRunsGetTheirOwnRowsAndAblationFigures) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string base = TmpDir("sweep_runs");
  std::vector<std::string> dirs;
  // Two default-config runs: the plain harmodt-f cell.
  for (int s : {0, 1}) {
    dirs.push_back(base + "/plain-s" + std::to_string(s));
    FakeRun(dirs.back(), "harmodt-f", s, 0.2, s ? 0.7 : 0.5);
  }
  // Sweep A: masks.sparsity (2 values) x masks.lambda (1 value) x 2 methods x 2 seeds.
  const nlohmann::json grid_a = {{"masks.sparsity", {0.2, 0.5}}, {"masks.lambda", {1}}};
  for (const std::string m : {"harmodt-f", "harmodt-m"})
    for (double sp : {0.2, 0.5})
      for (int s : {0, 1}) {
        const double mean = m == "harmodt-f" ? (sp < 0.3 ? 0.3 : 0.6) + 0.2 * s : (sp < 0.3 ? 0.2 : 0.4);
        dirs.push_back(fmt::format("{}/a/{}/masks.sparsity={},masks.lambda=1/s{}", base, m, sp, s));
        FakeRun(dirs.back(), m, s, sp, mean, {{"masks.sparsity", sp}, {"masks.lambda", 1}}, grid_a);
      }
  // Sweep B: a non-numeric key, given "small,paper" but listed here in folder (alphabetical) order.
  for (const std::string p : {"paper", "small"}) {
    dirs.push_back(base + "/b/harmodt-f/model.preset=" + p + "/s0");
    FakeRun(dirs.back(), "harmodt-f", 0, 0.2, p == "small" ? 0.45 : 0.55, {{"model.preset", p}},
            {{"model.preset", {"small", "paper"}}});
  }
  std::vector<RunInfo> runs;
  for (const auto& d : dirs) runs.push_back(LoadRunInfo(d));
  EXPECT_TRUE(runs[0].sweep_point.empty());
  EXPECT_EQ(runs[2].sweep_point.at("masks.sparsity"), "0.2");
  EXPECT_EQ(runs[2].sweep_point.at("masks.lambda"), "1");
  EXPECT_EQ(runs[2].name, "harmodt-f/masks.sparsity=0.2,masks.lambda=1/s0");
  EXPECT_EQ(runs.back().sweep_grid.at("model.preset"), (std::vector<std::string>{"small", "paper"}));

  const ResultTable t = BuildTable(runs, "train");
  ASSERT_EQ(t.columns.size(), 1u);
  const std::vector<std::string> rows = {"harmodt-m [masks.lambda=1, masks.sparsity=0.2]",
                                         "harmodt-m [masks.lambda=1, masks.sparsity=0.5]",
                                         "harmodt-f",
                                         "harmodt-f [masks.lambda=1, masks.sparsity=0.2]",
                                         "harmodt-f [masks.lambda=1, masks.sparsity=0.5]",
                                         "harmodt-f [model.preset=small]",
                                         "harmodt-f [model.preset=paper]"};
  EXPECT_EQ(t.methods, rows);
  EXPECT_EQ(t.values[2][0], (std::vector<double>{0.5, 0.7}));  // only the default runs

  const std::string out = TmpDir("sweep_out");
  ReportOptions o;
  o.out_dir = out;
  const ReportSummary s = WriteReport(runs, o);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
  const std::string md = Slurp(out + "/report.md");
  EXPECT_NE(md.find("| harmodt-f | 0.600 ± 0.100 (2 seeds) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| harmodt-f [masks.lambda=1, masks.sparsity=0.2] | 0.400 ± 0.100 (2 seeds) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| harmodt-f [masks.lambda=1, masks.sparsity=0.5] | **0.700 ± 0.100 (2 seeds)** |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| harmodt-f [model.preset=small] | 0.450 (1 seed) |"), std::string::npos) << md;
  EXPECT_NE(md.find("## Ablations (Section 5.3)"), std::string::npos) << md;
  // Ablation tables: masks.lambda does not vary, so it is not in the line labels.
  EXPECT_NE(md.find("| harmodt-f | 0.400 ± 0.100 (2 seeds) | 0.700 ± 0.100 (2 seeds) |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| harmodt-m | 0.200 ± 0.000 (2 seeds) | 0.400 ± 0.000 (2 seeds) |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| line | model.preset=small | model.preset=paper |"), std::string::npos) << md;
  EXPECT_NE(md.find("| harmodt-f/masks.sparsity=0.5,masks.lambda=1/s1 |"), std::string::npos) << md;
  const auto imgs = CheckImages(out);
  for (const char* f : {"ablation_masks_sparsity.png", "ablation_model_preset.png", "sparsity.png"})
    EXPECT_TRUE(Has(imgs, f)) << f;
  EXPECT_FALSE(Has(imgs, "ablation_masks_lambda.png"));         // a single value
  EXPECT_FALSE(Has(imgs, "ablation_masks_sparsity_test.png"));  // no run has the test split
  EXPECT_NE(Slurp(out + "/ablation_model_preset.gp").find(R"(set xtics ("small" 0, "paper" 1))"),
            std::string::npos);
  // Without sweep runs there is no ablation section.
  const std::vector<RunInfo> plain(runs.begin(), runs.begin() + 2);
  const std::string out2 = TmpDir("sweep_out_plain");
  o.out_dir = out2;
  WriteReport(plain, o);
  EXPECT_EQ(Slurp(out2 + "/report.md").find("Ablations"), std::string::npos);
}

// A run evaluated before its training finished (the final checkpoint at step 2 of train.steps = 10)
// is left out of the tables and comparisons and named at the top; finished runs, runs without
// train.steps and evaluations of the best checkpoint are kept.
TEST(Report, LeavesOutEvaluationsOfUnfinishedTraining) {
  const std::string base = TmpDir("unfinished");
  auto set_steps = [](const std::string& dir, int64_t steps, const std::string& checkpoint) {
    nlohmann::json c = nlohmann::json::parse(Slurp(dir + "/config.json"));
    c["train"]["steps"] = steps;
    std::ofstream(dir + "/config.json") << c.dump();
    nlohmann::json e = nlohmann::json::parse(Slurp(dir + "/eval.json"));
    e["checkpoint"] = checkpoint;
    std::ofstream(dir + "/eval.json") << e.dump();
  };
  FakeRun(base + "/pdt-s0", "prompt-dt", 0, 0.2, 0.3);
  FakeRun(base + "/pdt-s1", "prompt-dt", 1, 0.2, 0.5);  // finished: steps 2 of 2
  set_steps(base + "/pdt-s1", 2, "final");
  FakeRun(base + "/mtbc-s0", "mtbc", 0, 0.2, 0.9);  // stopped at step 2 of 10, evaluated anyway
  set_steps(base + "/mtbc-s0", 10, "final");
  FakeRun(base + "/mtbc-s1", "mtbc", 1, 0.2, 0.45);  // the best checkpoint of a 10-step run
  set_steps(base + "/mtbc-s1", 10, "best");
  std::vector<RunInfo> runs;
  for (const char* d : {"pdt-s0", "pdt-s1", "mtbc-s0", "mtbc-s1"})
    runs.push_back(LoadRunInfo(base + "/" + d));
  EXPECT_FALSE(runs[0].EvalUnfinished());  // no train.steps in its config
  EXPECT_FALSE(runs[1].EvalUnfinished());
  EXPECT_TRUE(runs[2].EvalUnfinished());
  EXPECT_FALSE(runs[3].EvalUnfinished());
  ReportOptions o;
  o.out_dir = TmpDir("unfinished_out");
  const ReportSummary s = WriteReport(runs, o);
  const std::string md = Slurp(o.out_dir + "/report.md");
  EXPECT_NE(md.find("Left out: 1 run(s)"), std::string::npos) << md;
  EXPECT_NE(md.find(base + "/mtbc-s0 (step 2 of 10)"), std::string::npos) << md;
  EXPECT_NE(md.find("| mtbc | **0.450 (1 seed)** |"), std::string::npos) << md;  // not 0.675 over 2 runs
  EXPECT_NE(md.find("| prompt-dt | 0.400 ± 0.100 (2 seeds) |"), std::string::npos) << md;
  EXPECT_EQ(md.find("| mtbc-s0 |"), std::string::npos) << md;  // not in the run table either
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_NE(s.warnings[0].find("training unfinished"), std::string::npos) << s.warnings[0];
  // Only unfinished runs: an error that names one.
  EXPECT_THROW(WriteReport({runs[2]}, o), core::UsageError);
}

// An evaluation file of tasks t0, t1, ... of `split` with metrics `v`, each conditioned as
// `conditioning` says when it is given (eval.json's per-task "conditioning").
void WriteEval(const std::string& path, const std::string& split, const std::vector<double>& v,
               const std::string& conditioning = "") {
  nlohmann::json tasks = nlohmann::json::array();
  double sum = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    tasks.push_back({{"name", "t" + std::to_string(i)}, {"split", split}, {"metric", v[i]}});
    if (!conditioning.empty()) tasks.back()["conditioning"] = conditioning;
    sum += v[i];
  }
  std::ofstream(path) << nlohmann::json{{"family", "loco-test"},
                                        {"quality", "near-optimal"},
                                        {"checkpoint", "final"},
                                        {"step", 2},
                                        {"tasks", tasks},
                                        {"suite", {{split, {{"mean", sum / v.size()}}}}}}
                             .dump();
}

// --eval-file: the unseen-task evaluations (eval_test*.json beside a run's eval.json) compared with
// the paired bootstrap; the first name found in each folder is used.
TEST(Report, EvalFileReadsTheUnseenTaskEvaluations) {
  const std::string base = TmpDir("eval_file");
  const auto write_eval = [](const std::string& path, const std::string& split,
                             const std::vector<double>& v) { WriteEval(path, split, v); };
  for (const char* m : {"prompt-dt", "harmodt-f"}) FakeRun(base + "/" + m, m, 0, 0.2, 0.5);
  write_eval(base + "/prompt-dt/eval.json", "train", {-10, -20});
  write_eval(base + "/harmodt-f/eval.json", "train", {-12, -22});
  write_eval(base + "/prompt-dt/eval_test.json", "test", {-30, -50, -40});
  write_eval(base + "/harmodt-f/eval_test_f0.5.json", "test", {-20, -45, -40});  // +5, +5, 0
  write_eval(base + "/harmodt-f/eval_test.json", "test", {-90, -90, -90});       // not the first name
  const std::vector<std::string> files = {"eval_test_f0.5.json", "eval_test.json"};
  std::vector<RunInfo> runs = {LoadRunInfo(base + "/prompt-dt", files),
                               LoadRunInfo(base + "/harmodt-f", files)};
  EXPECT_EQ(runs[0].eval_file, "eval_test.json");
  EXPECT_EQ(runs[1].eval_file, "eval_test_f0.5.json");
  EXPECT_NEAR(runs[1].SuiteMean("test"), -35.0, 1e-12);
  EXPECT_TRUE(std::isnan(runs[1].SuiteMean("train")));
  EXPECT_EQ(LoadRunInfo(base + "/harmodt-f").eval_file, "eval.json");  // the default
  EXPECT_FALSE(LoadRunInfo(base + "/harmodt-f", {"nope.json"}).has_eval());
  ReportOptions o;
  o.out_dir = TmpDir("eval_file_out");
  const ReportSummary s = WriteReport(runs, o);
  const std::string md = Slurp(o.out_dir + "/report.md");
  EXPECT_NE(md.find("from each run's eval_test.json or eval_test_f0.5.json."), std::string::npos) << md;
  EXPECT_NE(md.find("**loco-test / near-optimal, test tasks, final checkpoint**"), std::string::npos) << md;
  // The difference over the three (seed 0, task) pairs: (+10 + 5 + 0) / 3 = +5.
  EXPECT_NE(md.find("| harmodt-f | -35.000 (1 seed) | +5.000 |"), std::string::npos) << md;
  ASSERT_FALSE(s.comparisons.empty());
  EXPECT_NE(s.comparisons[0].find("loco-test / near-optimal, test, final: harmodt-f - prompt-dt = +5.000"),
            std::string::npos)
      << s.comparisons[0];
}

// --eval-each and --baseline: one run's evaluations under two conditionings of the unseen tasks are
// rows of one report (HarmoDT-F's voted and prompt-chosen masks, MTDT's oracle and prompt-chosen ids),
// paired by seed and task against a chosen row; the figures of training draw each run once.
TEST(Report, EachEvaluationIsARowAndPairsWithAChosenBaseline) {
  ASSERT_FALSE(PngTerminal().empty()) << "gnuplot with a PNG terminal is needed";
  const std::string base = TmpDir("eval_each");
  const std::vector<std::string> files = {"eval_test_voted.json", "eval_test_prompt.json", "eval_test.json"};
  for (int seed : {0, 1}) {
    const std::string s = "/s" + std::to_string(seed);
    for (const char* m : {"harmodt-f", "mtdt", "prompt-dt"}) FakeRun(base + "/" + m + s, m, seed, 0.2, 0.5);
    // Prompt-chosen minus voted per task: seed 0 +2, 0, +1; seed 1 +3, +1, 0: mean 7/6.
    WriteEval(base + "/harmodt-f" + s + "/eval_test_voted.json", "test", {10, 20, 30}, "voted-mask");
    WriteEval(base + "/harmodt-f" + s + "/eval_test_prompt.json", "test",
              seed == 0 ? std::vector<double>{12, 20, 31} : std::vector<double>{13, 21, 30}, "prompt-mask");
    // The prompt-chosen id minus the oracle's: -4 on every pair.
    WriteEval(base + "/mtdt" + s + "/eval_test.json", "test", {20, 30, 40}, "dense");
    WriteEval(base + "/mtdt" + s + "/eval_test_prompt.json", "test", {16, 26, 36}, "prompt-id");
    WriteEval(base + "/prompt-dt" + s + "/eval_test.json", "test", {0, 0, 0}, "dense");
  }
  std::vector<RunInfo> runs;
  for (const char* m : {"harmodt-f", "mtdt", "prompt-dt"})
    for (const char* s : {"/s0", "/s1"})
      for (RunInfo& r : LoadRunEvaluations(base + "/" + m + s, files)) runs.push_back(std::move(r));
  ASSERT_EQ(runs.size(), 10u);
  EXPECT_EQ(runs[0].Label(), "harmodt-f");
  EXPECT_EQ(runs[0].eval_file, "eval_test_voted.json");
  EXPECT_FALSE(runs[0].repeat);
  EXPECT_EQ(runs[1].Label(), "harmodt-f [prompt-chosen mask]");
  EXPECT_TRUE(runs[1].repeat);
  EXPECT_EQ(runs[4].Label(), "mtdt [prompt-chosen id]");  // the file order decides which is first
  EXPECT_EQ(runs[5].Label(), "mtdt [oracle: nearest task by true goal]");
  EXPECT_EQ(runs[8].eval_file, "eval_test.json");
  EXPECT_FALSE(runs[8].repeat);
  // Two files that give one row would pair a run with itself.
  WriteEval(base + "/prompt-dt/s0/eval.json", "test", {1, 1, 1});
  try {
    LoadRunEvaluations(base + "/prompt-dt/s0", {"eval_test.json", "eval.json"});
    ADD_FAILURE() << "no error for two evaluations of one row";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--eval-each: '" + base +
                                         "/prompt-dt/s0/eval_test.json' and "
                                         "'eval.json' give the same row ('prompt-dt')"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(LoadRunEvaluations(base + "/prompt-dt/s0", {"nope.json"}).size(), 1u);

  ReportOptions o;
  o.out_dir = TmpDir("eval_each_out");
  o.baselines = {"harmodt-f", "mtdt [oracle: nearest task by true goal]"};
  const ReportSummary sum = WriteReport(runs, o);
  const std::string md = Slurp(o.out_dir + "/report.md");
  EXPECT_NE(md.find("10 evaluations of 6 runs."), std::string::npos) << md;
  EXPECT_NE(md.find("## Unseen tasks (test split)\n"), std::string::npos) << md;
  const size_t f = md.find("## Differences to harmodt-f\n");
  ASSERT_NE(f, std::string::npos) << md;
  EXPECT_NE(md.find("| harmodt-f [prompt-chosen mask] | 21.167 ± 0.167 (2 seeds) | +1.167 |", f),
            std::string::npos)
      << md.substr(f);
  const size_t g = md.find("## Differences to mtdt [oracle: nearest task by true goal]\n");
  ASSERT_NE(g, std::string::npos) << md;
  EXPECT_NE(md.find("| mtdt [prompt-chosen id] | 26.000 ± 0.000 (2 seeds) | -4.000 | [-4.000, -4.000] | yes, "
                    "worse |",
                    g),
            std::string::npos)
      << md.substr(g);
  EXPECT_NE(md.find("This section makes 4 comparisons to harmodt-f."), std::string::npos) << md;
  EXPECT_NE(md.find("This section makes 4 comparisons to mtdt [oracle: nearest task by true goal]."),
            std::string::npos)
      << md;
  const std::string line =
      "loco-test / near-optimal, test, final: harmodt-f [prompt-chosen mask] - harmodt-f = +1.167";
  EXPECT_TRUE(std::any_of(sum.comparisons.begin(), sum.comparisons.end(),
                          [&](const std::string& c) { return c.rfind(line, 0) == 0; }));
  // The runs table names each evaluation's file, and the folders are told apart.
  EXPECT_NE(md.find("| harmodt-f/s1 | eval_test_prompt.json | harmodt-f |"), std::string::npos) << md;
  // The loss curves: one line per run folder's method, not one per evaluation.
  const std::string gp = Slurp(o.out_dir + "/loss_loco-test_near-optimal.gp");
  EXPECT_NE(gp.find("\"harmodt-f (2 seeds)\""), std::string::npos) << gp;
  EXPECT_NE(gp.find("\"mtdt [prompt-chosen id] (2 seeds)\""), std::string::npos) << gp;
  EXPECT_EQ(gp.find("prompt-chosen mask"), std::string::npos) << gp;
  EXPECT_EQ(gp.find("oracle"), std::string::npos) << gp;

  // A baseline must be a row, and not Prompt-DT, whose family every row is in already.
  for (const std::string& b : {std::string("nope"), std::string("prompt-dt")}) {
    o.baselines = {b};
    try {
      WriteReport(runs, o);
      ADD_FAILURE() << "no error for --baseline " << b;
    } catch (const core::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("--baseline"), std::string::npos) << e.what();
      if (b == "nope") {
        EXPECT_NE(std::string(e.what()).find("'harmodt-f', 'harmodt-f [prompt-chosen mask]'"),
                  std::string::npos)
            << e.what();
      }
    }
  }

  // The command: --baseline before the folders takes one value; --eval-each excludes --eval-file.
  if (!std::getenv("HARMODT_BIN")) GTEST_SKIP() << "HARMODT_BIN not set (run through ctest)";
  std::string dirs;
  for (const char* m : {"harmodt-f", "mtdt", "prompt-dt"})
    for (const char* s : {"/s0", "/s1"}) dirs += " " + base + "/" + m + s;
  const std::string out = TmpDir("eval_each_cli");
  const testing::CliResult ok = testing::RunCli("report --baseline harmodt-f" + dirs +
                                                " --eval-each eval_test_voted.json,eval_test_prompt.json,"
                                                "eval_test.json --no-masks --out " +
                                                out);
  ASSERT_EQ(ok.code, 0) << ok.out;
  EXPECT_NE(ok.out.find("harmodt-f [prompt-chosen mask] - harmodt-f = +1.167"), std::string::npos) << ok.out;
  const testing::CliResult bad =
      testing::RunCli("report" + dirs + " --baseline nope --eval-each eval_test.json --out " + out);
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--baseline 'nope': no row has that label"), std::string::npos) << bad.out;
  const testing::CliResult first =
      testing::RunCli("report --eval-file eval_test.json" + dirs + " --out " + out);
  EXPECT_EQ(first.code, 0) << first.out;  // the folders after --eval-file are folders
  const testing::CliResult both =
      testing::RunCli("report" + dirs + " --eval-each eval_test.json --eval-file eval.json --out " + out);
  EXPECT_EQ(both.code, 2) << both.out;
}

// MTDT on unseen tasks is named an oracle when it was given the nearest training task by the goal,
// and not when its id was chosen from the prompt episode (eval.unseen_mask = prompt); a masked run
// with the prompt choice says so too. The train split and the voted mask add nothing.
TEST(Report, LabelsSayHowUnseenTasksWereConditioned) {
  auto run = [](const std::string& method, const std::string& split, const std::string& conditioning) {
    RunInfo r;
    r.method = method;
    r.eval = {{"split", split},
              {"tasks",
               nlohmann::json::array({{{"name", "t0"}, {"split", split}, {"conditioning", conditioning}}})}};
    return r;
  };
  EXPECT_EQ(run("mtdt", "test", "dense").Label(), "mtdt [oracle: nearest task by true goal]");
  EXPECT_TRUE(run("mtdt", "test", "dense").GoalOracle());
  EXPECT_EQ(run("mtdt", "test", "prompt-id").Label(), "mtdt [prompt-chosen id]");
  EXPECT_FALSE(run("mtdt", "test", "prompt-id").GoalOracle());
  EXPECT_EQ(run("mtdt", "train", "dense").Label(), "mtdt");
  EXPECT_EQ(run("mtbc", "test", "prompt-id").Label(), "mtbc [prompt-chosen id]");
  EXPECT_EQ(run("mtbc", "test", "dense").Label(), "mtbc [oracle: nearest task by true goal]");
  // cheetah-dir: the test split is the training tasks, each with its own id (task split "train").
  RunInfo own = run("mtdt", "test", "dense");
  own.eval["tasks"][0]["split"] = "train";
  EXPECT_FALSE(own.GoalOracle());
  EXPECT_EQ(own.Label(), "mtdt");
  EXPECT_EQ(run("harmodt-f", "test", "prompt-mask").Label(), "harmodt-f [prompt-chosen mask]");
  EXPECT_EQ(run("harmodt-f", "test", "voted-mask").Label(), "harmodt-f");
  EXPECT_EQ(run("prompt-dt", "test", "dense").Label(), "prompt-dt");
  RunInfo none;
  none.method = "mtdt";
  EXPECT_EQ(none.Label(), "mtdt");
}

// Evaluation::kLate: per task, the mean of the last 3 periodic evaluations; compared like the others.
TEST(Report, LastPeriodicEvaluationsAreAveragedPerTask) {
  const std::string base = TmpDir("late");
  auto history = [](const std::string& dir, const std::vector<std::pair<double, double>>& t0_t1) {
    std::ofstream out(dir + "/eval_history.jsonl");
    int step = 0;
    for (const auto& [a, b] : t0_t1)
      out << nlohmann::json{{"step", step += 10},
                            {"split", "train"},
                            {"mean", (a + b) / 2},
                            {"tasks", {{"t0", a}, {"t1", b}}}}
                 .dump()
          << "\n";
  };
  FakeRun(base + "/pdt", "prompt-dt", 0, 0.2, 0.5);
  FakeRun(base + "/f", "harmodt-f", 0, 0.2, 0.5);
  FakeRun(base + "/short", "harmodt-r", 0, 0.2, 0.5);
  history(base + "/pdt", {{0.9, 0.9}, {0.1, 0.2}, {0.4, 0.5}, {0.4, 0.2}});  // last 3: t0 0.3, t1 0.3
  history(base + "/f", {{0.0, 0.0}, {0.5, 0.6}, {0.6, 0.7}, {0.7, 0.5}});    // last 3: t0 0.6, t1 0.6
  history(base + "/short", {{1.0, 1.0}, {1.0, 1.0}});                        // fewer than 3
  std::vector<RunInfo> runs;
  for (const char* d : {"pdt", "f", "short"}) runs.push_back(LoadRunInfo(base + "/" + d));
  const auto late = runs[1].TaskValues(Evaluation::kLate, "train");
  ASSERT_EQ(late.size(), 2u);
  EXPECT_NEAR(late.at("t0"), 0.6, 1e-12);
  EXPECT_NEAR(late.at("t1"), 0.6, 1e-12);
  EXPECT_NEAR(runs[0].Mean(Evaluation::kLate, "train"), 0.3, 1e-12);
  EXPECT_TRUE(runs[2].TaskValues(Evaluation::kLate, "train").empty());
  EXPECT_TRUE(std::isnan(runs[2].Mean(Evaluation::kLate, "train")));
  EXPECT_TRUE(runs[1].TaskValues(Evaluation::kLate, "test").empty());
  EXPECT_EQ(EvaluationName(Evaluation::kLate), "last 3 periodic");
  const ResultTable t = BuildTable(runs, "train", Evaluation::kLate);
  ASSERT_EQ(t.methods.size(), 3u);  // prompt-dt, harmodt-r (no value), harmodt-f
  ReportOptions o;
  o.out_dir = TmpDir("late_out");
  const ReportSummary s = WriteReport(runs, o);
  const std::string md = Slurp(o.out_dir + "/report.md");
  EXPECT_NE(md.find("Mean of the last 3 periodic evaluations"), std::string::npos) << md;
  EXPECT_NE(md.find("| harmodt-f | **0.600 (1 seed)** |"), std::string::npos) << md;
  EXPECT_NE(md.find("**mt-test / near-optimal, train tasks, last 3 periodic evaluations (mean)**"),
            std::string::npos)
      << md;
  bool found = false;
  for (const auto& c : s.comparisons)
    found = found || c.find("train, last 3 periodic: harmodt-f - prompt-dt = +0.300") != std::string::npos;
  EXPECT_TRUE(found) << md;
}

// harmodt-s: the last mask update's per-task effective densities give the soft-mask table (min,
// median, max) with the support densities (min, max), and its soft_density curve a diagnostics
// figure; binary-mask runs add no row.
TEST(Report, SoftMaskRunsGetTheirEffectiveDensities) {
  const std::string base = TmpDir("soft");
  FakeRun(base + "/s", "harmodt-s", 0, 0.2, 0.5);
  FakeRun(base + "/r", "harmodt-r", 0, 0.2, 0.4);
  std::ofstream(base + "/s/metrics.jsonl", std::ios::app)
      << nlohmann::json{{"step", 1},
                        {"masks/harmony", 0.3},
                        {"masks/soft_density", 0.79},
                        {"masks/per_task",
                         {{"soft_density", {0.8, 0.7, 0.75}}, {"soft_share", {0.0, 0.1, 0.2}}}}}
             .dump()
      << "\n"
      << nlohmann::json{{"step", 2},
                        {"masks/harmony", 0.3},
                        {"masks/soft_density", 0.76},
                        {"masks/per_task",
                         {{"soft_density", {0.78, 0.7, 0.72}},
                          {"soft_share", {0.1, 0.1, 0.4}},
                          {"support_density", {0.8, 0.75, 0.79}}}}}
             .dump()
      << "\n";
  std::vector<RunInfo> runs = {LoadRunInfo(base + "/s"), LoadRunInfo(base + "/r")};
  ASSERT_EQ(runs[0].soft_density, (std::vector<double>{0.78, 0.7, 0.72}));  // the last update's
  EXPECT_TRUE(runs[1].soft_density.empty());
  ReportOptions o;
  o.out_dir = TmpDir("soft_out");
  WriteReport(runs, o);
  const std::string md = Slurp(o.out_dir + "/report.md");
  EXPECT_NE(md.find("## Soft masks (harmodt-s)"), std::string::npos) << md;
  EXPECT_NE(md.find("| s | 3 | 0.7000 | 0.7200 | 0.7800 | 0.7500 | 0.8000 | 0.2000 |"), std::string::npos)
      << md;
  EXPECT_EQ(md.find("| r | 3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("soft masks: effective density"), std::string::npos) << md;
}

}  // namespace
}  // namespace harmodt::report
