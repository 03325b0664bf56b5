// A progress bar for long work: done/total, rate, ETA and the latest metrics, on one line.
// On a terminal it redraws in place on time, from a ticker thread at least twice a second (so the
// rate and ETA move even between updates) and at most 10 times a second; other output goes through
// PrintAboveProgress, which clears the bar's line first. Otherwise (logs, CI) it prints a plain
// line every `log_every_s` seconds and at the end.
#pragma once
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

namespace harmodt::core {

class Progress {
 public:
  // `label` prefixes the line; `total` is the number of units (steps, episodes). `tty` < 0: whether
  // stderr is a terminal; 0 or 1 force the plain or the redrawn form (tests).
  Progress(std::string label, int64_t total, double log_every_s = 10.0, int tty = -1);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Sets the absolute amount done and, when not empty, the metrics text shown after the bar.
  void Update(int64_t done, const std::string& metrics = "");
  // Prints the final line (called by the destructor if not called).
  void Finish();

  // Formats seconds as "1h02m", "3m05s" or "12.3s".
  static std::string FormatDuration(double seconds);
  // The rate of units per second as shown: "12.5/s", or for fewer than 0.1 per second (a study's
  // runs, say) the time per unit, "35m00s each"; 0 (nothing done yet) is "0.0/s".
  static std::string FormatRate(double per_second);
  // The line as drawn now: "label [####....] done/total rate/s ETA 1m02s  metrics" ("took" when final).
  std::string Line(bool final) const;

 private:
  friend void PrintAboveProgress(std::FILE* out, const std::string& text);
  void Draw(bool final);  // with mu_ held
  void Tick();

  std::string label_;
  int64_t total_;
  int64_t start_done_ = -1;
  int64_t done_ = 0;
  std::string metrics_;
  double log_every_s_;
  bool tty_;
  bool finished_ = false, stop_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
  mutable std::mutex mu_;
  std::condition_variable wake_;
  std::thread ticker_;  // terminal only
};

// Writes `text` and a newline to `out` (stdout, stderr): with a bar on the terminal, its line is
// cleared first and the bar drawn again below, so a table row never lands on the bar's line.
void PrintAboveProgress(std::FILE* out, const std::string& text);

}  // namespace harmodt::core
