// A study declared in one JSON file (results/<study>/study.json): its data, its methods with their
// tied overrides, seeds, budget, evaluations, job slots, threads and pinned BLAS kernel set. `Plan`
// lists every run and its state; `RunStudy` collects the data, then trains and evaluates every run
// as child processes of the harmodt binary, N at a time, resumable after a kill at any point, and
// publishes each finished run's light files with its provenance.json. docs/study.md has the format.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace harmodt::study {

// One data set: a file in the work folder (or an absolute path), made by a collect command.
struct DataSpec {
  std::string file;                  // relative to the work folder, or absolute; "synthetic": built in
  std::vector<std::string> collect;  // `harmodt collect` arguments (run in the work folder); empty: given
  int synthetic_tasks = 0;           // for "synthetic": `harmodt train --synthetic-tasks`
  // Processes the collection's tasks are split over (`harmodt collect --shard K/N`, each a job of
  // the pool), then one run of the command itself (with --resume) writes the data from their parts.
  int shards = 1;
  bool synthetic() const { return file == "synthetic"; }
};

// One method entry: a harmodt method and the overrides that go with it (one entry, never split).
struct MethodEntry {
  std::string method;
  std::vector<std::string> sets;
  // Keys among `sets` that make the entry a point on an ablation axis of the report: each run gets
  // RUN/sweep_point.json with the entry's values of them (AxisPoint), as a `harmodt sweep` run does.
  std::vector<std::string> axis;
};

// One evaluation of a finished training: `harmodt eval RUN ARGS --out RUN/OUT`.
struct EvalSpec {
  std::string out = "eval.json";
  std::vector<std::string> args;     // "{data:NAME}" becomes NAME's absolute path
  std::vector<std::string> methods;  // method entries it applies to (empty: all)
};

// Methods x seeds on one data set, with the group's own training settings on top of the study's.
struct GroupSpec {
  std::string name;
  std::string data;
  std::vector<std::string> methods;  // method entry names
  std::vector<int64_t> seeds;
  int64_t steps = -1;             // -1: the study's
  std::vector<std::string> sets;  // after the study's train sets
  // The run folder under the work and publish folders, with {data}, {method} (the entry's name) and
  // {seed}: "{data}/{method}/s{seed}" unless a study's committed layout differs.
  std::string run_dir = "{data}/{method}/s{seed}";
};

struct RunSpec;

struct StudySpec {
  std::string file;              // the study file itself
  std::string name;              // "study"
  std::string work;              // absolute: heavy files (datasets, checkpoints, logs)
  std::string publish;           // absolute: light files (results/<study>/)
  std::string blas = "default";  // OPENBLAS_CORETYPE for every child; "default": OpenBLAS's own choice
  int jobs = 1, threads = 1, nice = 0;
  std::map<std::string, DataSpec> data;
  std::map<std::string, MethodEntry> methods;
  int64_t steps = 0;
  std::vector<std::string> train_sets;
  std::vector<EvalSpec> evals;
  std::vector<GroupSpec> groups;
  // "reports": [{"out": FOLDER, "data": [NAMES], "methods": [ENTRIES], "args": [...]}]: once every
  // run is done, each runs `harmodt report` over the runs it covers (those of the data sets and
  // method entries named; all when absent) into PUBLISH/FOLDER.
  struct Report {
    std::string out;
    std::vector<std::string> data;
    std::vector<std::string> methods;  // method entry names
    std::vector<std::string> args;
    bool Covers(const RunSpec& r) const;
  };
  std::vector<Report> reports;
};

// Reads and checks a study file: every key known, every method, data and config override valid
// (as `harmodt train` would see it), no run twice. UsageError naming the file and the key.
StudySpec LoadStudy(const std::string& path);

// One run of the study: WORK/<id> and PUBLISH/runs/<id>.
struct RunSpec {
  std::string id;  // the group's run_dir pattern filled in: "<data>/<method entry>/s<seed>" by default
  std::string group, data, entry;
  int64_t seed = 0, steps = 0;
  MethodEntry method;
  std::vector<std::string> sets;  // the study's, the group's, then the method entry's
  std::string Dir(const StudySpec& s) const { return s.work + "/" + id; }
  std::string Published(const StudySpec& s) const { return s.publish + "/runs/" + id; }
};

// Every run, in the order they start: group by group, seed by seed, method by method.
std::vector<RunSpec> ExpandRuns(const StudySpec& s);

// A run's state: done (every evaluation written; published), partial (a checkpoint, or a finished
// training not yet evaluated) or todo (nothing yet). `detail` says how far it is.
struct RunState {
  std::string state;   // "done", "partial", "todo"
  std::string detail;  // "step 3000/100000", "trained, 1 of 2 evaluations", "published"
  int64_t step = 0;    // the checkpoint's step (0: none)
};
RunState StateOf(const StudySpec& s, const RunSpec& r);

struct StudyOptions {
  bool plan = false;                  // --plan: list the runs and their states, touch nothing
  bool allow_mixed_numerics = false;  // --allow-mixed-numerics: add runs whose fingerprint differs
  bool data_only = false;             // --data-only: collect the data, then stop
  std::string only;                   // --only: run ids containing this text
  std::string exe;                    // the harmodt binary the children run (empty: this one)
};

// --plan prints the plan and returns. Otherwise: the data, then every run not done; exit 130 on
// Ctrl-C (rerun to resume), CommandFailed (exit 1) naming the run's log when a child fails, and
// UsageError (exit 2) when the numerics fingerprint differs from the study's runs'.
void RunStudy(const std::string& file, const StudyOptions& opt);

}  // namespace harmodt::study
