// fork/exec with the child's log, working folder, environment and niceness set between the two;
// waitpid statuses in words; a flag-setting SIGINT/SIGTERM handler; and the job pool.
#include "harmodt/core/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "harmodt/core/error.h"

extern char** environ;

namespace harmodt::core {

std::string DescribeStatus(int status) {
  if (WIFSIGNALED(status))
    return "killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  return "status " + std::to_string(status);
}

int ExitCodeOf(int status) { return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status); }

bool StatusFailed(int status) { return !WIFEXITED(status) || WEXITSTATUS(status) != 0; }

std::string ShellQuote(const std::string& s) {
  bool safe = !s.empty();
  for (char c : s)
    safe = safe && (std::isalnum(static_cast<unsigned char>(c)) || std::strchr("_./=,:+@%-", c));
  if (safe) return s;
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::string CommandLine(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + ShellQuote(a);
  return s;
}

std::string SelfExe() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("/proc/self/exe") : p.string();
}

pid_t Spawn(const Command& c) {
  HARMODT_REQUIRE(!c.argv.empty(), "Spawn: empty command");
  int fd = -1;
  if (!c.log.empty()) {
    std::ofstream(c.log, std::ios::app) << "$ " << CommandLine(c.argv) << "\n";
    fd = ::open(c.log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) throw CommandFailed("cannot open the log '" + c.log + "' (" + std::strerror(errno) + ")");
  }
  // Everything the child needs is built before fork: after it, only async-signal-safe calls.
  std::vector<char*> argv;
  for (const auto& s : c.argv) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    const std::string name = kv.substr(0, kv.find('='));
    const auto named = [&](const std::string& x) { return x.substr(0, x.find('=')) == name; };
    if (std::none_of(c.unsetenv.begin(), c.unsetenv.end(), named) &&
        std::none_of(c.setenv.begin(), c.setenv.end(), named))
      env_strings.push_back(kv);
  }
  for (const auto& kv : c.setenv)
    if (kv.find('=') != std::string::npos) env_strings.push_back(kv);
  std::vector<char*> envp;
  for (const auto& s : env_strings) envp.push_back(const_cast<char*>(s.c_str()));
  envp.push_back(nullptr);
  const pid_t parent = ::getpid();
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (c.parent_death_signal) {
      ::prctl(PR_SET_PDEATHSIG, c.parent_death_signal);
      if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
    }
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    ::sigaction(SIGINT, &dfl, nullptr);
    ::sigaction(SIGTERM, &dfl, nullptr);
    if (fd >= 0) ::dup2(fd, 1), ::dup2(fd, 2);
    if (!c.cwd.empty() && ::chdir(c.cwd.c_str()) != 0) {
      const char msg[] = "harmodt: cannot enter the working folder\n";
      (void)!::write(2, msg, sizeof(msg) - 1);
      ::_exit(127);
    }
    if (c.nice) (void)!::nice(c.nice);
    ::execve(argv[0], argv.data(), envp.data());
    const char msg[] = "harmodt: exec failed\n";
    (void)!::write(2, msg, sizeof(msg) - 1);
    ::_exit(127);
  }
  const int err = errno;
  if (fd >= 0) ::close(fd);
  if (pid < 0) throw CommandFailed(std::string("fork failed: ") + std::strerror(err));
  return pid;
}

int RunToEnd(const Command& c) {
  const pid_t pid = Spawn(c);
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  return st;
}

namespace {

volatile sig_atomic_t g_received = 0;
bool g_scope_alive = false;
struct sigaction g_old_int, g_old_term;

}  // namespace

InterruptScope::InterruptScope() {
  HARMODT_REQUIRE(!g_scope_alive, "InterruptScope: one at a time");
  g_scope_alive = true;
  g_received = 0;
  struct sigaction sa {};
  sa.sa_handler = [](int sig) { g_received = sig; };
  sigemptyset(&sa.sa_mask);  // no SA_RESTART: waitpid returns EINTR
  ::sigaction(SIGINT, &sa, &g_old_int);
  ::sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptScope::~InterruptScope() {
  ::sigaction(SIGINT, &g_old_int, nullptr);
  ::sigaction(SIGTERM, &g_old_term, nullptr);
  g_scope_alive = false;
}

int InterruptScope::Received() { return g_received; }

const char* JobStateName(JobState s) {
  static const char* kNames[] = {"pending", "running", "done", "failed", "interrupted"};
  return kNames[static_cast<int>(s)];
}

PoolOutcome RunJobPool(size_t n, int slots, const std::vector<bool>& skip, const JobPool& pool) {
  HARMODT_REQUIRE(slots >= 1, "job pool: slots must be >= 1 (got {})", slots);
  using Clock = std::chrono::steady_clock;
  struct Running {
    size_t job;
    int stage;
    pid_t pid;
    std::string line;
    Clock::time_point start;
  };
  PoolOutcome out;
  out.states.assign(n, JobState::kPending);
  for (size_t j = 0; j < n && j < skip.size(); ++j)
    if (skip[j]) out.states[j] = JobState::kDone;
  auto changed = [&] {
    if (pool.changed) pool.changed(out.states);
  };
  InterruptScope interrupt;
  std::vector<Running> running;
  bool stopping = false;
  auto stop_all = [&] {
    if (stopping) return;
    stopping = true;
    for (const auto& r : running) ::kill(r.pid, SIGINT);  // a training checkpoints and exits
  };
  auto start = [&](size_t job, int stage) -> bool {  // false: the job has no such stage
    std::optional<Command> c = pool.next(job, stage);
    if (!c) return false;
    running.push_back({job, stage, Spawn(*c), CommandLine(c->argv), Clock::now()});
    return true;
  };
  // The first pending job, in order, that may start now; n when none.
  auto next_ready = [&]() -> size_t {
    for (size_t j = 0; j < n; ++j)
      if (out.states[j] == JobState::kPending && (!pool.ready || pool.ready(j))) return j;
    return n;
  };
  for (;;) {
    // A signal that came outside waitpid (while a callback ran a command of its own, say).
    if (!stopping && InterruptScope::Received()) {
      out.interrupted = true;
      stop_all();
    }
    for (size_t j; !stopping && running.size() < static_cast<size_t>(slots) && (j = next_ready()) < n;) {
      if (start(j, 0)) {
        out.states[j] = JobState::kRunning;
      } else {
        out.states[j] = JobState::kDone;  // nothing to run
      }
      changed();
    }
    if (running.empty()) break;
    int st = 0;
    const pid_t pid = ::waitpid(-1, &st, 0);
    if (pid < 0) {
      if (errno != EINTR) throw CommandFailed(std::string("waitpid: ") + std::strerror(errno));
      if (InterruptScope::Received()) {
        out.interrupted = true;
        stop_all();
      }
      continue;
    }
    auto it = std::find_if(running.begin(), running.end(), [&](const Running& r) { return r.pid == pid; });
    if (it == running.end()) continue;  // not one of ours
    const Running r = *it;
    running.erase(it);
    const double seconds = std::chrono::duration<double>(Clock::now() - r.start).count();
    if (StatusFailed(st) && !stopping) {
      out.states[r.job] = JobState::kFailed;
      out.failure = "`" + r.line + "` " + DescribeStatus(st);
      out.failed_job = r.job, out.failed_stage = r.stage;
      stop_all();
    } else if (stopping) {
      out.states[r.job] = JobState::kInterrupted;
    } else if (const std::string err = pool.stage_done ? pool.stage_done(r.job, r.stage, seconds) : "";
               !err.empty()) {
      out.states[r.job] = JobState::kFailed;
      out.failure = err;
      out.failed_job = r.job, out.failed_stage = r.stage;
      stop_all();
    } else if (!start(r.job, r.stage + 1)) {
      out.states[r.job] = JobState::kDone;
    }
    changed();
  }
  if (InterruptScope::Received()) out.interrupted = true;
  return out;
}

}  // namespace harmodt::core
