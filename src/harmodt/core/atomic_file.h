// Atomic file writes: content goes to "<path>.tmp.<pid>", is flushed and fsync'ed, then renamed
// over `path` and the folder fsync'ed, so a reader never sees a half-written file, an interrupted
// writer leaves the old one, and a power loss leaves one of the two. An interrupted writer's
// temporary is removed by the next trainer of the folder (core/folder_lock.h).
#pragma once
#include <functional>
#include <iosfwd>
#include <string>

namespace harmodt::core {

// Calls `write` with a stream on a temporary file next to `path`, then renames it to `path`.
// On any exception the temporary is removed and the exception propagates.
void WriteFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write);

// Same for writers that need a file name (e.g. libhdf5): `write(tmp_path)` must create tmp_path.
void WritePathAtomic(const std::string& path, const std::function<void(const std::string&)>& write);

}  // namespace harmodt::core
