// Runs a function in a forked child process with a time limit, so that a crash or an endless
// loop inside a third-party library (libhdf5 on corrupted metadata) cannot take the caller down.
// The child has its own copy of the caller's memory (and of the library's state); it reports back
// through a pipe and leaves with _exit, so no destructors, atexit handlers or stdio flushes run.
//
// Fork in a multi-threaded process: only the calling thread exists in the child. `fn` must
// therefore use only plain code and libraries without threads of their own (libhdf5, zlib, the
// allocator, C++ exceptions), never OpenMP, LibTorch or locks another thread may have held.
#pragma once
#include <functional>
#include <string>

namespace harmodt::core {

struct IsolatedOutcome {
  enum class Kind {
    kOk,          // fn returned; `payload` is what it returned
    kUsageError,  // fn threw core::UsageError; `message` is its what()
    kOtherError,  // fn threw another std::exception (or something else); `message` says what
    kCrashed,     // the child died without reporting (a signal, or an exit inside fn)
    kTimedOut,    // no result within the limit; the child was killed
  };
  Kind kind = Kind::kOk;
  std::string message;  // for kCrashed: core::DescribeStatus, e.g. "killed by signal 11 (Segmentation fault)"
  std::string payload;  // kOk: fn's result (bytes, sent back through the pipe)
  double seconds = 0;   // wall time until the outcome was known
};

// Calls `fn` in a child process and waits at most `timeout_s` seconds for it. Throws
// std::runtime_error only if the child cannot be started (fork or pipe failed).
IsolatedOutcome RunIsolated(const std::function<void()>& fn, double timeout_s);
// The same for a function whose result (any bytes) comes back as the outcome's payload.
IsolatedOutcome RunIsolated(const std::function<std::string()>& fn, double timeout_s);

}  // namespace harmodt::core
