#include "harmodt/dist/launch.h"

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

#include "harmodt/core/error.h"

namespace harmodt::dist {
namespace {

// The ranks' pids, for the signal handler that passes Ctrl-C and SIGTERM on to them.
constexpr int kMaxRanks = 1024;
volatile sig_atomic_t g_count = 0;
pid_t g_pids[kMaxRanks];

void Forward(int sig) {
  for (int r = 0; r < g_count; ++r)
    if (g_pids[r] > 0) kill(g_pids[r], sig);
}

std::string Describe(int status) {
  if (WIFSIGNALED(status))
    return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) +
           ")";
  return "exited with code " + std::to_string(WEXITSTATUS(status));
}

int ExitCode(int status) { return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status); }

bool Failed(int status) { return WIFSIGNALED(status) || WEXITSTATUS(status) != 0; }

}  // namespace

int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  HARMODT_REQUIRE(fd >= 0, "--nproc: cannot open a socket to find a free port ({})", std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
                  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0;
  close(fd);
  HARMODT_REQUIRE(ok, "--nproc: cannot find a free port on 127.0.0.1 ({}); set MASTER_PORT",
                  std::strerror(errno));
  return ntohs(a.sin_port);
}

int LaunchLocal(int nproc, const std::vector<std::string>& args) {
  HARMODT_REQUIRE(nproc >= 1 && nproc <= kMaxRanks, "--nproc {}: expected 1 to {}", nproc, kMaxRanks);
  const char* port_env = std::getenv("MASTER_PORT");
  const std::string port = port_env && *port_env ? port_env : std::to_string(FreePort());
  std::vector<char*> argv;
  static const char kSelf[] = "/proc/self/exe";
  argv.push_back(const_cast<char*>(kSelf));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);

  std::fflush(nullptr);
  std::string pids;
  for (int r = 0; r < nproc; ++r) {
    const pid_t pid = fork();
    if (pid < 0) {
      Forward(SIGTERM);
      throw core::CommandFailed(std::string("--nproc: fork failed: ") + std::strerror(errno));
    }
    if (pid == 0) {
      signal(SIGINT, SIG_DFL);
      signal(SIGTERM, SIG_DFL);
      setenv("RANK", std::to_string(r).c_str(), 1);
      setenv("LOCAL_RANK", std::to_string(r).c_str(), 1);
      setenv("WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      setenv("LOCAL_WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      setenv("MASTER_ADDR", "127.0.0.1", 1);
      setenv("MASTER_PORT", port.c_str(), 1);
      execv(kSelf, argv.data());
      std::fprintf(stderr, "harmodt: rank %d: exec failed: %s\n", r, std::strerror(errno));
      _exit(127);
    }
    g_pids[r] = pid;
    g_count = r + 1;
    pids += (r ? " " : "") + std::to_string(pid);
  }
  std::fprintf(stderr, "harmodt: started %d ranks on 127.0.0.1:%s (pids %s)\n", nproc, port.c_str(),
               pids.c_str());
  struct sigaction sa {};
  sa.sa_handler = Forward;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);

  std::vector<int> status(nproc, 0);
  std::vector<bool> done(nproc, false);
  int left = nproc;
  bool failing = false;
  auto deadline = std::chrono::steady_clock::time_point::max();
  while (left > 0) {
    int st = 0;
    const pid_t pid = waitpid(-1, &st, failing ? WNOHANG : 0);
    if (pid < 0 && errno == EINTR) continue;
    if (pid < 0) break;  // no children left
    if (pid == 0) {      // failing: the others get a grace period, then SIGKILL
      if (std::chrono::steady_clock::now() > deadline) {
        for (int r = 0; r < nproc; ++r)
          if (!done[r]) kill(g_pids[r], SIGKILL);
        deadline = std::chrono::steady_clock::time_point::max();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    for (int r = 0; r < nproc; ++r) {
      if (g_pids[r] != pid) continue;
      done[r] = true, status[r] = st, --left;
      if (Failed(st) && !failing) {  // stop the others: they would wait in a collective
        failing = true;
        std::fprintf(stderr, "harmodt: rank %d (pid %d) %s; stopping the other ranks\n", r,
                     static_cast<int>(pid), Describe(st).c_str());
        for (int q = 0; q < nproc; ++q)
          if (!done[q]) kill(g_pids[q], SIGTERM);
        deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      }
    }
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  g_count = 0;
  // The job's code: the first rank that failed on its own (a signal first: a killed rank is the
  // cause, the others' errors are its consequence).
  int code = 0;
  for (int pass = 0; pass < 2 && code == 0; ++pass)
    for (int r = 0; r < nproc && code == 0; ++r)
      if (Failed(status[r]) && (pass == 1 || (WIFSIGNALED(status[r]) && WTERMSIG(status[r]) != SIGTERM)))
        code = ExitCode(status[r]);
  return code;
}

bool LaunchIfAsked(int nproc, bool launched, int world) {
  HARMODT_REQUIRE(!launched || nproc == 1 || nproc == world,
                  "--nproc {} disagrees with WORLD_SIZE={} (a launcher started this process)", nproc, world);
  if (nproc <= 1 || launched) return false;
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> argv;
  for (std::string a; std::getline(in, a, '\0');) argv.push_back(a);
  std::vector<std::string> args;  // without the program name and --nproc N / --nproc=N
  for (size_t i = 1; i < argv.size(); ++i) {
    if (argv[i] == "--nproc") {
      ++i;
      continue;
    }
    if (argv[i].rfind("--nproc=", 0) != 0) args.push_back(argv[i]);
  }
  const int code = LaunchLocal(nproc, args);
  if (code != 0) throw core::CommandFailed("--nproc " + std::to_string(nproc) + ": the job failed", code);
  return true;
}

}  // namespace harmodt::dist
