// The study runner: a study file becomes data jobs (collect, or its shards) and run jobs (train,
// then each evaluation), run on core::RunJobPool as children of the harmodt binary with the
// study's BLAS kernel set, threads and niceness. Each run folder gets provenance.json (one segment
// per child process, with the build, machine, kernels and numerics fingerprint of that
// invocation); a run whose fingerprint differs from the study's recorded runs is refused unless
// allowed.
#include "harmodt/study/study.h"

#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/folder_lock.h"
#include "harmodt/core/process.h"
#include "harmodt/core/progress.h"
#include "harmodt/core/text.h"
#include "harmodt/run/checkpoint.h"
#include "harmodt/run/config.h"
#include "harmodt/run/loader.h"
#include "harmodt/study/provenance.h"

namespace harmodt::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

// ---- reading the study file ----------------------------------------------------------------

// The keys of `j` must be among `known`; UsageError naming the file, the object and the key.
void KnownKeys(const std::string& file, const std::string& where, const json& j,
               const std::set<std::string>& known) {
  HARMODT_REQUIRE(j.is_object(), "{}: {} must be an object", file, where);
  for (const auto& [k, v] : j.items())
    HARMODT_REQUIRE(known.count(k), "{}: unknown key '{}' in {}", file, k, where);
}

std::vector<std::string> Strings(const std::string& file, const std::string& where, const json& j) {
  HARMODT_REQUIRE(j.is_array(), "{}: {} must be a list of strings", file, where);
  std::vector<std::string> v;
  for (const auto& e : j) {
    HARMODT_REQUIRE(e.is_string(), "{}: {} must be a list of strings", file, where);
    v.push_back(e.get<std::string>());
  }
  return v;
}

template <typename T>
T Get(const std::string& file, const std::string& where, const json& j, const std::string& key, T fallback) {
  if (!j.contains(key)) return fallback;
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    core::FailUsage("{}: {}.{} has the wrong type", file, where, key);
  }
}

std::string Resolve(const fs::path& base, const std::string& p) {
  return fs::weakly_canonical(fs::path(p).is_absolute() ? fs::path(p) : base / p).string();
}

// The run's configuration as `harmodt train` would build it (errors name the run).
void CheckRunConfig(const StudySpec& s, const RunSpec& r) {
  run::RunConfig cfg;
  cfg.method = r.method.method;
  cfg.data = "synthetic";
  try {
    cfg.ApplyOverrides(r.sets);
    cfg.train.steps = r.steps;
    cfg.train.threads = s.threads;
    cfg.Validate();
  } catch (const core::UsageError& e) {
    core::FailUsage("{}: run {}: {}", s.file, r.id, e.what());
  }
}

// ---- provenance.json -----------------------------------------------------------------------

ojson ReadJsonOr(const std::string& path, ojson fallback) {
  std::ifstream in(path);
  if (!in) return fallback;
  ojson j = ojson::parse(in, nullptr, /*allow_exceptions=*/false);
  return j.is_discarded() ? fallback : j;
}

// The fingerprints recorded in a run's provenance.json ("" entries skipped).
std::set<std::string> Fingerprints(const std::string& dir) {
  std::set<std::string> out;
  const ojson p = ReadJsonOr(dir + "/provenance.json", ojson::object());
  if (p.contains("segments") && p["segments"].is_array())
    for (const auto& seg : p["segments"])
      if (seg.contains("fingerprint") && seg["fingerprint"].is_string()) out.insert(seg["fingerprint"]);
  return out;
}

int64_t CheckpointStep(const std::string& dir) {
  const std::string ck = dir + "/checkpoint";
  if (!fs::exists(ck)) return 0;
  try {
    return run::Checkpoint::ReadHeader(ck).step;
  } catch (const std::exception&) {
    return 0;  // an unreadable checkpoint: train reports it when it resumes
  }
}

std::vector<const EvalSpec*> EvalsOf(const StudySpec& s, const RunSpec& r) {
  std::vector<const EvalSpec*> v;
  for (const auto& e : s.evals)
    if (e.methods.empty() || std::count(e.methods.begin(), e.methods.end(), r.entry)) v.push_back(&e);
  return v;
}

// The light files a finished run publishes (what the report and the study's README read).
std::vector<std::string> LightFiles(const StudySpec& s, const RunSpec& r) {
  std::vector<std::string> f = {"config.json", "metrics.jsonl", "eval_history.jsonl", "provenance.json"};
  for (const EvalSpec* e : EvalsOf(s, r)) f.push_back(e->out);
  return f;
}

// An entry's value of override `key` (the last "key=value" of its overrides; LoadStudy checks that
// there is one).
std::string OverrideValue(const MethodEntry& m, const std::string& key) {
  std::string v;
  for (const auto& x : m.sets)
    if (x.rfind(key + "=", 0) == 0) v = x.substr(key.size() + 1);
  return v;
}

// RUN/sweep_point.json for a run whose method entry has an `axis`: {"sweep": the study, "point": {KEY:
// VALUE as the entry's override gives it}, "grid": {}}. The report reads it as a sweep run's point
// (report/runs.h), so the entry's runs form the key's ablation line, and a run of the same
// configuration outside any axis joins the line at its configured value as its reference.
void WriteAxisPoint(const StudySpec& s, const RunSpec& r, const std::string& dir) {
  if (r.method.axis.empty()) return;
  ojson point = ojson::object();
  for (const auto& key : r.method.axis) point[key] = OverrideValue(r.method, key);
  ojson j;
  j["sweep"] = s.name;
  j["point"] = point;
  j["grid"] = ojson::object();
  core::WriteFileAtomic(dir + "/sweep_point.json", [&](std::ostream& o) { o << j.dump(2) << "\n"; });
}

void Publish(const StudySpec& s, const RunSpec& r) {
  const std::string dst = r.Published(s);
  fs::create_directories(dst);
  WriteAxisPoint(s, r, r.Dir(s));
  WriteAxisPoint(s, r, dst);
  for (const auto& f : LightFiles(s, r)) {
    const std::string src = r.Dir(s) + "/" + f;
    if (!fs::exists(src)) continue;
    core::WritePathAtomic(dst + "/" + f, [&](const std::string& tmp) {
      fs::copy_file(src, tmp, fs::copy_options::overwrite_existing);
    });
  }
  // A masked run's final task masks, one bit per masked entry and task (run/checkpoint.h kMasksFile),
  // so the mask figures redraw from the published folder without the checkpoint.
  const std::string ckpt = r.Dir(s) + "/checkpoint";
  if (fs::exists(ckpt)) run::ExportMasks(ckpt, dst + "/" + run::kMasksFile);
}

// An evaluation argument with "{data}" (the run's data set's name), then "{data:NAME}" (that data
// set's file) filled in.
std::string Substitute(const StudySpec& s, const RunSpec& r, const std::string& arg) {
  std::string out = arg;
  for (size_t at; (at = out.find("{data}")) != std::string::npos;) out.replace(at, 6, r.data);
  for (const auto& [name, d] : s.data) {
    const std::string key = "{data:" + name + "}";
    for (size_t at; (at = out.find(key)) != std::string::npos;) out.replace(at, key.size(), d.file);
  }
  return out;
}

}  // namespace

// ---- the study file -----------------------------------------------------------------------

StudySpec LoadStudy(const std::string& path) {
  HARMODT_REQUIRE(fs::is_regular_file(path), "study file '{}': no such file", path);
  std::ifstream in(path);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    core::FailUsage("study file '{}': not valid JSON ({})", path, e.what());
  }
  StudySpec s;
  s.file = path;
  KnownKeys(path, "the study", j,
            {"study", "about", "work", "publish", "blas", "jobs", "threads", "nice", "data", "methods",
             "train", "evals", "groups", "reports"});
  const fs::path base = fs::absolute(path).parent_path();
  s.name = Get<std::string>(path, "the study", j, "study", "");
  HARMODT_REQUIRE(!s.name.empty(), "{}: 'study' (its name) is required", path);
  s.work = Resolve(base, Get<std::string>(path, "the study", j, "work", "../../runs/" + s.name));
  s.publish = Resolve(base, Get<std::string>(path, "the study", j, "publish", "."));
  s.blas = Get<std::string>(path, "the study", j, "blas", "default");
  HARMODT_REQUIRE(!s.blas.empty() && s.blas.find_first_of(" =") == std::string::npos,
                  "{}: blas '{}': expected a kernel set name (e.g. Cooperlake, Haswell) or \"default\"", path,
                  s.blas);
  s.jobs = Get<int>(path, "the study", j, "jobs", 1);
  s.threads = Get<int>(path, "the study", j, "threads", 1);
  s.nice = Get<int>(path, "the study", j, "nice", 0);
  HARMODT_REQUIRE(s.jobs >= 1 && s.jobs <= 64, "{}: jobs must be 1 to 64 (got {})", path, s.jobs);
  HARMODT_REQUIRE(s.threads >= 1 && s.threads <= 256, "{}: threads must be 1 to 256 (got {})", path,
                  s.threads);
  HARMODT_REQUIRE(s.nice >= 0 && s.nice <= 19, "{}: nice must be 0 to 19 (got {})", path, s.nice);

  HARMODT_REQUIRE(j.contains("data") && j["data"].is_object() && !j["data"].empty(),
                  "{}: 'data' must name at least one data set", path);
  for (const auto& [name, d] : j["data"].items()) {
    const std::string where = "data." + name;
    KnownKeys(path, where, d, {"file", "collect", "synthetic_tasks", "shards"});
    DataSpec ds;
    HARMODT_REQUIRE(d.contains("file"), "{}: {}.file is required", path, where);
    ds.file = Get<std::string>(path, where, d, "file", "");
    if (ds.synthetic()) {
      ds.synthetic_tasks = Get<int>(path, where, d, "synthetic_tasks", 4);
      HARMODT_REQUIRE(ds.synthetic_tasks >= 1 && ds.synthetic_tasks <= 1000 && !d.contains("collect"),
                      "{}: {}: synthetic data takes synthetic_tasks (1 to 1000) and no collect command", path,
                      where);
    } else {
      ds.file = Resolve(s.work, ds.file);
    }
    if (d.contains("collect")) ds.collect = Strings(path, where + ".collect", d["collect"]);
    HARMODT_REQUIRE(ds.collect.empty() || ds.collect[0] != "collect",
                    "{}: {}.collect lists the arguments after `harmodt collect`", path, where);
    ds.shards = Get<int>(path, where, d, "shards", 1);
    const auto has = [&](const char* flag) {
      return std::find(ds.collect.begin(), ds.collect.end(), flag) != ds.collect.end();
    };
    HARMODT_REQUIRE(ds.shards >= 1 && ds.shards <= 64, "{}: {}.shards must be 1 to 64 (got {})", path, where,
                    ds.shards);
    HARMODT_REQUIRE(ds.shards == 1 || (has("--resume") && !has("--shard")),
                    "{}: {}.shards: the collect command must have --resume (its last run reads the shards' "
                    "parts) and no --shard of its own",
                    path, where);
    s.data[name] = ds;
  }
  HARMODT_REQUIRE(j.contains("methods") && j["methods"].is_object() && !j["methods"].empty(),
                  "{}: 'methods' must name at least one method entry", path);
  for (const auto& [name, m] : j["methods"].items()) {
    const std::string where = "methods." + name;
    KnownKeys(path, where, m, {"method", "set", "axis"});
    MethodEntry e;
    e.method = Get<std::string>(path, where, m, "method", name);
    if (m.contains("set")) e.sets = Strings(path, where + ".set", m["set"]);
    if (m.contains("axis")) e.axis = Strings(path, where + ".axis", m["axis"]);
    for (const auto& key : e.axis)
      HARMODT_REQUIRE(
          std::any_of(e.sets.begin(), e.sets.end(),
                      [&](const std::string& x) { return x.rfind(key + "=", 0) == 0; }),
          "{}: {}.axis names '{}', which the entry's 'set' does not override (expected '{}=VALUE')", path,
          where, key, key);
    HARMODT_REQUIRE(!name.empty() && name[0] != '.' && name[0] != '/' && name.find("..") == std::string::npos,
                    "{}: method entry '{}': not a relative folder name", path, name);
    s.methods[name] = e;
  }
  const json tr = j.value("train", json::object());
  KnownKeys(path, "train", tr, {"steps", "set"});
  s.steps = Get<int64_t>(path, "train", tr, "steps", 0);
  if (tr.contains("set")) s.train_sets = Strings(path, "train.set", tr["set"]);
  HARMODT_REQUIRE(!j.contains("evals") || j["evals"].is_array(), "{}: 'evals' must be a list", path);
  if (!j.contains("evals")) j["evals"] = json::array();
  std::set<std::string> eval_outs;
  for (size_t i = 0; i < j["evals"].size(); ++i) {
    const json& e = j["evals"][i];
    const std::string where = "evals[" + std::to_string(i) + "]";
    KnownKeys(path, where, e, {"out", "args", "methods"});
    EvalSpec es;
    es.out = Get<std::string>(path, where, e, "out", "eval.json");
    HARMODT_REQUIRE(es.out.find('/') == std::string::npos && es.out.size() > 5 &&
                        es.out.substr(es.out.size() - 5) == ".json",
                    "{}: {}.out '{}': expected a file name ending in .json", path, where, es.out);
    HARMODT_REQUIRE(eval_outs.insert(es.out).second, "{}: {}.out '{}' repeats another evaluation's", path,
                    where, es.out);
    if (e.contains("args")) es.args = Strings(path, where + ".args", e["args"]);
    for (const auto& a : es.args)
      HARMODT_REQUIRE(a != "--out", "{}: {}.args: give the file as {}.out, not --out", path, where, where);
    if (e.contains("methods")) es.methods = Strings(path, where + ".methods", e["methods"]);
    for (const auto& m : es.methods)
      HARMODT_REQUIRE(s.methods.count(m), "{}: {}.methods: no method entry '{}'", path, where, m);
    s.evals.push_back(es);
  }
  HARMODT_REQUIRE(j.contains("groups") && j["groups"].is_array() && !j["groups"].empty(),
                  "{}: 'groups' must list at least one group of runs", path);
  for (size_t i = 0; i < j["groups"].size(); ++i) {
    const json& g = j["groups"][i];
    const std::string where = "groups[" + std::to_string(i) + "]";
    KnownKeys(path, where, g, {"name", "data", "methods", "seeds", "steps", "set", "run_dir"});
    GroupSpec gs;
    gs.name = Get<std::string>(path, where, g, "name", where);
    gs.data = Get<std::string>(path, where, g, "data", "");
    HARMODT_REQUIRE(s.data.count(gs.data), "{}: {}.data '{}': no such data set", path, where, gs.data);
    gs.methods = Strings(path, where + ".methods", g.value("methods", json::array()));
    HARMODT_REQUIRE(!gs.methods.empty(), "{}: {}.methods: list at least one method entry", path, where);
    for (const auto& m : gs.methods)
      HARMODT_REQUIRE(s.methods.count(m), "{}: {}.methods: no method entry '{}'", path, where, m);
    HARMODT_REQUIRE(g.contains("seeds") && g["seeds"].is_array() && !g["seeds"].empty(),
                    "{}: {}.seeds must list at least one seed", path, where);
    for (const auto& sd : g["seeds"]) {
      HARMODT_REQUIRE(sd.is_number_integer() && sd.get<int64_t>() >= 0,
                      "{}: {}.seeds: expected integers >= 0", path, where);
      gs.seeds.push_back(sd.get<int64_t>());
    }
    gs.steps = Get<int64_t>(path, where, g, "steps", -1);
    if (g.contains("set")) gs.sets = Strings(path, where + ".set", g["set"]);
    gs.run_dir = Get<std::string>(path, where, g, "run_dir", gs.run_dir);
    HARMODT_REQUIRE(gs.run_dir.find("{seed}") != std::string::npos &&
                        gs.run_dir.find("..") == std::string::npos && gs.run_dir[0] != '/',
                    "{}: {}.run_dir '{}': expected a relative folder pattern with {{seed}}", path, where,
                    gs.run_dir);
    s.groups.push_back(gs);
  }
  HARMODT_REQUIRE(!j.contains("reports") || j["reports"].is_array(), "{}: 'reports' must be a list", path);
  for (size_t i = 0; j.contains("reports") && i < j["reports"].size(); ++i) {
    const json& e = j["reports"][i];
    const std::string where = "reports[" + std::to_string(i) + "]";
    KnownKeys(path, where, e, {"out", "data", "methods", "args"});
    StudySpec::Report rp;
    rp.out = Get<std::string>(path, where, e, "out", "");
    HARMODT_REQUIRE(!rp.out.empty() && rp.out.find("..") == std::string::npos && rp.out[0] != '/',
                    "{}: {}.out '{}': expected a folder inside the publish folder", path, where, rp.out);
    if (e.contains("data")) rp.data = Strings(path, where + ".data", e["data"]);
    for (const auto& d : rp.data)
      HARMODT_REQUIRE(s.data.count(d), "{}: {}.data: no data set '{}'", path, where, d);
    if (e.contains("methods")) rp.methods = Strings(path, where + ".methods", e["methods"]);
    for (const auto& m : rp.methods)
      HARMODT_REQUIRE(s.methods.count(m), "{}: {}.methods: no method entry '{}'", path, where, m);
    if (e.contains("args")) rp.args = Strings(path, where + ".args", e["args"]);
    s.reports.push_back(rp);
  }
  const std::vector<RunSpec> all = ExpandRuns(s);
  for (size_t i = 0; i < s.reports.size(); ++i)
    HARMODT_REQUIRE(
        std::any_of(all.begin(), all.end(), [&](const RunSpec& r) { return s.reports[i].Covers(r); }),
        "{}: reports[{}] covers no run of the study (its 'data' and 'methods' select none)", path, i);
  std::set<std::string> ids;
  for (const RunSpec& r : all) {
    for (const EvalSpec* e : EvalsOf(s, r))
      for (const auto& a : e->args)
        HARMODT_REQUIRE(Substitute(s, r, a).find("{data") == std::string::npos,
                        "{}: run {}: evaluation argument '{}' names no data set", path, r.id, a);
    HARMODT_REQUIRE(r.steps >= 1, "{}: run {}: give train.steps (or the group's steps)", path, r.id);
    HARMODT_REQUIRE(ids.insert(r.id).second, "{}: run {} is declared twice (group {})", path, r.id, r.group);
    CheckRunConfig(s, r);
  }
  return s;
}

bool StudySpec::Report::Covers(const RunSpec& r) const {
  return (data.empty() || std::count(data.begin(), data.end(), r.data)) &&
         (methods.empty() || std::count(methods.begin(), methods.end(), r.entry));
}

std::vector<RunSpec> ExpandRuns(const StudySpec& s) {
  std::vector<RunSpec> runs;
  for (const GroupSpec& g : s.groups)
    for (int64_t seed : g.seeds)
      for (const std::string& m : g.methods) {
        RunSpec r;
        r.group = g.name, r.data = g.data, r.entry = m, r.seed = seed;
        r.id = g.run_dir;
        for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
                 {"{data}", g.data}, {"{method}", m}, {"{seed}", std::to_string(seed)}})
          for (size_t at; (at = r.id.find(key)) != std::string::npos;) r.id.replace(at, key.size(), value);
        r.steps = g.steps >= 0 ? g.steps : s.steps;
        r.method = s.methods.at(m);
        r.sets = s.train_sets;
        r.sets.insert(r.sets.end(), g.sets.begin(), g.sets.end());
        r.sets.insert(r.sets.end(), r.method.sets.begin(), r.method.sets.end());
        runs.push_back(std::move(r));
      }
  return runs;
}

RunState StateOf(const StudySpec& s, const RunSpec& r) {
  const auto evals = EvalsOf(s, r);
  auto count_in = [&](const std::string& dir) {
    size_t n = 0;
    for (const EvalSpec* e : evals) n += fs::exists(dir + "/" + e->out);
    return n;
  };
  RunState st;
  st.step = CheckpointStep(r.Dir(s));
  const size_t here = count_in(r.Dir(s));
  if (here == evals.size() && st.step >= r.steps) return {"done", "evaluated", st.step};
  if (fs::exists(r.Published(s) + "/config.json") && count_in(r.Published(s)) == evals.size() && here == 0 &&
      st.step == 0)
    return {"done", "published", 0};
  if (st.step >= r.steps)
    return {"partial", fmt::format("trained, {} of {} evaluations", here, evals.size()), st.step};
  if (st.step > 0) return {"partial", fmt::format("step {}/{}", st.step, r.steps), st.step};
  return {"todo", "", 0};
}

// ---- running --------------------------------------------------------------------------------

namespace {

struct Runner {
  const StudySpec& s;
  const StudyOptions& opt;
  std::string exe;
  std::vector<RunSpec> runs;
  ojson here;  // this invocation's provenance (build, machine, kernels, fingerprint)
  std::map<std::string, std::string> data_hash;

  // The study's environment for every child: its kernel set and threads.
  core::Command Child(std::vector<std::string> argv, const std::string& log) const {
    core::Command c;
    c.argv = std::move(argv);
    c.argv.insert(c.argv.begin(), exe);
    c.log = log;
    if (s.blas == "default")
      c.unsetenv = {"OPENBLAS_CORETYPE"};
    else
      c.setenv = {"OPENBLAS_CORETYPE=" + s.blas};
    c.setenv.push_back("OMP_NUM_THREADS=" + std::to_string(s.threads));
    c.nice = s.nice;
    c.parent_death_signal = SIGINT;  // a killed runner's trainings checkpoint and stop
    return c;
  }

  // `harmodt provenance --json` in the children's environment (their kernels, not this process's).
  ojson Probe() const {
    const std::string out = s.work + "/.provenance.json";
    fs::remove(out);
    core::Command c = Child({"provenance", "--threads", std::to_string(s.threads), "--out", out},
                            s.work + "/provenance.log");
    c.nice = 0;
    const int st = core::RunToEnd(c);
    HARMODT_REQUIRE(!core::StatusFailed(st), "`harmodt provenance` failed ({}); see {}",
                    core::DescribeStatus(st), s.work + "/provenance.log");
    ojson j = ReadJsonOr(out, ojson());
    fs::remove(out);
    HARMODT_REQUIRE(j.is_object(), "`harmodt provenance` wrote no JSON to {}", out);
    return j;
  }

  // Refuses (UsageError) when a recorded run's fingerprint differs from this build's, unless allowed.
  void CheckFingerprints() const {
    const std::string mine = here.value("fingerprint", "");
    std::vector<std::string> other;
    for (const RunSpec& r : ExpandRuns(s)) {  // every run of the study, not only --only's
      std::set<std::string> f = Fingerprints(r.Dir(s));
      if (f.empty()) f = Fingerprints(r.Published(s));
      for (const auto& x : f)
        if (x != mine) other.push_back(r.id + " (" + x + ")");
    }
    if (other.empty()) return;
    if (opt.allow_mixed_numerics) {
      std::fprintf(stderr,
                   "warning: %zu runs were trained by builds with another numerics fingerprint than this "
                   "one (%s); --allow-mixed-numerics adds to them, and the report names the mix\n",
                   other.size(), mine.c_str());
      return;
    }
    std::string list;
    for (size_t i = 0; i < other.size() && i < 8; ++i) list += "\n  " + other[i];
    if (other.size() > 8) list += fmt::format("\n  ... and {} more", other.size() - 8);
    core::FailUsage(
        "{}: this build's numerics fingerprint {} differs from the study's runs:{}\nA run of another "
        "fingerprint would not train like them. Rebuild the commit they came from, or pass "
        "--allow-mixed-numerics to add runs anyway (the report then names the mix).",
        s.file, mine, list);
  }

  // The data sets run `r` reads: its own, and those its evaluations name as {data:NAME}.
  std::set<std::string> DataOf(const RunSpec& r) const {
    std::set<std::string> d = {r.data};
    for (const EvalSpec* e : EvalsOf(s, r))
      for (std::string a : e->args) {
        for (size_t at; (at = a.find("{data}")) != std::string::npos;) a.replace(at, 6, r.data);
        for (const auto& [name, spec] : s.data)
          if (a.find("{data:" + name + "}") != std::string::npos) d.insert(name);
      }
    return d;
  }

  // The data sets of the runs still to do (a finished study needs none of its files).
  std::set<std::string> NeededData() const {
    std::set<std::string> need;
    for (const RunSpec& r : runs)
      if (StateOf(s, r).state != "done")
        for (const auto& d : DataOf(r)) need.insert(d);
    return need;
  }

  // One collection: a collect command, the data sets it writes and the shards it is split into.
  struct Collection {
    std::vector<std::string> args;
    std::vector<std::string> names;
    int shards = 1;
  };
  // A job of the pool that collects: shard `shard` (0-based) of collection `c`, or, with shard -1,
  // the collection's command itself (after its shards, when it has any).
  struct CollectJob {
    size_t c;
    int shard;
  };

  // The collections the needed data sets that are missing call for: one per distinct command, so
  // the near- and sub-optimal halves of one collection run it once.
  std::vector<Collection> PlanCollections() const {
    std::vector<Collection> out;
    const std::set<std::string> need = NeededData();
    for (const auto& [name, d] : s.data) {
      if (!need.count(name) || d.synthetic() || fs::exists(d.file)) continue;
      HARMODT_REQUIRE(!d.collect.empty(), "{}: data.{}: '{}' does not exist and has no collect command",
                      s.file, name, d.file);
      auto it =
          std::find_if(out.begin(), out.end(), [&](const Collection& c) { return c.args == d.collect; });
      if (it == out.end()) it = out.insert(out.end(), Collection{d.collect, {}, d.shards});
      HARMODT_REQUIRE(it->shards == d.shards,
                      "{}: data.{}: shards {} differs from data.{}'s {} (one collect command)", s.file, name,
                      d.shards, it->names[0], it->shards);
      it->names.push_back(name);
    }
    return out;
  }

  std::string DataHash(const std::string& name) const {
    const DataSpec& d = s.data.at(name);
    return d.synthetic() ? "synthetic:" + std::to_string(d.synthetic_tasks) : FileHash(d.file);
  }

  std::string Log(const RunSpec& r) const { return r.Dir(s) + ".log"; }

  // The commands still to run for `r`: train (unless finished), then each missing evaluation.
  std::vector<std::pair<std::string, std::vector<std::string>>> Stages(const RunSpec& r) const {
    std::vector<std::pair<std::string, std::vector<std::string>>> st;
    if (CheckpointStep(r.Dir(s)) < r.steps) {
      std::vector<std::string> a = {"train",
                                    "--data",
                                    s.data.at(r.data).file,
                                    "--method",
                                    r.method.method,
                                    "--seed",
                                    std::to_string(r.seed),
                                    "--out",
                                    r.Dir(s),
                                    "--steps",
                                    std::to_string(r.steps),
                                    "--threads",
                                    std::to_string(s.threads),
                                    "--quiet"};
      if (s.data.at(r.data).synthetic())
        a.insert(a.end(), {"--synthetic-tasks", std::to_string(s.data.at(r.data).synthetic_tasks)});
      for (const auto& x : r.sets) a.insert(a.end(), {"--set", x});
      st.push_back({"train", a});
    }
    for (const EvalSpec* e : EvalsOf(s, r)) {
      if (fs::exists(r.Dir(s) + "/" + e->out)) continue;
      std::vector<std::string> a = {"eval", r.Dir(s), "--threads", std::to_string(s.threads), "--quiet"};
      for (const auto& x : e->args) a.push_back(Substitute(s, r, x));
      a.insert(a.end(), {"--out", r.Dir(s) + "/" + e->out});
      st.push_back({"eval " + e->out, a});
    }
    return st;
  }

  ojson RunProvenance(const RunSpec& r) const {
    ojson p = ReadJsonOr(r.Dir(s) + "/provenance.json", ojson::object());
    p["study"] = s.name;
    p["run"] = r.id;
    p["method_entry"] = r.entry;
    p["method"] = r.method.method;
    p["seed"] = r.seed;
    p["steps"] = r.steps;
    p["sets"] = r.sets;
    const DataSpec& d = s.data.at(r.data);
    p["data"] = {{"name", r.data}, {"file", d.file}, {"fnv1a64", data_hash.at(r.data)}};
    if (!p.contains("segments")) p["segments"] = ojson::array();
    return p;
  }

  void WriteProvenance(const RunSpec& r, const ojson& p) const {
    core::WriteFileAtomic(r.Dir(s) + "/provenance.json", [&](std::ostream& o) { o << p.dump(2) << "\n"; });
  }

  // Report `i` covers at least one run and every run it covers is done.
  bool ReportReady(size_t i, const std::vector<bool>& finished) const {
    bool any = false;
    for (size_t j = 0; j < runs.size(); ++j)
      if (s.reports[i].Covers(runs[j])) {
        if (!finished[j]) return false;
        any = true;
      }
    return any;
  }

  // Collects the missing data and trains, evaluates and publishes every run that is not done, in one
  // pool of `jobs` slots: the collections come first (a sharded one as its shards, then its own
  // command, which writes the file from their parts), and a run starts as soon as the data sets it
  // reads are there, so one data set's runs train while another is still being collected. With
  // `collect_only` (--data-only) the pool holds the collections alone.
  void Run(bool collect_only) {
    const std::vector<Collection> collections = PlanCollections();
    std::vector<CollectJob> cjobs;
    std::vector<int> shards_left(collections.size());  // per collection: shards not yet finished
    for (size_t c = 0; c < collections.size(); ++c) {
      if (collections[c].shards > 1) {
        for (int k = 0; k < collections[c].shards; ++k) cjobs.push_back({c, k});
        shards_left[c] = collections[c].shards;
      }
      cjobs.push_back({c, -1});
    }
    const auto clog = [&](const CollectJob& cj) {
      return s.work + "/collect-" + collections[cj.c].names[0] +
             (cj.shard < 0 ? std::string() : fmt::format(".shard-{}", cj.shard + 1)) + ".log";
    };
    const size_t C = cjobs.size(), R = collect_only ? 0 : runs.size();
    std::map<std::string, size_t> collection_of;  // data set -> the collection that writes it
    for (size_t c = 0; c < collections.size(); ++c)
      for (const auto& name : collections[c].names) collection_of[name] = c;
    for (const std::string& name : NeededData())
      if (!collection_of.count(name)) data_hash[name] = DataHash(name);  // there already
    std::vector<std::vector<size_t>> waits_for(R);                       // run -> the collections it needs
    for (size_t i = 0; i < R; ++i)
      for (const auto& d : DataOf(runs[i]))
        if (collection_of.count(d)) waits_for[i].push_back(collection_of.at(d));
    std::vector<bool> collected(collections.size());

    std::vector<bool> skip(C + R);
    size_t done = 0;
    for (size_t i = 0; i < R; ++i) {
      const RunState st = StateOf(s, runs[i]);
      skip[C + i] = st.state == "done";
      done += skip[C + i];
      if (st.state == "done" && st.detail == "evaluated") Publish(s, runs[i]);
    }
    // Reports are written (without --only, whose runs are a subset) as soon as the last run each
    // covers lands, and at the end those whose runs were all done before this invocation.
    std::vector<bool> finished(skip.begin() + C, skip.end()), reported(s.reports.size());
    std::vector<std::vector<std::pair<std::string, std::vector<std::string>>>> stages(R);
    std::optional<core::Progress> bar;  // over the runs; none for the collections alone
    if (R) {
      bar.emplace("study " + s.name, static_cast<int64_t>(R), 0.0);
      bar->Update(static_cast<int64_t>(done),
                  fmt::format("{} to run, {} at once{}", R - done, s.jobs,
                              C ? fmt::format(", {} collections first", collections.size()) : ""));
    }
    core::JobPool pool;
    pool.ready = [&](size_t j) {
      if (j < C) return cjobs[j].shard >= 0 || shards_left[cjobs[j].c] == 0;
      for (size_t c : waits_for[j - C])
        if (!collected[c]) return false;
      return true;
    };
    pool.next = [&](size_t j, int k) -> std::optional<core::Command> {
      if (j < C) {
        if (k > 0) return std::nullopt;
        const Collection& col = collections[cjobs[j].c];
        std::vector<std::string> argv = {"collect"};
        argv.insert(argv.end(), col.args.begin(), col.args.end());
        if (cjobs[j].shard >= 0)
          argv.insert(argv.end(), {"--shard", fmt::format("{}/{}", cjobs[j].shard + 1, col.shards)});
        core::Command c = Child(argv, clog(cjobs[j]));
        c.cwd = s.work;
        std::fprintf(stderr, "collecting %s: %s\n", col.names[0].c_str(), core::CommandLine(c.argv).c_str());
        return c;
      }
      const RunSpec& r = runs[j - C];
      if (k == 0) {
        fs::create_directories(r.Dir(s));
        stages[j - C] = Stages(r);
      }
      if (k >= static_cast<int>(stages[j - C].size())) return std::nullopt;
      ojson p = RunProvenance(r);
      if (!p["segments"].empty() && !p["segments"].back().contains("end")) {
        // The runner that started this segment was killed (no handler ran): close the record.
        p["segments"].back()["stopped"] = "runner killed";
        p["segments"].back()["to_step"] = CheckpointStep(r.Dir(s));
      }
      ojson seg = here;
      seg["stage"] = stages[j - C][k].first;
      seg["start"] = UtcNow();
      seg["from_step"] = CheckpointStep(r.Dir(s));
      p["segments"].push_back(seg);
      WriteProvenance(r, p);
      return Child(stages[j - C][k].second, Log(r));
    };
    pool.stage_done = [&](size_t j, int k, double seconds) -> std::string {
      if (j < C && cjobs[j].shard >= 0) {
        --shards_left[cjobs[j].c];
        return "";
      }
      if (j < C) {
        for (const auto& name : collections[cjobs[j].c].names) {
          if (!fs::exists(s.data.at(name).file))
            return fmt::format("{}: data.{}: the collect command did not write '{}'", s.file, name,
                               s.data.at(name).file);
          data_hash[name] = DataHash(name);
        }
        collected[cjobs[j].c] = true;
        return "";
      }
      const size_t i = j - C;
      const RunSpec& r = runs[i];
      ojson p = RunProvenance(r);
      ojson& seg = p["segments"].back();
      seg["end"] = UtcNow();
      seg["seconds"] = seconds;
      const int64_t step = CheckpointStep(r.Dir(s));
      seg["to_step"] = step;
      WriteProvenance(r, p);
      if (stages[i][k].first == "train" && step < r.steps)
        return fmt::format(
            "run {}: training stopped at step {} of {} (exit code 0); not evaluated, rerun to "
            "resume; see {}",
            r.id, step, r.steps, Log(r));
      if (k + 1 == static_cast<int>(stages[i].size())) {
        Publish(s, r);
        ++done;
        finished[i] = true;
        bar->Update(static_cast<int64_t>(done), "latest " + r.id);
        for (size_t q = 0; q < s.reports.size() && opt.only.empty(); ++q)
          if (!reported[q] && s.reports[q].Covers(r) && ReportReady(q, finished)) {
            // A failure here does not stop the runs; the end of the study tries the report again.
            const std::string why = Report(s.reports[q]);
            reported[q] = why.empty();
            if (!why.empty()) std::fprintf(stderr, "%s; tried again when the study ends\n", why.c_str());
          }
      }
      return "";
    };
    const core::PoolOutcome o = core::RunJobPool(C + R, s.jobs, skip, pool);
    // A stopped stage's segment: its end time, so the record shows the interruption.
    for (size_t i = 0; i < R; ++i) {
      const core::JobState js = o.states[C + i];
      if (js != core::JobState::kInterrupted && js != core::JobState::kFailed) continue;
      ojson p = RunProvenance(runs[i]);
      if (!p["segments"].empty() && !p["segments"].back().contains("end")) {
        p["segments"].back()["end"] = UtcNow();
        p["segments"].back()["to_step"] = CheckpointStep(runs[i].Dir(s));
        p["segments"].back()["stopped"] = js == core::JobState::kInterrupted ? "interrupted" : "failed";
        WriteProvenance(runs[i], p);
      }
    }
    if (bar) bar->Finish();
    if (!o.failure.empty()) {
      if (o.failed_job < C)
        throw core::CommandFailed(fmt::format("study stopped: collecting {} failed: {}; see {}",
                                              collections[cjobs[o.failed_job].c].names[0], o.failure,
                                              clog(cjobs[o.failed_job])));
      const RunSpec& r = runs[o.failed_job - C];
      throw core::CommandFailed(
          fmt::format("study stopped: run {}: {}; see its log {}", r.id, o.failure, Log(r)));
    }
    if (o.interrupted)
      throw core::CommandFailed(
          fmt::format(
              "study interrupted ({}/{} runs done{}); rerun the same command to resume", done, runs.size(),
              std::count(collected.begin(), collected.end(), false) ? ", data still being collected" : ""),
          130);
    if (collect_only) {
      std::printf("%s: the data are collected\n", s.name.c_str());
      return;
    }
    std::printf("%s: %zu/%zu runs done; light files in %s/runs\n", s.name.c_str(), done, runs.size(),
                s.publish.c_str());
    for (size_t q = 0; q < s.reports.size() && opt.only.empty(); ++q)
      if (!reported[q] && ReportReady(q, finished))
        if (const std::string why = Report(s.reports[q]); !why.empty()) throw core::CommandFailed(why);
  }

  // `harmodt report` over the published copies of the study's runs that the report covers (their
  // light files and masks-only files), so the committed report redraws from committed files.
  // Empty when the report was written; else why not.
  std::string Report(const StudySpec::Report& rp) const {
    std::vector<std::string> argv = {"report"};
    for (const RunSpec& r : runs)
      if (rp.Covers(r)) argv.push_back(r.Published(s));
    argv.insert(argv.end(), {"--out", s.publish + "/" + rp.out});
    argv.insert(argv.end(), rp.args.begin(), rp.args.end());
    core::Command c = Child(argv, s.work + "/report.log");
    c.parent_death_signal = 0;
    const int st = core::RunToEnd(c);
    if (core::StatusFailed(st))
      return fmt::format("study {}: the report {} failed ({}); see {}", s.name, rp.out,
                         core::DescribeStatus(st), s.work + "/report.log");
    std::printf("report: %s/%s/report.md\n", s.publish.c_str(), rp.out.c_str());
    return "";
  }
};

// The state of a data set for --plan: "built in", "present", or "to collect" with its shards and the
// tasks already finished in the collection's parts folder next to the file (FILE.parts/, written by
// `harmodt collect` for the first quality of its --quality list).
std::string DataState(const DataSpec& d) {
  if (d.synthetic()) return "built in";
  if (fs::exists(d.file)) return "present";
  std::string st = d.shards > 1 ? fmt::format("to collect in {} shards", d.shards) : "to collect";
  std::error_code ec;
  int parts = 0;
  for (const auto& e : fs::directory_iterator(d.file + ".parts", ec))
    parts += e.path().extension() == ".json";  // a part's report, written last: the task is done
  return parts ? st + fmt::format(" ({} done so far)", core::Count(parts, "task")) : st;
}

void PrintPlan(const StudySpec& s, const std::vector<RunSpec>& runs) {
  std::printf("study %s (%s)\n  work    %s\n  publish %s\n  blas %s, %d jobs x %d threads, nice %d\n",
              s.name.c_str(), s.file.c_str(), s.work.c_str(), s.publish.c_str(), s.blas.c_str(), s.jobs,
              s.threads, s.nice);
  for (const auto& [name, d] : s.data)
    std::printf(
        "data %-10s %s %s\n", name.c_str(), DataState(d).c_str(),
        d.synthetic() ? fmt::format("({} synthetic tasks)", d.synthetic_tasks).c_str() : d.file.c_str());
  std::map<std::string, int> counts;
  std::set<std::string> prints;
  for (const RunSpec& r : runs) {
    const RunState st = StateOf(s, r);
    ++counts[st.state];
    for (const auto& f : Fingerprints(r.Dir(s))) prints.insert(f);
    for (const auto& f : Fingerprints(r.Published(s))) prints.insert(f);
    std::printf("%-8s %-44s %s\n", st.state.c_str(), r.id.c_str(), st.detail.c_str());
  }
  std::printf("%zu runs: %d done, %d partial, %d todo\n", runs.size(), counts["done"], counts["partial"],
              counts["todo"]);
  std::string fp;
  for (const auto& f : prints) fp += (fp.empty() ? "" : ", ") + f;
  std::printf("numerics fingerprints recorded: %s\n", fp.empty() ? "none yet" : fp.c_str());
}

}  // namespace

void RunStudy(const std::string& file, const StudyOptions& opt) {
  const StudySpec s = LoadStudy(file);
  std::vector<RunSpec> runs;
  for (RunSpec& r : ExpandRuns(s))
    if (opt.only.empty() || r.id.find(opt.only) != std::string::npos) runs.push_back(std::move(r));
  HARMODT_REQUIRE(!runs.empty(), "--only '{}': no run of {} matches", opt.only, file);
  if (opt.plan) {
    PrintPlan(s, runs);
    return;
  }
  fs::create_directories(s.work);
  fs::create_directories(s.publish);
  core::FolderLock lock(s.work);  // one runner per study
  Runner runner{s, opt, opt.exe.empty() ? core::SelfExe() : opt.exe, runs, ojson(), {}};
  runner.here = runner.Probe();
  runner.CheckFingerprints();
  std::fprintf(stderr, "study %s: build %s%s, %s kernels, %d threads, numerics fingerprint %s\n",
               s.name.c_str(), runner.here["build"].value("commit", "?").substr(0, 12).c_str(),
               runner.here["build"].value("dirty", false) ? " (dirty)" : "",
               runner.here.value("blas", "?").c_str(), s.threads,
               runner.here.value("fingerprint", "?").c_str());
  runner.Run(opt.data_only);
}

}  // namespace harmodt::study
