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
#include <vector>

#include "harmodt/core/error.h"
#include "harmodt/core/process.h"

namespace harmodt::dist {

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
  constexpr int kMaxRanks = 1024;
  HARMODT_REQUIRE(nproc >= 1 && nproc <= kMaxRanks, "--nproc {}: expected 1 to {}", nproc, kMaxRanks);
  const char* port_env = std::getenv("MASTER_PORT");
  const std::string port = port_env && *port_env ? port_env : std::to_string(FreePort());
  core::Command c;
  c.argv = {core::SelfExe()};
  c.argv.insert(c.argv.end(), args.begin(), args.end());
  c.parent_death_signal = SIGTERM;  // a killed launcher does not leave ranks waiting in a collective
  core::InterruptScope interrupt;   // Ctrl-C and SIGTERM are passed on to every rank
  std::vector<pid_t> pids;
  auto signal_all = [&](int sig, const std::vector<bool>* done) {
    for (size_t r = 0; r < pids.size(); ++r)
      if (!done || !(*done)[r]) ::kill(pids[r], sig);
  };
  std::string pid_list;
  for (int r = 0; r < nproc; ++r) {
    c.setenv = {"RANK=" + std::to_string(r),
                "LOCAL_RANK=" + std::to_string(r),
                "WORLD_SIZE=" + std::to_string(nproc),
                "LOCAL_WORLD_SIZE=" + std::to_string(nproc),
                "MASTER_ADDR=127.0.0.1",
                "MASTER_PORT=" + port};
    try {
      pids.push_back(core::Spawn(c));
    } catch (const core::CommandFailed&) {
      signal_all(SIGTERM, nullptr);
      throw;
    }
    pid_list += (r ? " " : "") + std::to_string(pids.back());
  }
  std::fprintf(stderr, "harmodt: started %d ranks on 127.0.0.1:%s (pids %s)\n", nproc, port.c_str(),
               pid_list.c_str());

  std::vector<int> status(nproc, 0);
  std::vector<bool> done(nproc, false);
  int left = nproc, forwarded = 0;
  bool failing = false;
  auto deadline = std::chrono::steady_clock::time_point::max();
  while (left > 0) {
    if (const int sig = core::InterruptScope::Received(); sig && sig != forwarded) {
      signal_all(sig, &done);
      forwarded = sig;
    }
    int st = 0;
    const pid_t pid = waitpid(-1, &st, failing ? WNOHANG : 0);
    if (pid < 0 && errno == EINTR) continue;
    if (pid < 0) break;  // no children left
    if (pid == 0) {      // failing: the others get a grace period, then SIGKILL
      if (std::chrono::steady_clock::now() > deadline) {
        signal_all(SIGKILL, &done);
        deadline = std::chrono::steady_clock::time_point::max();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    for (int r = 0; r < nproc; ++r) {
      if (pids[r] != pid) continue;
      done[r] = true, status[r] = st, --left;
      if (core::StatusFailed(st) && !failing) {  // stop the others: they would wait in a collective
        failing = true;
        std::fprintf(stderr, "harmodt: rank %d (pid %d) %s %s; stopping the other ranks\n", r,
                     static_cast<int>(pid), WIFSIGNALED(st) ? "was" : "ended with",
                     core::DescribeStatus(st).c_str());
        signal_all(SIGTERM, &done);
        deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      }
    }
  }
  // The job's code: the first rank that failed on its own (a signal first: a killed rank is the
  // cause, the others' errors are its consequence).
  int code = 0;
  for (int pass = 0; pass < 2 && code == 0; ++pass)
    for (int r = 0; r < nproc && code == 0; ++r)
      if (core::StatusFailed(status[r]) &&
          (pass == 1 || (WIFSIGNALED(status[r]) && WTERMSIG(status[r]) != SIGTERM)))
        code = core::ExitCodeOf(status[r]);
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
