#include "harmodt/train/metrics_log.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/jsonl.h"

namespace harmodt::train {
namespace {

// Keeps the lines of a JSONL file with "step" <= `step`; a torn last line (a crash) is dropped.
void TruncateJsonl(const std::string& path, int64_t step) {
  if (!std::filesystem::exists(path)) return;
  std::stringstream kept;
  core::ForEachJsonLine(path, [&](const nlohmann::json& j) {
    if (j.value("step", int64_t{0}) <= step) kept << j.dump() << "\n";
  });
  core::WriteFileAtomic(path, [&](std::ostream& o) { o << kept.str(); });
}

}  // namespace

RunFiles::RunFiles(const std::string& d)
    : dir(d),
      checkpoint(d + "/checkpoint"),
      metrics(d + "/metrics.jsonl"),
      eval_history(d + "/eval_history.jsonl"),
      config(d + "/config.json"),
      best_checkpoint(d + "/checkpoint.best") {
  std::error_code ec;
  std::filesystem::create_directories(d, ec);
  HARMODT_REQUIRE(!ec && std::filesystem::is_directory(d), "--out '{}': cannot create the run folder ({})", d,
                  ec ? ec.message() : "not a directory");
}

void RunFiles::TruncateAfter(int64_t step) const {
  TruncateJsonl(metrics, step);
  TruncateJsonl(eval_history, step);
}

void RunFiles::RemoveLogs() const {
  std::remove(metrics.c_str());
  std::remove(eval_history.c_str());
  std::remove(best_checkpoint.c_str());
}

MetricsLog::MetricsLog(const std::string& path, const std::string& bar_label, int64_t total, int64_t step,
                       int tasks_per_iter)
    : last_step_(step), last_time_(std::chrono::steady_clock::now()), tasks_per_iter_(tasks_per_iter) {
  if (!path.empty()) {
    out_.open(path, std::ios::app);
    HARMODT_REQUIRE(out_.good(), "cannot write '{}'", path);
  }
  if (!bar_label.empty()) bar_.emplace(bar_label, total);
}

void MetricsLog::Write(const nlohmann::json& record) {
  if (out_.is_open()) out_ << record.dump() << "\n";
}

void MetricsLog::Eval(int64_t t, double mean) {
  Write({{"step", t}, {"eval/mean", mean}});
  eval_note_ = fmt::format(" eval {:.3f}", mean);
}

void MetricsLog::Train(int64_t t, int task, double lr) {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - last_time_).count();
  const double ips = dt > 0 ? static_cast<double>(t - last_step_) / dt : 0;
  last_time_ = now, last_step_ = t;
  const double mean_loss = loss_sum_ / static_cast<double>(std::max<int64_t>(1, loss_n_));
  nlohmann::json rec{
      {"step", t}, {"task", task}, {"train/loss", mean_loss}, {"train/lr", lr}, {"perf/it_per_s", ips}};
  std::string rate;
  if (tasks_per_iter_ > 1) {  // the job's throughput: B tasks per iteration, over all ranks
    rec["perf/task_it_per_s"] = ips * tasks_per_iter_;
    rate = fmt::format(" {:.1f} task-it/s", ips * tasks_per_iter_);
  }
  Write(rec);
  out_.flush();
  if (bar_) bar_->Update(t, fmt::format("loss {:.4f} lr {:.2e}{}{}", mean_loss, lr, rate, eval_note_));
  loss_sum_ = 0, loss_n_ = 0;
}

void MetricsLog::Terms(int64_t t, int task, nlohmann::json terms, const std::string& bar_text) {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - last_time_).count();
  const double ips = dt > 0 ? static_cast<double>(t - last_step_) / dt : 0;
  last_time_ = now, last_step_ = t;
  terms["step"] = t, terms["task"] = task, terms["perf/it_per_s"] = ips;
  Write(terms);
  out_.flush();
  if (bar_) bar_->Update(t, bar_text + eval_note_);
}

void MetricsLog::Finish() {
  out_.flush();
  if (bar_) bar_->Finish();
}

}  // namespace harmodt::train
