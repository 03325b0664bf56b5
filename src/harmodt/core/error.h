// Errors: UsageError is bad input (a file, key or flag the user gave); the CLI maps it to exit
// code 2. Anything else that escapes is a bug and exits 1.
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
