// core/process: statuses in words, shell quoting, Spawn's log, folder and environment, and the job
// pool's order, skips, stages, failure handling and Ctrl-C, with /bin/sh as the child.
#include "harmodt/core/process.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "support/temp_dir.h"

namespace harmodt::core {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::stringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}

int Wait(pid_t pid) {
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0) {
  }
  return st;
}

Command Sh(const std::string& script, const std::string& log = "") {
  Command c;
  c.argv = {"/bin/sh", "-c", script};
  c.log = log;
  return c;
}

TEST(Process, DescribesStatusesAndQuotes) {
  EXPECT_EQ(DescribeStatus(Wait(Spawn(Sh("exit 3")))), "exit code 3");
  const int killed = Wait(Spawn(Sh("kill -9 $$")));
  EXPECT_EQ(DescribeStatus(killed).rfind("killed by signal 9", 0), 0u) << DescribeStatus(killed);
  EXPECT_EQ(ExitCodeOf(killed), 137);
  EXPECT_TRUE(StatusFailed(killed));
  EXPECT_FALSE(StatusFailed(Wait(Spawn(Sh("true")))));
  EXPECT_EQ(ShellQuote("a/b=c,d"), "a/b=c,d");
  EXPECT_EQ(ShellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(CommandLine({"x", "a b"}), "x 'a b'");
}

TEST(Process, SpawnSetsLogFolderAndEnvironment) {
  const std::string dir = testing::FreshTempDir("process_spawn");
  fs::create_directories(dir);
  ::setenv("HARMODT_PROCESS_TEST_DROP", "1", 1);
  Command c =
      Sh("pwd; echo \"v=$HARMODT_PROCESS_TEST_V drop=${HARMODT_PROCESS_TEST_DROP:-none}\"", dir + "/log");
  c.cwd = dir;
  c.setenv = {"HARMODT_PROCESS_TEST_V=42"};
  c.unsetenv = {"HARMODT_PROCESS_TEST_DROP"};
  EXPECT_FALSE(StatusFailed(Wait(Spawn(c))));
  const std::string log = Slurp(dir + "/log");
  EXPECT_EQ(log.rfind("$ /bin/sh -c ", 0), 0u) << log;  // the command line first
  EXPECT_NE(log.find(fs::canonical(dir).string() + "\n"), std::string::npos) << log;
  EXPECT_NE(log.find("v=42 drop=none\n"), std::string::npos) << log;
  ::unsetenv("HARMODT_PROCESS_TEST_DROP");
}

TEST(Process, PoolRunsStagesInOrderAndSkipsDoneJobs) {
  const std::string dir = testing::FreshTempDir("process_pool");
  fs::create_directories(dir);
  JobPool pool;
  std::vector<std::string> done_stages;
  pool.next = [&](size_t j, int stage) -> std::optional<Command> {
    if (stage >= 2) return std::nullopt;
    return Sh("echo " + std::to_string(j) + "." + std::to_string(stage) + " >> " + dir + "/order");
  };
  pool.stage_done = [&](size_t j, int stage, double) {
    done_stages.push_back(std::to_string(j) + "." + std::to_string(stage));
    return std::string();
  };
  const PoolOutcome o = RunJobPool(3, 1, {false, true, false}, pool);
  EXPECT_TRUE(o.failure.empty());
  EXPECT_FALSE(o.interrupted);
  EXPECT_EQ(o.states, (std::vector<JobState>{JobState::kDone, JobState::kDone, JobState::kDone}));
  EXPECT_EQ(Slurp(dir + "/order"), "0.0\n0.1\n2.0\n2.1\n");  // job 1 skipped, one slot: in order
  EXPECT_EQ(done_stages, (std::vector<std::string>{"0.0", "0.1", "2.0", "2.1"}));
}

TEST(Process, AFailedCommandStopsThePoolAndInterruptsTheOthers) {
  const std::string dir = testing::FreshTempDir("process_fail");
  fs::create_directories(dir);
  JobPool pool;
  // Job 0 runs until it gets SIGINT (then writes a mark); job 1 fails at once; job 2 never starts.
  pool.next = [&](size_t j, int stage) -> std::optional<Command> {
    if (stage > 0) return std::nullopt;
    if (j == 0)
      return Sh("trap 'echo stopped > " + dir + "/mark; exit 0' INT; while true; do sleep 0.05; done");
    if (j == 1) return Sh("sleep 0.3; exit 4");
    return Sh("touch " + dir + "/started2");
  };
  const PoolOutcome o = RunJobPool(3, 2, {}, pool);
  EXPECT_EQ(o.states[0], JobState::kInterrupted);  // exit 0 after SIGINT is not done
  EXPECT_EQ(o.states[1], JobState::kFailed);
  EXPECT_EQ(o.states[2], JobState::kPending);
  EXPECT_EQ(o.failed_job, 1u);
  EXPECT_NE(o.failure.find("exit code 4"), std::string::npos) << o.failure;
  EXPECT_EQ(Slurp(dir + "/mark"), "stopped\n");
  EXPECT_FALSE(fs::exists(dir + "/started2"));
}

TEST(Process, AStageCheckCanFailTheJob) {
  JobPool pool;
  pool.next = [&](size_t, int stage) -> std::optional<Command> {
    if (stage > 1) return std::nullopt;
    return Sh("true");
  };
  pool.stage_done = [&](size_t, int stage, double) { return stage == 0 ? std::string("not finished") : ""; };
  const PoolOutcome o = RunJobPool(1, 1, {}, pool);
  EXPECT_EQ(o.states[0], JobState::kFailed);
  EXPECT_EQ(o.failure, "not finished");
  EXPECT_EQ(o.failed_stage, 0);
}

TEST(Process, CtrlCStopsThePoolAndItsChildren) {
  const std::string dir = testing::FreshTempDir("process_int");
  fs::create_directories(dir);
  JobPool pool;
  pool.next = [&](size_t j, int stage) -> std::optional<Command> {
    if (stage > 0) return std::nullopt;
    return Sh("trap 'echo " + std::to_string(j) + " >> " + dir +
              "/marks; exit 0' INT; while true; do sleep 0.05; done");
  };
  const pthread_t waiter = ::pthread_self();  // the signal must interrupt the pool's waitpid
  std::thread ctrl_c([waiter] {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    ::pthread_kill(waiter, SIGINT);
  });
  const PoolOutcome o = RunJobPool(3, 2, {}, pool);
  ctrl_c.join();
  EXPECT_TRUE(o.interrupted);
  EXPECT_EQ(o.states,
            (std::vector<JobState>{JobState::kInterrupted, JobState::kInterrupted, JobState::kPending}));
  const std::string marks = Slurp(dir + "/marks");
  EXPECT_NE(marks.find("0\n"), std::string::npos) << marks;
  EXPECT_NE(marks.find("1\n"), std::string::npos) << marks;
}

// A job that is not ready waits, and a free slot goes to the next ready job in order: job 1 needs
// job 0, so job 2 starts before it. A job that can never become ready is left pending.
TEST(Process, AJobThatIsNotReadyWaitsAndTheNextReadyOneTakesTheSlot) {
  const std::string dir = testing::FreshTempDir("process_ready");
  fs::create_directories(dir);
  std::vector<bool> done(4);
  JobPool pool;
  pool.next = [&](size_t j, int stage) -> std::optional<Command> {
    if (stage > 0) return std::nullopt;
    return Sh("echo start " + std::to_string(j) + " >> " + dir + "/marks" + (j == 0 ? "; sleep 0.3" : "") +
              "; echo end " + std::to_string(j) + " >> " + dir + "/marks");
  };
  pool.stage_done = [&](size_t j, int, double) -> std::string {
    done[j] = true;
    return "";
  };
  pool.ready = [&](size_t j) { return j == 1 ? bool(done[0]) : j != 3; };
  const PoolOutcome o = RunJobPool(4, 2, {}, pool);
  EXPECT_FALSE(o.interrupted);
  EXPECT_TRUE(o.failure.empty());
  EXPECT_EQ(o.states,
            (std::vector<JobState>{JobState::kDone, JobState::kDone, JobState::kDone, JobState::kPending}));
  const std::string marks = Slurp(dir + "/marks");
  EXPECT_LT(marks.find("start 2"), marks.find("start 1")) << marks;
  EXPECT_LT(marks.find("end 0"), marks.find("start 1")) << marks;
  EXPECT_EQ(marks.find("start 3"), std::string::npos) << marks;
}

// A signal that arrives while the pool is not in waitpid (here: inside a stage callback, as when the
// study runner writes a report there) still stops the pool before it starts anything else.
TEST(Process, ASignalOutsideTheWaitStopsThePool) {
  JobPool pool;
  pool.next = [&](size_t, int stage) -> std::optional<Command> {
    if (stage > 0) return std::nullopt;
    return Sh("true");
  };
  pool.stage_done = [&](size_t j, int, double) -> std::string {
    if (j == 0) ::raise(SIGTERM);
    return "";
  };
  const PoolOutcome o = RunJobPool(3, 1, {}, pool);
  EXPECT_TRUE(o.interrupted);
  EXPECT_EQ(o.states[1], JobState::kPending);
  EXPECT_EQ(o.states[2], JobState::kPending);
}

}  // namespace
}  // namespace harmodt::core
