// The progress line carries the bar, the counts, the ETA and the latest metrics; on a terminal (a
// pseudo-terminal here) the bar moves on time and other output never lands on its line.
#include "harmodt/core/progress.h"

#include <gtest/gtest.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/cli.h"
#include "support/temp_dir.h"

namespace harmodt::core {
namespace {

// Runs `args` with the harmodt binary on a pseudo-terminal; everything it wrote (stdout and stderr).
// Empty with *ok false when no pseudo-terminal can be opened.
std::string RunOnTerminal(const std::string& args, bool* ok, int* code) {
  const char* bin = std::getenv("HARMODT_BIN");
  const std::string cmd = std::string(bin ? bin : "build/harmodt") + " " + args;
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  if (pid < 0) {
    *ok = false;
    return "";
  }
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(master, buf, sizeof buf)) > 0;) out.append(buf, static_cast<size_t>(n));
  close(master);
  int status = 0;
  waitpid(pid, &status, 0);
  *ok = true;
  *code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

// The lines as a terminal shows them: what follows the last carriage return, without the
// clear-to-end-of-line sequence.
std::vector<std::string> ShownLines(const std::string& out) {
  std::vector<std::string> lines;
  std::istringstream in(out);
  for (std::string l; std::getline(in, l);) {
    while (!l.empty() && l.back() == '\r') l.pop_back();
    l = l.substr(l.rfind('\r') == std::string::npos ? 0 : l.rfind('\r') + 1);
    for (size_t at; (at = l.find("\033[K")) != std::string::npos;) l.erase(at, 3);
    lines.push_back(l);
  }
  return lines;
}

TEST(Progress, SlowRatesShowTheTimePerUnit) {
  // A study lands a run every half hour: "0.0/s" would say nothing, the time per run does.
  EXPECT_EQ(Progress::FormatRate(12.34), "12.3/s");
  EXPECT_EQ(Progress::FormatRate(0.1), "0.1/s");
  EXPECT_EQ(Progress::FormatRate(1.0 / 2100.0), "35m00s each");
  EXPECT_EQ(Progress::FormatRate(1.0 / 20.0), "20.0s each");
  EXPECT_EQ(Progress::FormatRate(0.0), "0.0/s");  // nothing done since the start
}

TEST(Progress, LineShowsCountsEtaAndTheMetrics) {
  Progress p("train harmodt-f", 200, /*log_every_s=*/1e9);
  p.Update(0);
  p.Update(50, "loss 0.1234 lr 3.00e-04 eval 0.500");
  const std::string line = p.Line(false);
  EXPECT_EQ(line.rfind("train harmodt-f [######..................] 50/200 ", 0), 0u) << line;
  EXPECT_NE(line.find(" ETA "), std::string::npos) << line;
  // The metrics end the line, after two spaces (they were dropped once by a short format string).
  const std::string tail = "  loss 0.1234 lr 3.00e-04 eval 0.500";
  ASSERT_GE(line.size(), tail.size());
  EXPECT_EQ(line.substr(line.size() - tail.size()), tail) << line;
  EXPECT_NE(p.Line(true).find(" took "), std::string::npos);
  Progress bare("collect", 10, 1e9);
  bare.Update(3);
  EXPECT_NE(bare.Line(false).back(), ' ')
      << "no trailing spaces without metrics: '" << bare.Line(false) << "'";
}

TEST(Progress, FormatDuration) {
  EXPECT_EQ(Progress::FormatDuration(12.34), "12.3s");
  EXPECT_EQ(Progress::FormatDuration(185), "3m05s");
  EXPECT_EQ(Progress::FormatDuration(3720), "1h02m");
  EXPECT_EQ(Progress::FormatDuration(-1), "?");
}

TEST(ProgressOnTerminal, TrainBarMovesBetweenLogRecords) {
  bool ok = false;
  int code = -1;
  const std::string dir = harmodt::testing::FreshTempDir("run");
  const std::string out = RunOnTerminal(
      "train --data synthetic --threads 1 --steps 1500 --set model.preset=tiny "
      "--set model.context=4 --set train.log_every=1500 --out " +
          dir,
      &ok, &code);
  if (!ok) GTEST_SKIP() << "no pseudo-terminal";
  ASSERT_EQ(code, 0) << out;
  // Counts drawn in place (after a carriage return) other than 0 and the only log step, 1500.
  const std::regex count(R"(\r\x1b\[Ktrain harmodt-f \[[#.]+\] (\d+)/1500 )");
  int between = 0;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), count); it != std::sregex_iterator(); ++it) {
    const int n = std::stoi((*it)[1]);
    between += n > 0 && n < 1500;
  }
  EXPECT_GE(between, 1) << out;
  EXPECT_NE(out.find("1500/1500"), std::string::npos) << out;
}

TEST(ProgressOnTerminal, CollectRowsStartTheirLineWithALegend) {
  bool ok = false;
  int code = -1;
  const std::string dir = harmodt::testing::FreshTempDir("collect", harmodt::testing::Create::kYes);
  const std::string out = RunOnTerminal(
      "collect --env cheetah-vel --collector scripted --tasks vel-05,vel-30 "
      "--episodes-per-task 4 --prompt-episodes 1 --quality expert --out " +
          dir + "/d.h5",
      &ok, &code);
  if (!ok) GTEST_SKIP() << "no pseudo-terminal";
  ASSERT_EQ(code, 0) << out;
  int rows = 0;
  bool legend = false;
  const std::regex row(R"(vel-(05|30) +4 +-?[0-9])");  // task, episodes, 1st_return
  for (const std::string& l : ShownLines(out)) {
    legend = legend || l.rfind("1st_* / 2nd_*:", 0) == 0;
    std::smatch m;
    if (!std::regex_search(l, m, row)) continue;
    EXPECT_EQ(m.position(0), 0) << "a table row behind other text: '" << l << "'";
    ++rows;
  }
  EXPECT_EQ(rows, 2) << out;
  EXPECT_TRUE(legend) << out;
}

TEST(ProgressOnTerminal, EvalBarSaysHowFarTheRunningEpisodesAre) {
  // The episodes of a wave all end at its last step, so the bar's text says the running episodes'
  // step: "0 of 20 episodes done" alone would stand still until the end.
  const std::string dir = harmodt::testing::FreshTempDir("eval", harmodt::testing::Create::kYes);
  auto r = harmodt::testing::RunCli(
      "collect --env cheetah-dir --collector scripted --quality near-optimal "
      "--episodes-per-task 2 --seed 0 --threads 1 --quiet --out " +
      dir + "/d.h5");
  ASSERT_EQ(r.code, 0) << r.out;
  r = harmodt::testing::RunCli("train --data " + dir +
                               "/d.h5 --method prompt-dt --steps 2 --threads 1 --quiet "
                               "--set model.preset=tiny --set model.context=4 --out " +
                               dir + "/run");
  ASSERT_EQ(r.code, 0) << r.out;
  bool ok = false;
  int code = -1;
  const std::string out = RunOnTerminal("eval " + dir + "/run --episodes 10 --threads 1", &ok, &code);
  if (!ok) GTEST_SKIP() << "no pseudo-terminal";
  ASSERT_EQ(code, 0) << out;
  const std::regex running(R"(0 of 20 episodes done, 20 at step (\d+) of 200)");
  int between = 0;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), running); it != std::sregex_iterator(); ++it) {
    const int t = std::stoi((*it)[1]);
    between += t > 0 && t < 200;
  }
  EXPECT_GE(between, 1) << out;
}

TEST(Progress, TickerRedrawsWithoutUpdates) {
  // The terminal form, drawn into a pipe: with no Update for 1.2 s the ticker still draws the line.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const int saved = dup(2);
  dup2(fds[1], 2);
  {
    Progress p("wait", 10, 1e9, /*tty=*/1);
    p.Update(3);
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  }
  dup2(saved, 2);
  close(saved);
  close(fds[1]);
  std::string drawn;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) drawn.append(buf, static_cast<size_t>(n));
  close(fds[0]);
  int redraws = 0;
  for (size_t at = 0; (at = drawn.find("3/10 0.0/s ETA", at)) != std::string::npos; ++at) ++redraws;
  EXPECT_GE(redraws, 2) << drawn;
  EXPECT_NE(drawn.find(" took "), std::string::npos) << drawn;
}

}  // namespace
}  // namespace harmodt::core
