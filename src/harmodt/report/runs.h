// What the report reads from a run folder: config.json (method, data, masks.sparsity, seed, preset),
// eval.json (suite means per split, quality), metrics.jsonl (loss, harmony), eval_history.jsonl
// (periodic evaluation) and sweep_point.json (the grid point of a `harmodt sweep` run). Torch-free;
// task masks are handed in by the caller as packed bit rows.
#pragma once
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace harmodt::report {

using Curve = std::vector<std::pair<double, double>>;  // (step, value)

// Which evaluation of a run a table or comparison reads.
enum class Evaluation {
  kFinal,  // eval.json: the final checkpoint, with the final evaluation's episodes
  kBest,   // the best periodic evaluation (eval.json best_over_training): chosen after the fact
  kLate,   // per task, the mean of the last kLateEvaluations periodic evaluations (eval_history.jsonl):
           // several checkpoints, so less swayed by one checkpoint's luck, and not chosen after the fact
};
inline constexpr int kLateEvaluations = 3;
// "final", "best periodic", "last 3 periodic".
std::string EvaluationName(Evaluation e);

// A run's task masks: one packed row of `entries` bits per task.
struct MaskRows {
  std::vector<std::string> task_names;
  int64_t entries = 0;
  std::vector<std::vector<uint64_t>> rows;  // [N][ceil(entries / 64)]
};

struct RunInfo {
  std::string dir, name;  // name: folder base name
  std::string data;       // config.json's dataset path
  std::string method, suite, quality, preset;
  // The mask form of a masked run where it is not the default: the pruning-score form of a
  // HarmoDT-F/M/S run other than the paper's ("score=normalized") and the masked set other than
  // every block tensor ("scope=block_weights"), joined by ", "; empty otherwise. Such runs are their
  // own rows in the tables.
  std::string variant;
  int64_t seed = 0;
  int64_t planned_steps = 0;  // config.json train.steps (0: not given)
  double sparsity = 0;
  bool masked = false;
  nlohmann::json eval;              // eval.json (null when absent), or the file named by eval_file
  std::string eval_file;            // the file `eval` came from ("" when absent)
  Curve loss, harmony, eval_curve;  // from metrics.jsonl / eval_history.jsonl
  // The train-split periodic evaluations of eval_history.jsonl, per task, in file order.
  std::vector<std::map<std::string, double>> history_tasks;
  // Every other numeric "masks/..." metric of metrics.jsonl by key (mask-update diagnostics).
  std::map<std::string, Curve> mask_metrics;
  // Soft masks (harmodt-s): the last update's per-task effective density, soft share and support
  // density (masks/per_task/soft_density, soft_share, support_density of metrics.jsonl); empty
  // otherwise.
  std::vector<double> soft_density, soft_share, support_density;
  MaskRows masks;  // empty unless the caller filled it
  // sweep_point.json (harmodt sweep): the swept keys and their values as text, e.g.
  // {"masks.sparsity": "0.2"}; empty for runs outside a sweep. `sweep_grid` holds each key's values
  // in the order given to --grid (orders non-numeric values on the ablation figures).
  std::string sweep;
  std::map<std::string, std::string> sweep_point;
  std::map<std::string, std::vector<std::string>> sweep_grid;
  // config.json flattened to "group.key" -> value text (SettingText), e.g. {"masks.eta_max": "2500"}.
  std::map<std::string, std::string> settings;
  // The numerics fingerprints of provenance.json's segments (harmodt study); empty without one.
  std::vector<std::string> fingerprints;
  // Another evaluation of a run folder read before, of the same suite and quality (LoadRunEvaluations,
  // `harmodt report --eval-each`; WriteReport sets it again over the runs it keeps): its own row in
  // the tables and comparisons, but its training curves, diagnostics and masks are the first
  // evaluation's, so the figures draw them once.
  bool repeat = false;
  bool has_eval() const { return eval.is_object(); }
  // eval.json is of the final checkpoint but at an earlier step than train.steps: training stopped
  // before the end and the run was evaluated anyway. The report leaves such evaluations out.
  bool EvalUnfinished() const;
  // "k=v, k2=v2" of the sweep point ("" outside a sweep).
  std::string PointLabel() const;
  // Suite mean of `split` in eval.json, NaN when absent.
  double SuiteMean(const std::string& split) const;
  // Mean of the best periodic evaluation (eval.json best_over_training, train split), NaN when absent.
  double BestMean() const;
  // Per-task metric (success rate or mean return) of `split` in eval.json by task name.
  std::map<std::string, double> TaskMetrics(const std::string& split) const;
  // Per-task values of evaluation `e`: TaskMetrics(split) for kFinal; the train split only for the
  // periodic kinds (empty for "test"). kLate is empty when the run has fewer than kLateEvaluations
  // periodic evaluations, and holds the tasks present in all of the last ones.
  std::map<std::string, double> TaskValues(Evaluation e, const std::string& split) const;
  // The suite mean of evaluation `e`: SuiteMean, BestMean, or the mean of kLate's task values; NaN
  // when absent.
  double Mean(Evaluation e, const std::string& split) const;
  // How the evaluation conditioned unseen tasks when a trained task was chosen from their prompt
  // episode (eval.unseen_mask = prompt): "prompt-mask" or "prompt-id"; "" otherwise (the voted mask,
  // MTDT's nearest task by the goal, or no unseen task).
  std::string PromptChoice() const;
  // Whether the evaluation gave a task-id method (MTDT, MTBC, MTIQL) the nearest training task by the true
  // goal (an oracle): an evaluation with an unseen task (a task of split "test") and no prompt choice.
  // A test task that was trained on (cheetah-dir) keeps its own id and is no oracle.
  bool GoalOracle() const;
  // "method" or "method [score=...]" (and the sweep point): the row of this run in the tables; an
  // evaluation of unseen tasks adds how their task was chosen when it was not the voted mask
  // ("oracle: nearest task by true goal", "prompt-chosen id", "prompt-chosen mask").
  std::string Label() const;
};

// Reads DIR's files; UsageError naming the file when config.json is missing or unreadable (or
// sweep_point.json, when present, is not valid). The evaluation is the first of `eval_files` that
// exists in DIR (e.g. {"eval_test_f0.5.json", "eval_test.json"} for the unseen-task evaluations of
// runs whose eval.json holds the training tasks); none: has_eval() is false. A sweep run is named
// "<method>/<point>/s<seed>" after the last three parts of its folder, so that runs of one sweep get distinct
// names.
RunInfo LoadRunInfo(const std::string& dir, const std::vector<std::string>& eval_files = {"eval.json"});

// One RunInfo per file of `eval_files` found in DIR (in that order), each holding that evaluation, so
// that one run's evaluations under different conditionings (the voted and the prompt-chosen mask on
// unseen tasks) are rows of one report and pair by seed and task. All but the first are `repeat`s.
// None found: one RunInfo without an evaluation, as LoadRunInfo gives. UsageError naming DIR and the
// files when two of them give the same row label (two evaluations of one row would pair with
// themselves).
std::vector<RunInfo> LoadRunEvaluations(const std::string& dir, const std::vector<std::string>& eval_files);

// Gives runs of one suite and quality that share a name (a study's "{data}/{method}/s{seed}" folders
// are all "s0", "s1", ...) the last folders of their paths, one more at a time until no two of them
// are alike ("prompt-dt/s0", then "near/prompt-dt/s0"), so that tables and per-run figure files tell
// them apart. Other names are left as they are (the report tells suites and qualities apart itself).
// Several evaluations of one folder (LoadRunEvaluations) count as one run and keep one name.
void UniqueRunNames(std::vector<RunInfo>& runs);

// A sweep_point.json value as text: strings as they are, numbers as JSON writes them.
std::string SweepValueText(const nlohmann::json& v);
// A config.json value as text, in the form a sweep point writes it: SweepValueText, except that a
// floating-point number with an integral value loses its ".0" (2500.0 -> "2500", as `--grid` 2500).
std::string SettingText(const nlohmann::json& v);

// |a AND b| / |a OR b| and the Hamming distance between two packed rows of `entries` bits.
double Jaccard(const std::vector<uint64_t>& a, const std::vector<uint64_t>& b);
int64_t Hamming(const std::vector<uint64_t>& a, const std::vector<uint64_t>& b);

}  // namespace harmodt::report
