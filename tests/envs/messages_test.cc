// Messages for unknown environment names: the families (not every one-task mt50/<task> form), and the
// tasks of the family given.
#include <gtest/gtest.h>

#include <string>

#include "harmodt/core/error.h"
#include "harmodt/envs/env.h"

namespace harmodt::envs {
namespace {

std::string MessageOf(const std::string& name) {
  try {
    FindFamily(name);
  } catch (const core::UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(EnvMessages, UnknownFamilyListsTheFamiliesOnly) {
  const std::string m = MessageOf("nope");
  EXPECT_NE(m.find("unknown environment family 'nope'"), std::string::npos) << m;
  for (const char* f : {"cheetah-vel", "ant-dir", "mt10", "mt50"})
    EXPECT_NE(m.find(f), std::string::npos) << m;
  EXPECT_EQ(m.find("mt50/reach"), std::string::npos) << m;
  EXPECT_NE(m.find("mt50/TASK"), std::string::npos) << m;
  EXPECT_LT(m.size(), 200u) << m;
}

TEST(EnvMessages, UnknownTaskListsThatFamilysTasks) {
  const std::string m = MessageOf("cheetah-vel/vel-99");
  EXPECT_NE(m.find("family 'cheetah-vel' has no task 'vel-99'"), std::string::npos) << m;
  EXPECT_NE(m.find("vel-03"), std::string::npos) << m;
  EXPECT_EQ(m.find("mt10"), std::string::npos) << m;
  const std::string mt = MessageOf("mt50/drawer-opne");
  EXPECT_NE(mt.find("no task 'drawer-opne'"), std::string::npos) << mt;
  EXPECT_NE(mt.find("drawer-open"), std::string::npos) << mt;
}

}  // namespace
}  // namespace harmodt::envs
