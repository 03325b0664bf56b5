// The progress bar: state under a mutex, drawn by Update, by a ticker thread on a terminal and by
// PrintAboveProgress after other output.
#include "harmodt/core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

namespace harmodt::core {
namespace {

constexpr double kMinRedrawS = 0.1;              // at most 10 draws a second
constexpr std::chrono::milliseconds kTick{500};  // at least 2 draws a second on a terminal
std::mutex g_active_mu;                          // guards g_active
Progress* g_active = nullptr;                    // the bar on the terminal now

}  // namespace

Progress::Progress(std::string label, int64_t total, double log_every_s, int tty)
    : label_(std::move(label)),
      total_(total),
      log_every_s_(log_every_s),
      tty_(tty < 0 ? ::isatty(2) != 0 : tty != 0) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
  if (!tty_) return;
  {
    std::lock_guard<std::mutex> g(g_active_mu);
    g_active = this;
  }
  ticker_ = std::thread([this] { Tick(); });
}

Progress::~Progress() { Finish(); }

void Progress::Tick() {
  std::unique_lock<std::mutex> l(mu_);
  while (!stop_) {
    if (wake_.wait_for(l, kTick, [this] { return stop_; })) break;
    Draw(false);
  }
}

std::string Progress::FormatDuration(double s) {
  if (s < 0 || s != s) return "?";
  if (s < 60) return fmt::format("{:.1f}s", s);
  int64_t t = static_cast<int64_t>(s + 0.5);
  if (t < 3600) return fmt::format("{}m{:02d}s", t / 60, static_cast<int>(t % 60));
  return fmt::format("{}h{:02d}m", t / 3600, static_cast<int>((t % 3600) / 60));
}

void Progress::Update(int64_t done, const std::string& metrics) {
  std::lock_guard<std::mutex> l(mu_);
  if (finished_) return;
  if (start_done_ < 0) start_done_ = done;
  done_ = done;
  if (!metrics.empty()) metrics_ = metrics;
  const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_draw_).count();
  if (since >= (tty_ ? kMinRedrawS : log_every_s_)) Draw(false);
}

void Progress::Finish() {
  {
    std::lock_guard<std::mutex> l(mu_);
    if (finished_) return;
    finished_ = stop_ = true;
  }
  wake_.notify_all();
  if (ticker_.joinable()) ticker_.join();
  {
    std::lock_guard<std::mutex> g(g_active_mu);
    if (g_active == this) g_active = nullptr;
  }
  std::lock_guard<std::mutex> l(mu_);
  Draw(true);
}

std::string Progress::FormatRate(double per_second) {
  if (per_second > 0 && per_second < 0.1) return FormatDuration(1.0 / per_second) + " each";
  return fmt::format("{:.1f}/s", per_second);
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
  return fmt::format("{} [{}] {}/{} {} {} {}{}{}", label_, bar, done_, total_, FormatRate(rate),
                     final ? "took" : "ETA", FormatDuration(final ? elapsed : eta),
                     metrics_.empty() ? "" : "  ", metrics_);
}

void Progress::Draw(bool final) {
  last_draw_ = std::chrono::steady_clock::now();
  const std::string line = Line(final);
  if (tty_)
    std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final ? "\n" : "");
  else
    std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

void PrintAboveProgress(std::FILE* out, const std::string& text) {
  std::lock_guard<std::mutex> g(g_active_mu);
  Progress* bar = g_active;
  std::unique_lock<std::mutex> l;
  if (bar) {
    l = std::unique_lock<std::mutex>(bar->mu_);
    std::fputs("\r\033[K", stderr);  // the bar's line, emptied for the text
    std::fflush(stderr);
  }
  std::fprintf(out, "%s\n", text.c_str());
  std::fflush(out);
  if (bar && !bar->finished_) bar->Draw(false);
}

}  // namespace harmodt::core
