// Errors: UsageError is bad input (a file, key or flag the user gave); the CLI maps it to exit
// code 2. CommandFailed is work that ran and failed (e.g. a child process of a sweep), with its exit
// code. Anything else that escapes is a bug and exits 1.
#pragma once
#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace harmodt::core {

// Bad input from the user: a file, config key, flag or value. `what()` names it.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& msg) : std::runtime_error(msg) {}
};

// Work that was started failed (not a bug, not bad input); the CLI exits with `code()`.
class CommandFailed : public std::runtime_error {
 public:
  explicit CommandFailed(const std::string& msg, int code = 1) : std::runtime_error(msg), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

template <typename... Args>
[[noreturn]] void FailUsage(fmt::format_string<Args...> f, Args&&... args) {
  throw UsageError(fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace harmodt::core

// Checks user-facing input; on failure throws UsageError with the formatted message.
#define HARMODT_REQUIRE(cond, ...)                        \
  do {                                                    \
    if (!(cond)) ::harmodt::core::FailUsage(__VA_ARGS__); \
  } while (0)
