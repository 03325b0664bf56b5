#include "harmodt/core/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <regex>
#include <string>

#include "harmodt/core/error.h"

namespace harmodt::core {

FolderLock::FolderLock(const std::string& dir) {
  const std::string path = dir + "/.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  HARMODT_REQUIRE(fd_ >= 0, "cannot open lock file '{}': {}", path, std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    const std::string holder = n > 0 ? std::string(buf, static_cast<size_t>(n)) : "unknown";
    ::close(fd_);
    fd_ = -1;
    FailUsage("run folder '{}' is in use by another trainer (pid {}); wait for it or use another --out", dir,
              holder);
  }
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size()))
    FailUsage("cannot write lock file '{}': {}", path, std::strerror(errno));
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock; the file stays (removing it would race)
}

int RemoveStaleTemporaries(const std::string& dir) {
  static const std::regex kTemp(R"(.+\.tmp\.[0-9]+)");
  int n = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (!e.is_regular_file() || !std::regex_match(e.path().filename().string(), kTemp)) continue;
    n += std::filesystem::remove(e.path(), ec) ? 1 : 0;
  }
  return n;
}

}  // namespace harmodt::core
