// An exclusive lock on a folder (flock on DIR/.lock), held for the lifetime of the object: a
// second writer of the same run folder (another process, or another trainer in this one) is
// refused with a UsageError naming the holder's pid. The kernel drops the lock when the holder
// exits, even after kill -9, so a stale .lock file never blocks a later run.
#pragma once
#include <string>

namespace harmodt::core {

class FolderLock {
 public:
  // Takes the lock of `dir` (which must exist); UsageError when another holder has it.
  explicit FolderLock(const std::string& dir);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

// Removes the temporary files that an interrupted atomic write leaves in `dir`
// ("NAME.tmp.PID", core/atomic_file.h); call it while holding the folder's lock. Returns how
// many were removed.
int RemoveStaleTemporaries(const std::string& dir);

}  // namespace harmodt::core
