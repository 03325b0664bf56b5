// Tests of the HDF5 writer/reader: bit-exact round trip, task order, atomic writes, and the
// writer refusing datasets it could not read back.
#include "harmodt/data/hdf5_io.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <thread>

#include "data_test_util.h"
#include "harmodt/data/hdf5_checksum.h"

namespace harmodt::data {
namespace {

using testing::TempDir;

TEST(Hdf5Io, RoundTripIsBitExact) {
  TempDir dir;
  const Dataset ds = testing::MakeDataset(1);
  WriteHdf5(dir.File("d.h5"), ds);
  const Dataset back = ReadHdf5(dir.File("d.h5"));
  testing::ExpectSameDataset(ds, back);
  EXPECT_TRUE(std::signbit(back.tasks[0].episodes[0].obs[0]));  // -0.0 survives
}

TEST(Hdf5Io, KeepsTaskOrderAndParams) {
  TempDir dir;
  const Dataset ds = testing::MakeDataset(2);
  WriteHdf5(dir.File("d.h5"), ds);
  const Dataset back = ReadHdf5(dir.File("d.h5"));
  ASSERT_EQ(back.tasks.size(), 3u);
  EXPECT_EQ(back.tasks[0].name, "vel-2.5");
  EXPECT_EQ(back.tasks[1].name, "vel-0.5");
  EXPECT_EQ(back.tasks[2].name, "goal_7");
  EXPECT_EQ(back.tasks[1].params.at("dir"), -1.0);
  EXPECT_EQ(back.tasks[1].prompts.size(), 2u);
  EXPECT_TRUE(back.tasks[0].prompts.empty());
}

TEST(Hdf5Io, FileIsSealedAndOverwriteIsAtomic) {
  TempDir dir;
  const std::string path = dir.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(3));
  EXPECT_TRUE(VerifyHdf5Checksum(path));
  Dataset other = testing::MakeDataset(4);
  other.family = "ant-dir";
  WriteHdf5(path, other);
  EXPECT_EQ(ReadHdf5(path).family, "ant-dir");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1) << "a temporary file was left behind";
}

// The file holds no times: the same dataset written seconds apart gives the same bytes (so a collection
// can be compared with its rerun by checksum). With HDF5's default object-time tracking, each group and
// dataset header records the second it was written, and the files differ.
TEST(Hdf5Io, SameDataGiveTheSameBytesWhenWritten) {
  TempDir dir;
  const Dataset ds = testing::MakeDataset(2);
  WriteHdf5(dir.File("a.h5"), ds);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  WriteHdf5(dir.File("b.h5"), ds);
  auto bytes = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string a = bytes(dir.File("a.h5")), b = bytes(dir.File("b.h5"));
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "the two files differ";
}

TEST(Hdf5Io, WriterRefusesInvalidDatasetsAndLeavesNoFile) {
  TempDir dir;
  const std::string path = dir.File("d.h5");
  Dataset nan = testing::MakeDataset(5);
  nan.tasks[2].episodes[1].rewards[0] = std::nanf("");
  testing::ExpectUsageError([&] { WriteHdf5(path, nan); }, {path, "goal_7", "rewards", "NaN"});
  Dataset slash = testing::MakeDataset(5);
  slash.tasks[0].name = "a/b";
  testing::ExpectUsageError([&] { WriteHdf5(path, slash); }, {"a/b", "group name"});
  Dataset twice = testing::MakeDataset(5);
  twice.tasks[1].name = twice.tasks[0].name;
  testing::ExpectUsageError([&] { WriteHdf5(path, twice); }, {"appears twice"});
  Dataset reserved = testing::MakeDataset(5);
  reserved.tasks[0].params["index"] = 3;
  testing::ExpectUsageError([&] { WriteHdf5(path, reserved); }, {"reserved"});
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Hdf5Io, WriterReportsUnwritablePath) {
  testing::ExpectUsageError([] { WriteHdf5("/nonexistent-dir/x/d.h5", testing::MakeDataset(6)); },
                            {"/nonexistent-dir/x/d.h5", "cannot write"});
}

}  // namespace
}  // namespace harmodt::data
