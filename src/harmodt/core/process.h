// Child processes, written once: starting a program with its output in a log, describing how it
// ended, forwarding Ctrl-C / SIGTERM, and a pool that runs jobs of several commands N at a time
// (the sweep and study runners, the --nproc launcher and the isolated reader build on these).
#pragma once
#include <sys/types.h>

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace harmodt::core {

// How a waitpid status ended, in words: "exit code 3", "killed by signal 9 (Killed)".
std::string DescribeStatus(int status);
// The status as a shell would report it: the exit code, or 128 + the signal.
int ExitCodeOf(int status);
// True unless the process exited with code 0.
bool StatusFailed(int status);

// `s` quoted for a POSIX shell when it holds characters outside a safe set.
std::string ShellQuote(const std::string& s);
// argv as one shell line (each argument quoted where needed).
std::string CommandLine(const std::vector<std::string>& argv);
// The path of this executable (children of the runners run it).
std::string SelfExe();

// One program to start. argv[0] is a path (no PATH search).
struct Command {
  std::vector<std::string> argv;
  std::string log;  // stdout and stderr appended here after a "$ command" line; empty: inherited
  std::string cwd;  // working folder of the child; empty: the caller's
  std::vector<std::string> setenv;    // "NAME=VALUE" set in the child
  std::vector<std::string> unsetenv;  // NAME removed from the child's environment
  int nice = 0;                       // added to the child's niceness (0: none)
  // Signal sent to the child when this process dies (prctl PR_SET_PDEATHSIG); 0: none. The runners
  // use SIGINT, so that a killed runner's trainings checkpoint and stop instead of running on.
  int parent_death_signal = 0;
};

// Starts `c` and returns its pid. Throws CommandFailed when the log cannot be opened or fork fails.
// An exec failure shows in the log (or on stderr) and as exit code 127.
pid_t Spawn(const Command& c);

// Starts `c` and waits for it (through EINTR); returns its waitpid status.
int RunToEnd(const Command& c);

// While alive, SIGINT and SIGTERM set a flag instead of ending the process (no SA_RESTART, so a
// blocking waitpid returns EINTR); the previous handlers come back on destruction. One at a time.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
  // The signal that arrived (SIGINT or SIGTERM), or 0.
  static int Received();
};

enum class JobState { kPending, kRunning, kDone, kFailed, kInterrupted };
// "pending", "running", "done", "failed", "interrupted".
const char* JobStateName(JobState s);

// A pool of jobs, each a sequence of commands run one after another, `slots` jobs at a time.
struct JobPool {
  // The command of stage `stage` (0, 1, ...) of job `job`, or nullopt when the job is complete.
  // Called when a slot is free (stage 0) and each time a stage exits with code 0.
  std::function<std::optional<Command>(size_t job, int stage)> next;
  // Optional: stage `stage` of `job` exited with code 0 after `seconds`. A non-empty return is a
  // failure of the job (the pool stops as for a failed command, with this as its message).
  std::function<std::string(size_t job, int stage, double seconds)> stage_done;
  // Optional: called with every job's state after each change (to rewrite a status file).
  std::function<void(const std::vector<JobState>&)> changed;
  // Optional: whether pending job `job` may start now (its inputs are there). A free slot takes the
  // first pending job, in order, that is ready; absent, every job is.
  std::function<bool(size_t job)> ready;
};

struct PoolOutcome {
  std::vector<JobState> states;
  // The first failure: "`CMD` (job J, stage S) exit code 1"; empty when none failed.
  std::string failure;
  size_t failed_job = 0;
  int failed_stage = 0;
  bool interrupted = false;  // SIGINT/SIGTERM arrived: running jobs were stopped with SIGINT
};

// Runs jobs [0, n) except those with skip[j] (already done), in order (among those ready),
// `slots` at a time. When nothing runs and no pending job is ready, the pool ends and those jobs
// stay kPending. A failed command (exit code other than 0, or a signal) stops the pool: no job
// starts after it, the running ones get SIGINT (a training checkpoints and exits) and are waited
// for; so does Ctrl-C / SIGTERM.
// A job stopped that way is kInterrupted, never kDone, even when its command then exits with 0.
PoolOutcome RunJobPool(size_t n, int slots, const std::vector<bool>& skip, const JobPool& pool);

}  // namespace harmodt::core
