// Fuzz-style robustness: seeded truncations and byte flips of dataset and npz files must make the
// readers throw UsageError (or, for a flip that does not matter, read the unchanged content), and
// never crash or throw anything else.
#include <hdf5.h>

#include <random>

#include "data_test_util.h"
#include "harmodt/data/hdf5_checksum.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/npz_import.h"

namespace harmodt::data {
namespace {

using testing::TempDir;

// Returns `bytes` with 1-3 random bytes XOR-ed by a random non-zero mask.
std::string Flip(std::string bytes, std::mt19937_64& rng) {
  const int n = 1 + static_cast<int>(rng() % 3);
  for (int i = 0; i < n; ++i) bytes[rng() % bytes.size()] ^= static_cast<char>(1 + rng() % 255);
  return bytes;
}

struct Outcome {
  int errors = 0, reads = 0;
};

// Feeds `variant` to `read` (through `path`); only UsageError may escape the reader.
template <typename Read>
void Feed(const std::string& path, const std::string& variant, Read read, Outcome* out) {
  testing::WriteFile(path, variant);
  try {
    read();
    ++out->reads;
  } catch (const core::UsageError&) {
    ++out->errors;
  }
}

TEST(Fuzz, SealedDatasetFileTruncatedOrFlipped) {
  TempDir dir;
  const std::string path = dir.File("d.h5");
  const Dataset ds = testing::MakeDataset(31);
  WriteHdf5(path, ds);
  const std::string good = testing::ReadFile(path);
  std::mt19937_64 rng(2024);
  Outcome cut, flip;
  for (int i = 0; i < 150; ++i)
    Feed(
        path, good.substr(0, rng() % good.size()), [&] { ReadHdf5(path); }, &cut);
  EXPECT_EQ(cut.errors, 150) << "every truncated file must be refused";
  for (int i = 0; i < 250; ++i) {
    Feed(
        path, Flip(good, rng),
        [&] {
          // A flip that only hits the user block's magic leaves intact HDF5 content: it must read equal.
          testing::ExpectSameDataset(ds, ReadHdf5(path));
        },
        &flip);
  }
  EXPECT_GE(flip.errors, 200);
  std::printf("sealed: %d/%d truncations refused, %d flips refused, %d read unchanged\n", cut.errors, 150,
              flip.errors, flip.reads);
}

TEST(Fuzz, UnsealedDatasetFileTruncatedOrFlipped) {
  // Without the checksum header (as from h5py) the input reaches libhdf5 and the schema checks.
  TempDir dir;
  const std::string path = dir.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(32));
  std::string good = testing::ReadFile(path);
  std::fill(good.begin(), good.begin() + kUserBlockBytes, '\0');
  std::mt19937_64 rng(7);
  Outcome cut, flip;
  for (int i = 0; i < 100; ++i)
    Feed(
        path, good.substr(0, rng() % good.size()), [&] { ReadHdf5(path); }, &cut);
  EXPECT_EQ(cut.errors, 100);
  for (int i = 0; i < 250; ++i) {
    std::string v = Flip(good, rng);
    std::fill(v.begin(), v.begin() + kUserBlockBytes, '\0');
    Feed(
        path, v, [&] { ReadHdf5(path); }, &flip);
  }
  EXPECT_GT(flip.errors, 0);
  std::printf("unsealed: %d flips refused, %d read (flips in raw data or unused bytes)\n", flip.errors,
              flip.reads);
}

constexpr char kMakeNpz[] = R"PY(
import sys, numpy as np
r = np.random.default_rng(0)
kw = dict(observations=r.standard_normal((40, 5)).astype(np.float32), actions=r.standard_normal((40, 2)),
          rewards=r.standard_normal(40).astype(np.float32), terminals=np.zeros(40, dtype=bool))
np.savez(sys.argv[1] + "/t/0.npz", **kw)
np.savez_compressed(sys.argv[1] + "/t/1.npz", **kw)
)PY";

TEST(Fuzz, NpzFilesTruncatedOrFlipped) {
  TempDir dir;
  std::filesystem::create_directories(dir.path() / "t");
  ASSERT_EQ(testing::RunPython(dir, kMakeNpz, dir.path().string()), 0);
  std::mt19937_64 rng(99);
  for (const char* name : {"0.npz", "1.npz"}) {
    const std::string path = dir.File(std::string("t/") + name);
    const std::string good = testing::ReadFile(path);
    const Episode ref = ReadNpzEpisode(path, "t");
    Outcome cut, flip;
    for (int i = 0; i < 150; ++i)
      Feed(
          path, good.substr(0, rng() % good.size()), [&] { ReadNpzEpisode(path, "t"); }, &cut);
    EXPECT_EQ(cut.errors, 150) << name;
    for (int i = 0; i < 250; ++i) {
      // A flip in an unused zip field (timestamps, local-header copies) may leave the content intact.
      Feed(
          path, Flip(good, rng), [&] { testing::ExpectSameEpisode(ref, ReadNpzEpisode(path, "t")); }, &flip);
    }
    EXPECT_GT(flip.errors, 200) << name;
    std::printf("%s: %d flips refused, %d read unchanged\n", name, flip.errors, flip.reads);
  }
}

}  // namespace
}  // namespace harmodt::data
