#include "harmodt/core/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "harmodt/core/error.h"

namespace harmodt::core {

void WritePathAtomic(const std::string& path, const std::function<void(const std::string&)>& write) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    FailUsage("cannot write '{}': {}", path, ec.message());
  }
}

void WriteFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  WritePathAtomic(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    HARMODT_REQUIRE(out.good(), "cannot open '{}' for writing", tmp);
    write(out);
    out.flush();
    HARMODT_REQUIRE(out.good(), "write to '{}' failed (disk full?)", tmp);
  });
}

}  // namespace harmodt::core
