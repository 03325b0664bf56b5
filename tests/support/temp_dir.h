// Test helper: a fresh scratch folder under GoogleTest's temp dir (anything left there by an earlier
// run is removed first).
#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace harmodt::testing {

enum class Create { kNo, kYes };

// <TempDir>/<name>, emptied; created when `create` is kYes (otherwise absent, for commands that
// must create it themselves).
inline std::string FreshTempDir(const std::string& name, Create create = Create::kNo) {
  const auto d = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove_all(d);
  if (create == Create::kYes) std::filesystem::create_directories(d);
  return d.string();
}

}  // namespace harmodt::testing
