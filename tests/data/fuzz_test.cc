// Fuzz-style robustness: seeded truncations, byte flips and zeroed blocks of dataset and npz files
// must make the readers throw UsageError naming the file (or, for a flip that does not matter,
// read), and never crash, hang or throw anything else. Unsealed files (as h5py writes them) reach
// libhdf5's parser, which crashes or loops on some corrupted metadata: those reads run in a child
// process (hdf5_io.cc ReadIsolated), so they too end as a UsageError.
#include <hdf5.h>

#include <algorithm>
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
  for (int i = 0; i < 250; ++i)
    Feed(
        path, Flip(good, rng), [&] { ReadHdf5(path); }, &flip);
  // A flip in the user block (magic, fields or padding) is a damaged header, anywhere else the CRC.
  EXPECT_EQ(flip.errors, 250) << "every flip of a sealed file must be refused";
  std::printf("sealed: %d/%d truncations refused, %d flips refused, %d read unchanged\n", cut.errors, 150,
              flip.errors, flip.reads);
}

// Returns `bytes` with a block of 8-512 bytes at a random offset set to zero.
std::string ZeroBlock(std::string bytes, std::mt19937_64& rng) {
  const size_t at = rng() % bytes.size();
  const size_t n = std::min<size_t>(bytes.size() - at, 8 + rng() % 505);
  std::fill(bytes.begin() + static_cast<std::ptrdiff_t>(at),
            bytes.begin() + static_cast<std::ptrdiff_t>(at + n), '\0');
  return bytes;
}

// Outcomes of unsealed files: clean reads and refusals, split by who refused.
struct UnsealedOutcome {
  int reads = 0, schema = 0, libhdf5 = 0, isolated = 0;
  std::vector<std::string> isolated_cases;  // the crashes and hangs libhdf5 had in the child
};

// Reads `variant` (an unsealed file) through `path`: it must read, or throw a UsageError that names
// the file; a crash or hang of libhdf5 must come back as such a UsageError (the isolated read).
void FeedUnsealed(const std::string& path, const std::string& variant, const std::string& label,
                  UnsealedOutcome* out) {
  testing::WriteFile(path, variant);
  ReadHdf5Options o;
  o.unsealed_time_limit_s = 3;  // a hang costs this much; valid reads of these files take ms
  try {
    ReadHdf5(path, o);
    ++out->reads;
  } catch (const core::UsageError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << label << ": " << m;
    if (m.find("the HDF5 library failed reading its metadata") != std::string::npos) {
      ++out->isolated;
      out->isolated_cases.push_back(label + ": " + m.substr(m.find("(the file is corrupt)")));
    } else if (m.find("libhdf5") != std::string::npos) {
      ++out->libhdf5;
    } else {
      ++out->schema;
    }
  }
}

// Truncations, 1-3-byte flips and zeroed blocks of the unsealed file `good`.
UnsealedOutcome FuzzUnsealed(const std::string& path, const std::string& good, uint64_t seed, int cuts,
                             int flips, int zeros) {
  std::mt19937_64 rng(seed);
  UnsealedOutcome out;
  for (int i = 0; i < cuts; ++i) {
    const size_t n = rng() % good.size();
    FeedUnsealed(path, good.substr(0, n), "cut " + std::to_string(n), &out);
  }
  EXPECT_EQ(out.reads, 0) << "every truncation must be refused";
  for (int i = 0; i < flips; ++i) FeedUnsealed(path, Flip(good, rng), "flip " + std::to_string(i), &out);
  for (int i = 0; i < zeros; ++i) FeedUnsealed(path, ZeroBlock(good, rng), "zero " + std::to_string(i), &out);
  std::printf(
      "unsealed (seed %llu): %d read, refused by the schema checks %d, by libhdf5 %d, as a "
      "libhdf5 crash or hang %d\n",
      static_cast<unsigned long long>(seed), out.reads, out.schema, out.libhdf5, out.isolated);
  for (const auto& c : out.isolated_cases) std::printf("  %s\n", c.c_str());
  return out;
}

TEST(Fuzz, UnsealedDatasetFileTruncatedFlippedOrZeroed) {
  // Without the checksum header (as from h5py) the input reaches libhdf5 and the schema checks.
  TempDir dir;
  const std::string path = dir.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(32), WriteHdf5Options{/*seal=*/false});
  const std::string good = testing::ReadFile(path);
  const UnsealedOutcome out = FuzzUnsealed(path, good, 7, 100, 300, 100);
  EXPECT_GT(out.schema + out.libhdf5, 200);
}

TEST(Fuzz, H5pyWrittenFileTruncatedFlippedOrZeroed) {
  // h5py's layout (its string attributes, bool enums, a chunked gzip dataset): the files on which
  // libhdf5 1.10 crashed (H5HG_read) or looped before unsealed files were read in a child.
  TempDir dir;
  ASSERT_EQ(testing::RunPython(dir, testing::kH5pyWriteScript, dir.File("py.h5")), 0);
  const std::string good = testing::ReadFile(dir.File("py.h5"));
  ASSERT_EQ(ReadHdf5(dir.File("py.h5")).tasks.size(), 2u);
  FuzzUnsealed(dir.File("d.h5"), good, 11, 100, 300, 100);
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
