// A progress bar for long work: done/total, rate, ETA and the latest metrics, on one line.
// On a terminal it redraws in place (at most 10 times a second); otherwise (logs, CI) it prints a
// plain line every `log_every_s` seconds and at the end.
#pragma once
#include <chrono>
#include <cstdint>
#include <string>

namespace harmodt::core {

class Progress {
 public:
  // `label` prefixes the line; `total` is the number of units (steps, episodes).
  Progress(std::string label, int64_t total, double log_every_s = 10.0);
  ~Progress();

  // Sets the absolute amount done and the metrics text shown after the bar.
  void Update(int64_t done, const std::string& metrics = "");
  // Prints the final line (called by the destructor if not called).
  void Finish();

  // Formats seconds as "1h02m", "3m05s" or "12.3s".
  static std::string FormatDuration(double seconds);
  // The line as drawn now: "label [####....] done/total rate/s ETA 1m02s  metrics" ("took" when final).
  std::string Line(bool final) const;

 private:
  void Draw(bool final);

  std::string label_;
  int64_t total_;
  int64_t start_done_ = -1;
  int64_t done_ = 0;
  std::string metrics_;
  double log_every_s_;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace harmodt::core
