// Test helper: runs the harmodt binary (HARMODT_BIN, set by ctest) and captures its exit code and
// combined stdout + stderr.
#pragma once
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace harmodt::testing {

struct CliResult {
  int code;
  std::string out;
};

// `env` prefixes the command, e.g. "env -u OMP_WAIT_POLICY ".
inline CliResult RunCli(const std::string& args, const std::string& env = "") {
  const char* bin = std::getenv("HARMODT_BIN");
  const std::string cmd = env + std::string(bin ? bin : "build/harmodt") + " " + args + " 2>&1";
  CliResult r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, "popen failed: " + cmd};
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace harmodt::testing
