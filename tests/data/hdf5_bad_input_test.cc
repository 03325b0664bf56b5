// Bad-input tests of ReadHdf5: each broken file must give a UsageError naming file, task and key.
// Files are broken with the libhdf5 C API and re-sealed, so the reader's schema checks (not only
// the checksum) are exercised.
#include <hdf5.h>

#include <cmath>
#include <filesystem>

#include "data_test_util.h"
#include "harmodt/data/hdf5_checksum.h"
#include "harmodt/data/hdf5_io.h"

namespace harmodt::data {
namespace {

using testing::ExpectUsageError;
using testing::TempDir;

// Writes a valid dataset, applies `edit` to the open file, then re-seals the checksum.
std::string BrokenFile(const TempDir& dir, const std::function<void(hid_t)>& edit) {
  const std::string path = dir.File("broken.h5");
  WriteHdf5(path, testing::MakeDataset(11));
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  EXPECT_GE(f, 0);
  edit(f);
  EXPECT_GE(H5Fclose(f), 0);
  SealHdf5Checksum(path);
  return path;
}

void SetIntAttr(hid_t obj, const char* name, int64_t v) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, H5T_STD_I64LE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT64, &v);
  H5Aclose(a);
  H5Sclose(s);
}

// Replaces dataset `path` of `f` by a new one of `type` with `dims` filled from `data`.
void ReplaceDataset(hid_t f, const char* path, hid_t type, std::vector<hsize_t> dims, const void* data) {
  ASSERT_GE(H5Ldelete(f, path, H5P_DEFAULT), 0);
  const hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(f, path, type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(d);
  H5Sclose(s);
}

// Overwrites element `index` (flattened) of dataset `path` with `value` (converted to its type).
void PokeDouble(hid_t f, const char* path, hsize_t index, double value) {
  const hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  hsize_t dims[2] = {0, 1};
  const int rank = H5Sget_simple_extent_dims(s, dims, nullptr);
  hsize_t coord[2] = {rank == 2 ? index / dims[1] : index, rank == 2 ? index % dims[1] : 0};
  H5Sselect_elements(s, H5S_SELECT_SET, 1, coord);
  const hsize_t one = 1;
  const hid_t m = H5Screate_simple(1, &one, nullptr);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, m, s, H5P_DEFAULT, &value);
  H5Sclose(m);
  H5Sclose(s);
  H5Dclose(d);
}

hsize_t Rows(hid_t f, const char* path) {
  const hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(s, dims, nullptr);
  H5Sclose(s);
  H5Dclose(d);
  return dims[0];
}

void MissingFile() {
  TempDir dir;
  ExpectUsageError([&] { ReadHdf5(dir.File("nope.h5")); }, {"nope.h5", "no such file", "hint"});
}

void DirectoryIsNotAFile() {
  TempDir dir;
  ExpectUsageError([&] { ReadHdf5(dir.path().string()); }, {"not a regular file"});
}

void NonHdf5AndEmptyFiles() {
  TempDir dir;
  testing::WriteFile(dir.File("notes.h5"), "just some text, not HDF5\n");
  ExpectUsageError([&] { ReadHdf5(dir.File("notes.h5")); }, {"notes.h5", "not an HDF5 file"});
  testing::WriteFile(dir.File("empty.h5"), "");
  ExpectUsageError([&] { ReadHdf5(dir.File("empty.h5")); }, {"empty.h5", "not an HDF5 file"});
}

void TruncatedFile() {
  TempDir dir;
  const std::string path = dir.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(12));
  const std::string bytes = testing::ReadFile(path);
  testing::WriteFile(path, bytes.substr(0, bytes.size() / 2));
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "truncated"});
  // Without the checksum header (no user block, as h5py writes) libhdf5's own end-of-file check
  // still refuses it.
  WriteHdf5(path, testing::MakeDataset(12), WriteHdf5Options{/*seal=*/false});
  const std::string unsealed = testing::ReadFile(path);
  testing::WriteFile(path, unsealed.substr(0, unsealed.size() / 2));
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "libhdf5"});
}

void FlippedByteAndExtraBytes() {
  TempDir dir;
  const std::string path = dir.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(13));
  std::string bytes = testing::ReadFile(path);
  bytes[bytes.size() - 100] ^= 0x10;
  testing::WriteFile(path, bytes);
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "checksum mismatch", "reseal"});
  bytes[bytes.size() - 100] ^= 0x10;
  testing::WriteFile(path, bytes + "tail");
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "4 bytes more"});
}

void MissingDataset() {
  TempDir dir;
  const std::string path =
      BrokenFile(dir, [](hid_t f) { H5Ldelete(f, "/tasks/vel-0.5/episodes/rewards", H5P_DEFAULT); });
  ExpectUsageError([&] { ReadHdf5(path); },
                   {path, "task 'vel-0.5'", "'/tasks/vel-0.5/episodes/rewards'", "missing"});
}

void MissingFileAttribute() {
  TempDir dir;
  const std::string path = BrokenFile(dir, [](hid_t f) { H5Adelete(f, "obs_dim"); });
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "'/@obs_dim'", "missing attribute"});
}

void UnknownFormatVersion() {
  TempDir dir;
  const std::string path = BrokenFile(dir, [](hid_t f) { SetIntAttr(f, "format_version", 7); });
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "'/@format_version'", "unknown format version 7", "hint"});
}

void NotAHarmodtFile() {
  TempDir dir;
  const std::string path = dir.File("other.h5");
  H5Fclose(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "not a harmodt dataset"});
  const std::string typed = BrokenFile(dir, [](hid_t f) { SetIntAttr(f, "format", 1); });
  ExpectUsageError([&] { ReadHdf5(typed); }, {"'/@format'", "must be a string"});
}

void MismatchedLength() {
  TempDir dir;
  const std::string path = BrokenFile(dir, [](hid_t f) {
    const char* key = "/tasks/goal_7/episodes/rewards";
    const hsize_t n = Rows(f, key) - 1;
    std::vector<float> r(n, 0.5f);
    ReplaceDataset(f, key, H5T_NATIVE_FLOAT, {n}, r.data());
  });
  ExpectUsageError([&] { ReadHdf5(path); },
                   {path, "task 'goal_7'", "episodes/rewards", "has shape", "expected"});
}

void MismatchedDims() {
  TempDir dir;
  const std::string path = BrokenFile(dir, [](hid_t f) { SetIntAttr(f, "obs_dim", 5); });
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "task '", "/episodes/observations", "expected [", ", 5]"});
}

void NanAndInf() {
  TempDir dir;
  const std::string nan =
      BrokenFile(dir, [](hid_t f) { PokeDouble(f, "/tasks/vel-0.5/episodes/observations", 3 * 4 + 1, NAN); });
  ExpectUsageError([&] { ReadHdf5(nan); },
                   {"task 'vel-0.5'", "episodes/observations", "NaN or Inf at row 3, column 1"});
  const std::string inf =
      BrokenFile(dir, [](hid_t f) { PokeDouble(f, "/tasks/vel-0.5/prompts/actions", 5, -INFINITY); });
  ExpectUsageError([&] { ReadHdf5(inf); },
                   {"task 'vel-0.5'", "prompts/actions", "NaN or Inf at row 2, column 1"});
}

void EmptyTask() {
  TempDir dir;
  const std::string path = BrokenFile(dir, [](hid_t f) {
    const int64_t zero = 0;
    ReplaceDataset(f, "/tasks/goal_7/episodes/episode_offsets", H5T_NATIVE_INT64, {1}, &zero);
  });
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "task 'goal_7'", "episode_offsets", "no episodes"});
}

void BadOffsetsAndFlags() {
  TempDir dir;
  const std::string offs =
      BrokenFile(dir, [](hid_t f) { PokeDouble(f, "/tasks/vel-2.5/episodes/episode_offsets", 1, 0); });
  ExpectUsageError([&] { ReadHdf5(offs); }, {"task 'vel-2.5'", "episode_offsets", "offsets must increase"});
  const std::string flag =
      BrokenFile(dir, [](hid_t f) { PokeDouble(f, "/tasks/goal_7/episodes/terminals", 0, 2); });
  ExpectUsageError([&] { ReadHdf5(flag); },
                   {"task 'goal_7'", "episodes/terminals", "value 2 at row 0 is not 0 or 1"});
}

void TaskCountAndIndex() {
  TempDir dir;
  const std::string count = BrokenFile(dir, [](hid_t f) { SetIntAttr(f, "num_tasks", 4); });
  ExpectUsageError([&] { ReadHdf5(count); }, {"'/@num_tasks'", "says 4 tasks"});
  const std::string index = BrokenFile(dir, [](hid_t f) {
    const hid_t g = H5Gopen2(f, "/tasks/goal_7", H5P_DEFAULT);
    SetIntAttr(g, "index", 0);
    H5Gclose(g);
  });
  ExpectUsageError([&] { ReadHdf5(index); }, {"@index", "out of range or repeated"});
}

void ChecksumCanBeSkippedForRepair() {
  TempDir dir;
  const std::string path = dir.File("d.h5");
  const Dataset ds = testing::MakeDataset(14);
  WriteHdf5(path, ds);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  PokeDouble(f, "/tasks/vel-2.5/episodes/rewards", 0, 42.0);
  H5Fclose(f);
  ExpectUsageError([&] { ReadHdf5(path); }, {"checksum mismatch"});
  const Dataset edited = ReadHdf5(path, ReadHdf5Options{/*verify_checksum=*/false});
  EXPECT_EQ(edited.tasks[0].episodes[0].rewards[0], 42.0f);
}

void ExtremeValues() {
  // A flipped exponent bit in an unsealed (or resealed) file gave max_return 2.1e38.
  TempDir dir;
  const std::string rew =
      BrokenFile(dir, [](hid_t f) { PokeDouble(f, "/tasks/vel-0.5/episodes/rewards", 2, 2.1e38); });
  ExpectUsageError([&] { ReadHdf5(rew); },
                   {rew, "task 'vel-0.5'", "'/tasks/vel-0.5/episodes/rewards'", "episode 0",
                    "|value| 2.1e+38 at step 2 is above 1e+06", "--allow-extreme-values"});
  ReadHdf5Options allow;
  allow.allow_extreme_values = true;
  EXPECT_EQ(ReadHdf5(rew, allow).tasks[1].episodes[0].rewards[2], 2.1e38f);
  const std::string act =
      BrokenFile(dir, [](hid_t f) { PokeDouble(f, "/tasks/vel-0.5/prompts/actions", 2 * 2 + 1, -3e6); });
  ExpectUsageError([&] { ReadHdf5(act); },
                   {"'/tasks/vel-0.5/prompts/actions'", "episode 0", "3e+06 at step 2, column 1"});
  // The bound itself is allowed.
  const std::string edge = BrokenFile(dir, [](hid_t f) {
    PokeDouble(f, "/tasks/vel-2.5/episodes/rewards", 0, -1e6);
    PokeDouble(f, "/tasks/vel-2.5/episodes/actions", 0, 1e6);
  });
  EXPECT_EQ(ReadHdf5(edge).tasks[0].episodes[0].rewards[0], -1e6f);
  // Observations are not bounded (they are not rewards or actions).
  const std::string obs =
      BrokenFile(dir, [](hid_t f) { PokeDouble(f, "/tasks/vel-2.5/episodes/observations", 5, 1e30); });
  EXPECT_EQ(ReadHdf5(obs).tasks[0].episodes[0].obs[5], 1e30f);
}

// Grouped into few tests: each test is its own process under ctest, and start-up dominates.
TEST(Hdf5BadInput, FileLevel) {
  {
    SCOPED_TRACE("MissingFile");
    MissingFile();
  }
  {
    SCOPED_TRACE("DirectoryIsNotAFile");
    DirectoryIsNotAFile();
  }
  {
    SCOPED_TRACE("NonHdf5AndEmptyFiles");
    NonHdf5AndEmptyFiles();
  }
  {
    SCOPED_TRACE("TruncatedFile");
    TruncatedFile();
  }
  {
    SCOPED_TRACE("FlippedByteAndExtraBytes");
    FlippedByteAndExtraBytes();
  }
}

TEST(Hdf5BadInput, MissingKeysAndFormat) {
  {
    SCOPED_TRACE("MissingDataset");
    MissingDataset();
  }
  {
    SCOPED_TRACE("MissingFileAttribute");
    MissingFileAttribute();
  }
  {
    SCOPED_TRACE("UnknownFormatVersion");
    UnknownFormatVersion();
  }
  {
    SCOPED_TRACE("NotAHarmodtFile");
    NotAHarmodtFile();
  }
}

TEST(Hdf5BadInput, ShapesAndValues) {
  {
    SCOPED_TRACE("MismatchedLength");
    MismatchedLength();
  }
  {
    SCOPED_TRACE("MismatchedDims");
    MismatchedDims();
  }
  {
    SCOPED_TRACE("NanAndInf");
    NanAndInf();
  }
  {
    SCOPED_TRACE("BadOffsetsAndFlags");
    BadOffsetsAndFlags();
  }
}

TEST(Hdf5BadInput, ExtremeRewardsAndActions) { ExtremeValues(); }

TEST(Hdf5BadInput, TasksAndRepair) {
  {
    SCOPED_TRACE("EmptyTask");
    EmptyTask();
  }
  {
    SCOPED_TRACE("TaskCountAndIndex");
    TaskCountAndIndex();
  }
  {
    SCOPED_TRACE("ChecksumCanBeSkippedForRepair");
    ChecksumCanBeSkippedForRepair();
  }
}

}  // namespace
}  // namespace harmodt::data
