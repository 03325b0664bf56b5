#include "harmodt/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "harmodt/core/error.h"

namespace harmodt::core {

namespace {

// fsync of a file or folder by path; false when it cannot be opened or synced.
bool SyncPath(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

}  // namespace

void WritePathAtomic(const std::string& path, const std::function<void(const std::string&)>& write) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    write(tmp);
    // On disk before the rename makes it visible, so a power loss leaves the old file or the new one.
    HARMODT_REQUIRE(SyncPath(tmp, O_RDONLY), "cannot sync '{}' to disk: {}", tmp, std::strerror(errno));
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
  // The rename itself is durable once the folder's entry is synced.
  const std::string folder = std::filesystem::path(path).parent_path().string();
  SyncPath(folder.empty() ? "." : folder, O_RDONLY | O_DIRECTORY);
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
