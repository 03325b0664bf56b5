#include "harmodt/core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace harmodt::core {

Progress::Progress(std::string label, int64_t total, double log_every_s)
    : label_(std::move(label)), total_(total), log_every_s_(log_every_s), tty_(::isatty(2) != 0) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { Finish(); }

std::string Progress::FormatDuration(double s) {
  if (s < 0 || s != s) return "?";
  if (s < 60) return fmt::format("{:.1f}s", s);
  int64_t t = static_cast<int64_t>(s + 0.5);
  if (t < 3600) return fmt::format("{}m{:02d}s", t / 60, static_cast<int>(t % 60));
  return fmt::format("{}h{:02d}m", t / 3600, static_cast<int>((t % 3600) / 60));
}

void Progress::Update(int64_t done, const std::string& metrics) {
  if (start_done_ < 0) start_done_ = done;
  done_ = done;
  if (!metrics.empty()) metrics_ = metrics;
  auto now = std::chrono::steady_clock::now();
  double since = std::chrono::duration<double>(now - last_draw_).count();
  if ((tty_ && since >= 0.1) || (!tty_ && since >= log_every_s_)) {
    last_draw_ = now;
    Draw(false);
  }
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  Draw(true);
}

std::string Progress::Line(bool final) const {
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  int64_t advanced = done_ - (start_done_ < 0 ? done_ : start_done_);
  double rate = elapsed > 0 ? advanced / elapsed : 0.0;
  double eta = rate > 0 ? (total_ - done_) / rate : -1;
  double frac = total_ > 0 ? static_cast<double>(done_) / total_ : 1.0;
  constexpr int kWidth = 24;
  int filled = static_cast<int>(frac * kWidth + 0.5);
  std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '.');
  return fmt::format("{} [{}] {}/{} {:.1f}/s {} {}{}{}", label_, bar, done_, total_, rate,
                     final ? "took" : "ETA", FormatDuration(final ? elapsed : eta),
                     metrics_.empty() ? "" : "  ", metrics_);
}

void Progress::Draw(bool final) {
  const std::string line = Line(final);
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

}  // namespace harmodt::core
