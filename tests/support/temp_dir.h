// Test helper: a fresh scratch folder under GoogleTest's temp dir (anything left there by an earlier
// run is removed first).
#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace harmodt::testing {

enum class Create { kNo, kYes };

// <TempDir>/<Suite.Test>/<name>, emptied; created when `create` is kYes (otherwise absent, for
// commands that must create it themselves). The running test's name scopes the folder, so tests run
// in parallel (ctest -j) never share one.
inline std::string FreshTempDir(const std::string& name, Create create = Create::kNo) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string scope = info ? std::string(info->test_suite_name()) + "." + info->name() : "harmodt";
  const auto d = std::filesystem::path(::testing::TempDir()) / scope / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d.parent_path());  // the test's scope folder
  if (create == Create::kYes) std::filesystem::create_directories(d);
  return d.string();
}

}  // namespace harmodt::testing
