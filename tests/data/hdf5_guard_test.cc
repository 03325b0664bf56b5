// The isolated read of unsealed files (core/isolated.h, hdf5_io.cc ReadIsolated): a crash or a
// hang in the child is an outcome, the parent's memory and libhdf5 state are untouched, and an
// unsealed file read this way (the child sends the dataset back) gives the same dataset and the
// same errors as before.
#include <hdf5.h>
#include <omp.h>

#include <chrono>
#include <csignal>
#include <functional>
#include <stdexcept>

#include "data_test_util.h"
#include "harmodt/core/isolated.h"
#include "harmodt/data/hdf5_io.h"

namespace harmodt::data {
namespace {

using core::IsolatedOutcome;
using core::RunIsolated;
using testing::ExpectUsageError;
using testing::TempDir;
using Kind = IsolatedOutcome::Kind;

TEST(Isolated, ReportsReturnErrorsCrashesAndHangs) {
  int touched = 0;
  IsolatedOutcome ok = RunIsolated([&] { touched = 1; }, 10);
  EXPECT_EQ(ok.kind, Kind::kOk);
  EXPECT_EQ(touched, 0) << "the child has its own copy of the caller's memory";

  // A result of any bytes (NULs, more than a pipe buffer) comes back whole.
  const std::string big = std::string("a\0b", 3) + std::string(3 << 20, 'x') + "end";
  IsolatedOutcome bytes = RunIsolated(std::function<std::string()>([&] { return big; }), 10);
  EXPECT_EQ(bytes.kind, Kind::kOk);
  EXPECT_TRUE(bytes.payload == big) << bytes.payload.size();

  IsolatedOutcome usage = RunIsolated([] { core::FailUsage("'{}': bad {}", "f.h5", 7); }, 10);
  EXPECT_EQ(usage.kind, Kind::kUsageError);
  EXPECT_EQ(usage.message, "'f.h5': bad 7");

  IsolatedOutcome other = RunIsolated([] { throw std::runtime_error("boom"); }, 10);
  EXPECT_EQ(other.kind, Kind::kOtherError);
  EXPECT_EQ(other.message, "boom");

  IsolatedOutcome segv = RunIsolated([] { std::raise(SIGSEGV); }, 10);
  EXPECT_EQ(segv.kind, Kind::kCrashed);
  EXPECT_NE(segv.message.find("signal 11"), std::string::npos) << segv.message;

  IsolatedOutcome abort = RunIsolated([] { std::abort(); }, 10);
  EXPECT_EQ(abort.kind, Kind::kCrashed);

  const auto t0 = std::chrono::steady_clock::now();
  IsolatedOutcome hang = RunIsolated(
      [] {
        volatile bool spin = true;
        while (spin) {
        }
      },
      0.3);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(hang.kind, Kind::kTimedOut);
  EXPECT_GE(s, 0.3);
  EXPECT_LT(s, 5.0) << "the hanging child must be killed at the limit";
}

TEST(Isolated, UnsealedFileReadsTheSameWithThreadsRunning) {
  TempDir dir;
  const std::string path = dir.File("plain.h5");
  const Dataset ds = testing::MakeDataset(61);
  WriteHdf5(path, ds, WriteHdf5Options{/*seal=*/false});
  // OpenMP worker threads exist in the caller (as in `harmodt train`) when the child is forked.
  int sum = 0;
#pragma omp parallel for num_threads(2) reduction(+ : sum)
  for (int i = 0; i < 64; ++i) sum += i;
  ASSERT_EQ(sum, 64 * 63 / 2);
  for (int i = 0; i < 3; ++i) testing::ExpectSameDataset(ds, ReadHdf5(path));
}

TEST(Isolated, ParentLibraryStateSurvivesACrashingChild) {
  TempDir dir;
  const std::string path = dir.File("plain.h5");
  const Dataset ds = testing::MakeDataset(62);
  WriteHdf5(path, ds, WriteHdf5Options{/*seal=*/false});
  const ssize_t open_before = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  IsolatedOutcome crash = RunIsolated(
      [&] {
        H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);  // left open in the child's copy
        std::raise(SIGSEGV);
      },
      10);
  EXPECT_EQ(crash.kind, Kind::kCrashed);
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), open_before);
  testing::ExpectSameDataset(ds, ReadHdf5(path));
}

TEST(Isolated, ErrorsOfUnsealedFilesComeBackUnchanged) {
  TempDir dir;
  const std::string path = dir.File("plain.h5");
  Dataset ds = testing::MakeDataset(63);
  WriteHdf5(path, ds, WriteHdf5Options{/*seal=*/false});
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Adelete(f, "obs_dim");
  H5Fclose(f);
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "'/@obs_dim'", "missing attribute"});
}

TEST(Isolated, AReadThatTakesTooLongIsRefusedAsCorrupt) {
  TempDir dir;
  const std::string path = dir.File("plain.h5");
  WriteHdf5(path, testing::MakeDataset(64), WriteHdf5Options{/*seal=*/false});
  ReadHdf5Options o;
  o.unsealed_time_limit_s = 1e-6;
  ExpectUsageError([&] { ReadHdf5(path, o); },
                   {path, "the HDF5 library failed reading its metadata (the file is corrupt)", "no result"});
  // A sealed file is verified by its CRC and not read in a child: the limit does not apply.
  const std::string sealed = dir.File("sealed.h5");
  WriteHdf5(sealed, testing::MakeDataset(64));
  EXPECT_EQ(ReadHdf5(sealed, o).tasks.size(), 3u);
}

}  // namespace
}  // namespace harmodt::data
