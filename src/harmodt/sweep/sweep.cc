// A sweep (paper Section 5.3 ablations): every point of the Cartesian product of the grid lists x
// methods x seeds runs as DIR/<method>/<k=v,...>/s<seed> through the harmodt binary's `train` (which
// resumes from the run's checkpoint) and then `eval`, `jobs` points at once. Finished points
// (eval.json) are skipped; DIR/sweep.json lists every point and its status and each run holds
// sweep_point.json, which the report reads for its ablation figures.
#include "harmodt/sweep/sweep.h"

#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/process.h"
#include "harmodt/core/progress.h"
#include "harmodt/core/text.h"
#include "harmodt/run/config.h"

namespace harmodt::sweep {
namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

struct GridKey {
  std::string key;
  std::vector<std::string> values;
};

using Combo = std::vector<std::pair<std::string, std::string>>;  // one grid point: (key, value)

struct Point {
  std::string method;
  int64_t seed = 0;
  Combo values;  // in --grid order
  std::string dir;
  std::string status = "pending";  // pending | running | done | failed | interrupted
  double mean = std::nan("");      // suite mean from eval.json once done
  std::string Log() const { return dir + ".log"; }
};

// A folder-name-safe version of `s`: characters other than [A-Za-z0-9._=,+-] become '_'.
std::string Sanitise(const std::string& s) {
  std::string o = s;
  for (char& c : o)
    if (!std::isalnum(static_cast<unsigned char>(c)) && !std::strchr("._=,+-", c)) c = '_';
  return o;
}

// A grid value as JSON: an integer or a number when it parses as one in full, else a string.
ojson ValueJson(const std::string& v) {
  if (v.empty()) return v;
  char* end = nullptr;
  errno = 0;
  const long long i = std::strtoll(v.c_str(), &end, 10);
  if (*end == '\0' && errno == 0) return static_cast<int64_t>(i);
  const double d = std::strtod(v.c_str(), &end);
  if (*end == '\0' && std::isfinite(d)) return d;
  return v;
}

// Parses the --grid flags; UsageError naming the flag on bad syntax or repeated keys and values.
std::vector<GridKey> ParseGrid(const std::vector<std::string>& flags) {
  std::vector<GridKey> grid;
  for (const auto& f : flags) {
    const size_t eq = f.find('=');
    const std::string key = f.substr(0, eq);
    HARMODT_REQUIRE(eq != std::string::npos && eq + 1 < f.size() && key.find('.') != std::string::npos,
                    "--grid '{}': expected KEY=V1,V2,... with KEY a config key (e.g. masks.sparsity=0.1,0.2)",
                    f);
    HARMODT_REQUIRE(key != "train.seed", "--grid {}: use --seeds for training seeds", key);
    for (const auto& g : grid) HARMODT_REQUIRE(g.key != key, "--grid {}: key given twice", key);
    GridKey g{key, core::SplitList(f.substr(eq + 1), "--grid " + key)};
    std::set<std::string> folders;
    for (const auto& v : g.values) {
      HARMODT_REQUIRE(!v.empty(), "--grid '{}': empty value", f);
      HARMODT_REQUIRE(folders.insert(Sanitise(v)).second,
                      "--grid '{}': value '{}' repeats another (as a folder name)", f, v);
    }
    grid.push_back(std::move(g));
  }
  return grid;
}

std::vector<std::string> TrainArgv(const SweepSpec& a, const std::string& exe, const Point& p) {
  std::vector<std::string> v = {exe,        "train",  "--data", a.data,
                                "--method", p.method, "--seed", std::to_string(p.seed),
                                "--out",    p.dir,    "--quiet"};
  if (a.steps >= 0) v.insert(v.end(), {"--steps", std::to_string(a.steps)});
  if (a.threads >= 0) v.insert(v.end(), {"--threads", std::to_string(a.threads)});
  for (const auto& s : a.sets) v.insert(v.end(), {"--set", s});
  for (const auto& [k, val] : p.values) v.insert(v.end(), {"--set", k + "=" + val});
  return v;
}

std::vector<std::string> EvalArgv(const SweepSpec& a, const std::string& exe, const Point& p) {
  std::vector<std::string> v = {exe, "eval", p.dir, "--split", a.eval_split};
  if (a.eval_episodes > 0) v.insert(v.end(), {"--episodes", std::to_string(a.eval_episodes)});
  if (a.threads >= 0) v.insert(v.end(), {"--threads", std::to_string(a.threads)});
  if (!a.prompt_data.empty()) v.insert(v.end(), {"--prompt-data", a.prompt_data});
  return v;
}

// The suite mean of `split` in RUN/eval.json (NaN when absent).
double ReadMean(const std::string& run, const std::string& split) {
  std::ifstream in(run + "/eval.json");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("suite") || !j["suite"].contains(split))
    return std::nan("");
  const auto& m = j["suite"][split]["mean"];
  return m.is_number() ? m.get<double>() : std::nan("");
}

// The last `n` lines of a file.
std::string Tail(const std::string& path, size_t n) {
  std::ifstream in(path);
  std::deque<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    lines.push_back(l);
    if (lines.size() > n) lines.pop_front();
  }
  std::string s;
  for (const auto& l : lines) s += "\n    " + l;
  return s;
}

// The Cartesian product of the --grid lists, the last key varying fastest.
std::vector<Combo> MakeCombos(const std::vector<GridKey>& grid) {
  std::vector<Combo> combos = {{}};
  for (const auto& g : grid) {
    std::vector<Combo> next;
    for (const auto& c : combos)
      for (const auto& v : g.values) {
        next.push_back(c);
        next.back().push_back({g.key, v});
      }
    combos = std::move(next);
  }
  return combos;
}

std::string ComboLabel(const Combo& c, const char* sep) {
  std::string s;
  for (const auto& [k, v] : c) s += (s.empty() ? "" : sep) + k + "=" + v;
  return s;
}

// Checks the flags and every grid point's configuration (as `harmodt train --set` would see it).
void Validate(const SweepSpec& a, const std::vector<std::string>& methods, const std::vector<GridKey>& grid,
              const std::vector<Combo>& combos) {
  HARMODT_REQUIRE(a.jobs >= 1, "--jobs must be >= 1 (got {})", a.jobs);
  HARMODT_REQUIRE(a.eval_split == "train" || a.eval_split == "test" || a.eval_split == "all",
                  "--eval-split '{}': expected train, test or all", a.eval_split);
  HARMODT_REQUIRE(a.eval_episodes == -1 || a.eval_episodes >= 1, "--eval-episodes must be >= 1 (got {})",
                  a.eval_episodes);
  HARMODT_REQUIRE(a.steps == -1 || a.steps >= 1, "--steps must be >= 1 (got {})", a.steps);
  HARMODT_REQUIRE(a.threads >= -1, "--threads must be >= 0 (got {})", a.threads);
  HARMODT_REQUIRE(!grid.empty(), "--grid: give at least one KEY=V1,V2,...");
  auto base = [&](const std::string& method) {
    run::RunConfig cfg;
    cfg.method = method;
    cfg.data = a.data;
    return cfg;
  };
  std::set<std::string> known;
  for (const auto& f : base(methods[0]).List()) known.insert(f.key);
  for (const auto& g : grid)
    HARMODT_REQUIRE(known.count(g.key), "--grid {}: unknown config key (see `harmodt train --help-config`)",
                    g.key);
  for (const auto& m : methods) {
    run::RunConfig cfg = base(m);
    cfg.ApplyOverrides(a.sets);  // errors name the --set key
    cfg.Validate();              // and the method
  }
  for (const auto& c : combos) {
    run::RunConfig cfg = base(methods[0]);
    std::vector<std::string> sets = a.sets;
    for (const auto& [k, v] : c) sets.push_back(k + "=" + v);
    try {
      cfg.ApplyOverrides(sets);
      if (a.steps >= 0) cfg.train.steps = a.steps;
      if (a.threads >= 0) cfg.train.threads = a.threads;
      cfg.Validate();
    } catch (const core::UsageError& e) {
      core::FailUsage("--grid {}: {}", ComboLabel(c, ", "), e.what());
    }
  }
  HARMODT_REQUIRE(a.data != "synthetic" || a.dry_run,
                  "--data synthetic: `harmodt eval` needs an environment, so a sweep needs a dataset file "
                  "(synthetic data only works with --dry-run)");
  if (a.data != "synthetic")
    HARMODT_REQUIRE(fs::is_regular_file(a.data), "--data '{}': no such file", a.data);
  if (!a.prompt_data.empty())
    HARMODT_REQUIRE(fs::is_regular_file(a.prompt_data), "--prompt-data '{}': no such file", a.prompt_data);
  HARMODT_REQUIRE(!fs::exists(a.out) || fs::is_directory(a.out), "--out '{}': exists and is not a folder",
                  a.out);
}

// The points: methods x grid points x seeds, seeds innermost; done when RUN/eval.json exists.
std::vector<Point> MakePoints(const SweepSpec& a, const std::vector<std::string>& methods,
                              const std::vector<Combo>& combos, const std::vector<int64_t>& seeds) {
  std::vector<Point> points;
  for (const auto& m : methods)
    for (const auto& c : combos)
      for (int64_t s : seeds) {
        Point p;
        p.method = m, p.seed = s, p.values = c;
        p.dir = (fs::path(a.out) / Sanitise(m) / Sanitise(ComboLabel(c, ",")) / ("s" + std::to_string(s)))
                    .string();
        if (fs::exists(p.dir + "/eval.json")) p.status = "done";
        points.push_back(std::move(p));
      }
  return points;
}

std::string MeanSplit(const SweepSpec& a) { return a.eval_split == "test" ? "test" : "train"; }

ojson PointJson(const Point& p) {
  ojson v = ojson::object();
  for (const auto& [k, val] : p.values) v[k] = ValueJson(val);
  return v;
}

// DIR/sweep.json: the sweep's flags and every point with its folder, log, status and suite mean.
void WriteSweepJson(const SweepSpec& a, const std::vector<GridKey>& grid, const std::vector<Point>& points) {
  ojson j;
  j["sweep"] = a.out;
  j["data"] = a.data;
  ojson g = ojson::object();
  for (const auto& k : grid) {
    g[k.key] = ojson::array();
    for (const auto& v : k.values) g[k.key].push_back(ValueJson(v));
  }
  j["grid"] = g;
  j["sets"] = a.sets;
  j["steps"] = a.steps >= 0 ? ojson(a.steps) : ojson(nullptr);
  j["eval_split"] = a.eval_split;
  int64_t done = 0;
  j["points"] = ojson::array();
  for (const auto& p : points) {
    done += p.status == "done";
    j["points"].push_back({{"method", p.method},
                           {"seed", p.seed},
                           {"point", PointJson(p)},
                           {"dir", p.dir},
                           {"log", p.Log()},
                           {"status", p.status},
                           {"suite_mean", std::isfinite(p.mean) ? ojson(p.mean) : ojson(nullptr)}});
  }
  j["done"] = done;
  j["total"] = points.size();
  core::WriteFileAtomic(a.out + "/sweep.json", [&](std::ostream& o) { o << j.dump(2) << "\n"; });
}

// RUN/sweep_point.json: which sweep the run belongs to, its point, and the grid (value order).
void WriteSweepPoint(const SweepSpec& a, const std::vector<GridKey>& grid, const Point& p) {
  ojson j;
  j["sweep"] = a.out;
  j["point"] = PointJson(p);
  ojson g = ojson::object();
  for (const auto& k : grid) {
    g[k.key] = ojson::array();
    for (const auto& v : k.values) g[k.key].push_back(ValueJson(v));
  }
  j["grid"] = g;
  core::WriteFileAtomic(p.dir + "/sweep_point.json", [&](std::ostream& o) { o << j.dump(2) << "\n"; });
}

void PrintDryRun(const SweepSpec& a, const std::string& exe, const std::vector<Point>& points, size_t combos,
                 size_t methods, size_t seeds) {
  size_t done = 0;
  for (const auto& p : points) done += p.status == "done";
  std::printf("sweep %s: %zu points (%zu grid points x %zu methods x %zu seeds), %zu done\n", a.out.c_str(),
              points.size(), combos, methods, seeds, done);
  for (size_t i = 0; i < points.size(); ++i) {
    const Point& p = points[i];
    std::printf("[%zu/%zu] %s%s\n", i + 1, points.size(), p.dir.c_str(),
                p.status == "done" ? " (done: eval.json exists, skipped)" : "");
    if (p.status == "done") continue;
    std::printf("  %s >> %s 2>&1\n", core::CommandLine(TrainArgv(a, exe, p)).c_str(),
                core::ShellQuote(p.Log()).c_str());
    std::printf("  %s >> %s 2>&1\n", core::CommandLine(EvalArgv(a, exe, p)).c_str(),
                core::ShellQuote(p.Log()).c_str());
  }
}

}  // namespace

void RunSweep(const SweepSpec& a) {
  std::vector<std::string> methods = core::SplitList(a.methods, "--methods");
  HARMODT_REQUIRE(!methods.empty(), "--method: give at least one method");
  for (const auto& m : methods) {
    HARMODT_REQUIRE(!m.empty(), "--method '{}': empty method name", a.methods);
    HARMODT_REQUIRE(std::count(methods.begin(), methods.end(), m) == 1, "--method '{}': {} repeats",
                    a.methods, m);
  }
  const std::vector<uint64_t> parsed = core::ParseSeeds(a.seeds);
  const std::vector<int64_t> seeds(parsed.begin(), parsed.end());  // train.seed is int64 (ParseSeeds caps it)
  const std::vector<GridKey> grid = ParseGrid(a.grid);
  const std::vector<Combo> combos = MakeCombos(grid);
  Validate(a, methods, grid, combos);
  std::vector<Point> points = MakePoints(a, methods, combos, seeds);
  for (const auto& m : methods)
    if (m == "prompt-dt" || m == "mtdt")
      for (const auto& g : grid)
        if (g.key.rfind("masks.", 0) == 0)
          std::fprintf(stderr,
                       "note: %s has no masks, so its runs at different %s values train the same model\n",
                       m.c_str(), g.key.c_str());
  const std::string exe = a.exe.empty() ? core::SelfExe() : a.exe;
  if (a.dry_run) {
    PrintDryRun(a, exe, points, combos.size(), methods.size(), seeds.size());
    return;
  }
  std::error_code ec;
  fs::create_directories(a.out, ec);
  HARMODT_REQUIRE(!ec, "--out '{}': cannot create the folder ({})", a.out, ec.message());
  const std::string split = MeanSplit(a);
  int64_t done = 0;
  for (auto& p : points)
    if (p.status == "done") p.mean = ReadMean(p.dir, split), ++done;
  WriteSweepJson(a, grid, points);

  std::vector<double> train_s(points.size(), 0);
  core::Progress bar("sweep", static_cast<int64_t>(points.size()), 0.0);
  bar.Update(done, fmt::format("{} to run, {} at once", points.size() - done, a.jobs));
  std::vector<bool> skip(points.size());
  for (size_t i = 0; i < points.size(); ++i) skip[i] = points[i].status == "done";
  core::JobPool pool;
  auto child = [](std::vector<std::string> argv, const std::string& log) {
    core::Command c;
    c.argv = std::move(argv);
    c.log = log;
    c.parent_death_signal = SIGINT;  // a killed sweep's trainings checkpoint and stop
    return c;
  };
  pool.next = [&](size_t i, int stage) -> std::optional<core::Command> {
    Point& p = points[i];
    if (stage == 0) {
      fs::create_directories(p.dir);
      WriteSweepPoint(a, grid, p);
      return child(TrainArgv(a, exe, p), p.Log());
    }
    if (stage == 1) return child(EvalArgv(a, exe, p), p.Log());
    return std::nullopt;
  };
  pool.stage_done = [&](size_t i, int stage, double seconds) -> std::string {
    Point& p = points[i];
    if (stage == 0) {
      train_s[i] = seconds;
      return "";
    }
    // The same line as the study runner's runs: a resumed training counts this invocation only.
    std::ofstream(p.Log(), std::ios::app)
        << fmt::format("wall: train {:.0f} s, eval {:.0f} s (this invocation)\n", train_s[i], seconds);
    p.status = "done";
    p.mean = ReadMean(p.dir, split);
    ++done;
    bar.Update(done, fmt::format("latest {} [{}] s{}: suite mean {:.4f}", p.method,
                                 ComboLabel(p.values, ", "), p.seed, p.mean));
    return "";
  };
  auto sync = [&](const std::vector<core::JobState>& states) {
    for (size_t i = 0; i < points.size(); ++i)
      if (points[i].status != "done") points[i].status = core::JobStateName(states[i]);
  };
  pool.changed = [&](const std::vector<core::JobState>& states) {
    sync(states);
    WriteSweepJson(a, grid, points);
  };
  const core::PoolOutcome outcome = core::RunJobPool(points.size(), a.jobs, skip, pool);
  sync(outcome.states);
  bar.Finish();
  WriteSweepJson(a, grid, points);
  if (!outcome.failure.empty()) {
    const Point& p = points[outcome.failed_job];
    throw core::CommandFailed(fmt::format(
        "sweep stopped: `harmodt {}` failed for run {}: {}; see its log {}; "
        "last lines:{}",
        outcome.failed_stage == 0 ? "train" : "eval", p.dir, outcome.failure, p.Log(), Tail(p.Log(), 8)));
  }
  if (outcome.interrupted)
    throw core::CommandFailed(
        fmt::format("sweep interrupted ({}/{} points done); rerun the same command to resume", done,
                    points.size()),
        130);
  std::printf("%s/sweep.json: %lld/%zu points done\n", a.out.c_str(), static_cast<long long>(done),
              points.size());
  std::printf("report: harmodt report %s/*/*/s*/ --out %s/report\n", a.out.c_str(), a.out.c_str());
}

}  // namespace harmodt::sweep
