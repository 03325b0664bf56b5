// The files of a training run's folder and its metrics.jsonl log: every record the trainer writes
// goes through MetricsLog, which also keeps the loss window, the throughput and the progress bar.
#pragma once
#include <chrono>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "harmodt/core/progress.h"

namespace harmodt::train {

struct RunFiles {
  explicit RunFiles(const std::string& dir);
  std::string dir, checkpoint, metrics, eval_history, config;
  std::string best_checkpoint;  // the weights of the best periodic evaluation (checkpoint.best)
  // Drops the log lines written after `step` (a run resumes from its checkpoint at `step`).
  void TruncateAfter(int64_t step) const;
  // Removes the logs (and best checkpoint) of an earlier, abandoned run (a fresh start without a
  // checkpoint).
  void RemoveLogs() const;
};

class MetricsLog {
 public:
  // Appends to `path` (empty: writes nothing, e.g. on ranks other than 0). `bar_label` empty: no
  // progress bar (tests, --quiet); otherwise a bar to `total`. `tasks_per_iter` B > 1 adds the
  // throughput in task-iterations per second (iterations x B) to the records and the bar.
  MetricsLog(const std::string& path, const std::string& bar_label, int64_t total, int64_t step,
             int tasks_per_iter = 1);

  void Write(const nlohmann::json& record);
  void AddLoss(double loss) { loss_sum_ += loss, ++loss_n_; }
  // The periodic evaluation's suite mean at step t (also shown on the bar).
  void Eval(int64_t t, double mean);
  // The train record at step t: mean loss since the last one, learning rate and iterations per
  // second; redraws the bar and flushes.
  void Train(int64_t t, int task, double lr);
  // A train record of other terms than the action loss (MTIQL's losses): `terms` (each a mean since
  // the last record) with the step, the task and iterations per second; the bar shows `bar_text`.
  void Terms(int64_t t, int task, nlohmann::json terms, const std::string& bar_text);
  // The bar's count after every iteration, so it moves on time between records.
  void Step(int64_t t) {
    if (bar_) bar_->Update(t);
  }
  void Flush() { out_.flush(); }
  void Finish();

 private:
  std::ofstream out_;
  std::optional<core::Progress> bar_;
  double loss_sum_ = 0;
  int64_t loss_n_ = 0;
  int64_t last_step_;
  std::chrono::steady_clock::time_point last_time_;
  std::string eval_note_;
  int tasks_per_iter_ = 1;
};

}  // namespace harmodt::train
