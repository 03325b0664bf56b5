// fork + pipe + poll: the child runs fn and writes one record to the pipe: a tag byte, the length
// of the rest (8 bytes, little-endian) and the rest (fn's result, or the error message); the parent
// waits for the whole record (or the pipe's end, or the deadline) and then reaps the child.
#include "harmodt/core/isolated.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "harmodt/core/error.h"
#include "harmodt/core/process.h"

namespace harmodt::core {
namespace {

constexpr char kOk = 'O', kUsage = 'U', kOther = 'E';

// Child side: default actions for the fatal signals (a handler the caller installed must not run
// in the child), no core dump, and death with the parent. Only async-signal-safe calls.
void PrepareChild(pid_t parent) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigset_t fatal;
  sigemptyset(&fatal);
  for (int s : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP, SIGSYS, SIGPIPE}) {
    ::sigaction(s, &dfl, nullptr);
    sigaddset(&fatal, s);
  }
  ::pthread_sigmask(SIG_UNBLOCK, &fatal, nullptr);
}

void WriteAll(int fd, const std::string& s) {
  size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<size_t>(n);
  }
}

constexpr size_t kHead = 9;  // tag + length

[[noreturn]] void RunChild(const std::function<std::string()>& fn, int fd, pid_t parent) {
  PrepareChild(parent);
  char tag = kOk;
  std::string body;
  try {
    body = fn();
  } catch (const UsageError& e) {
    tag = kUsage, body = e.what();
  } catch (const std::exception& e) {
    tag = kOther, body = e.what();
  } catch (...) {
    tag = kOther, body = "an exception that is not a std::exception";
  }
  char head[kHead] = {tag};
  for (int i = 0; i < 8; ++i)
    head[1 + i] = static_cast<char>((static_cast<uint64_t>(body.size()) >> (8 * i)) & 0xff);
  WriteAll(fd, std::string(head, kHead));
  WriteAll(fd, body);
  ::_exit(0);
}

// Length of the record's body once its head has arrived.
uint64_t BodyLength(const std::string& record) {
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i)
    n |= static_cast<uint64_t>(static_cast<unsigned char>(record[1 + i])) << (8 * i);
  return n;
}

bool Complete(const std::string& record) {
  return record.size() >= kHead && record.size() - kHead == BodyLength(record);
}


}  // namespace

IsolatedOutcome RunIsolated(const std::function<void()>& fn, double timeout_s) {
  return RunIsolated(std::function<std::string()>([&] {
                       fn();
                       return std::string();
                     }),
                     timeout_s);
}

IsolatedOutcome RunIsolated(const std::function<std::string()>& fn, double timeout_s) {
  using Clock = std::chrono::steady_clock;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t parent = ::getpid();
  const auto t0 = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    RunChild(fn, fds[1], parent);
  }
  ::close(fds[1]);
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    throw std::runtime_error(std::string("fork: ") + std::strerror(err));
  }

  // Read until the record's terminator, the pipe's end (the child died) or the deadline.
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(std::max(0.0, timeout_s)));
  std::string record;
  bool timed_out = false;
  while (!Complete(record)) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1 << 30)));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;  // re-check the deadline
    char buf[1 << 16];
    const ssize_t n = r < 0 ? -1 : ::read(fds[0], buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // end of pipe: the child exited or died
    const bool had_head = record.size() >= kHead;
    record.append(buf, static_cast<size_t>(n));
    // One allocation for a large result (each newly touched page costs a fault).
    if (!had_head && record.size() >= kHead && BodyLength(record) < (uint64_t{1} << 36))
      record.reserve(kHead + static_cast<size_t>(BodyLength(record)));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  pid_t w;
  do {
    w = ::waitpid(pid, &status, 0);
  } while (w < 0 && errno == EINTR);

  IsolatedOutcome out;
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (timed_out) {
    out.kind = IsolatedOutcome::Kind::kTimedOut;
    return out;
  }
  if (Complete(record)) {
    (record[0] == kOk ? out.payload : out.message) = record.substr(kHead);
    out.kind = record[0] == kOk      ? IsolatedOutcome::Kind::kOk
               : record[0] == kUsage ? IsolatedOutcome::Kind::kUsageError
                                     : IsolatedOutcome::Kind::kOtherError;
    return out;
  }
  out.kind = IsolatedOutcome::Kind::kCrashed;
  out.message = w == pid ? DescribeStatus(status) : "an unknown status (the child could not be reaped)";
  return out;
}

}  // namespace harmodt::core
