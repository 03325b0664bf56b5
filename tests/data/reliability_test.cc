// Reliability of the readers on inputs that used to escape them: npz episode paths that are not
// regular files (a FIFO, /dev/zero), arrays over the memory cap, one-line messages for headers and
// member names with control bytes, foreign HDF5 files whose chunks are missing or zeroed, and
// metadata that contradicts the data (horizon, task parameters, labels, a missing format).
#include <sys/stat.h>

#include <algorithm>

#include "data_test_util.h"
#include "harmodt/core/isolated.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/npz_import.h"
#include "harmodt/data/npz_reader.h"
#include "harmodt/data/text_check.h"

namespace harmodt::data {
namespace {

using testing::ExpectUsageError;
using testing::TempDir;

// Builds every input of the tests below with one python run (argv[1]: the root folder).
constexpr char kMakeInputs[] = R"PY(
import io, os, struct, sys, zipfile, zlib
import h5py, numpy as np
root = sys.argv[1]
def npz(rel, members, stored=False):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED if stored else zipfile.ZIP_DEFLATED) as z:
        for name, data in members:
            z.writestr(name, data)
def npy_raw(descr, shape, body, pad=0):
    h = ("{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (descr, repr(shape))).encode() + b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(h)) + h + body
def npy(a):
    b = io.BytesIO(); np.save(b, a); return b.getvalue()
T = 4
ok = [("observations.npy", npy(np.zeros((T, 3), np.float32))), ("actions.npy", npy(np.zeros((T, 2), np.float32))),
      ("rewards.npy", npy(np.zeros(T, np.float32))), ("terminals.npy", npy(np.zeros(T, bool)))]
npz("good/t/0.npz", ok)
# A header claiming float32 [25000000, 39] (3.9 GB unpacked; 7.8 GB as doubles) over a few bytes.
npz("claims_huge/t/0.npz", [("observations.npy", npy_raw("<f4", (25000000, 39), bytes(64)))] + ok[1:])
# 200000 float64 values: 1.6 MB in memory, over a 1 MiB cap, under the default.
big = np.arange(200000, dtype=np.float64)
npz("big/t/0.npz", [("observations.npy", npy(big.reshape(100000, 2)))] + [
    (n, npy(np.zeros((100000,) + a.shape[1:], a.dtype)))
    for n, a in [("actions.npy", np.zeros((T, 2), np.float32)), ("rewards.npy", np.zeros(T, np.float32)),
                 ("terminals.npy", np.zeros(T, bool))]])
# Stored, with the data starting at an odd offset: 1 MiB pieces split float64 items.
open(os.path.join(root, "split.npy"), "wb").write(npy_raw("<f8", (200000,), big.tobytes(), pad=2))
npz("split/t/0.npz", [("observations.npy", npy_raw("<f8", (100000, 2), big.tobytes(), pad=2))] + [
    (n, npy(np.zeros((100000,) + s, np.float32))) for n, s in [("actions.npy", (2,)), ("rewards.npy", ())]] +
    [("terminals.npy", npy(np.zeros(100000, bool)))], stored=True)
# A header that ends in a newline echoed in the message, and a member name with control bytes.
npz("newline/t/0.npz", [("observations.npy", b"\x93NUMPY\x01\x00" + struct.pack("<H", 8) + b"{'desc\n\n")] + ok[1:])
npz("ctrl/t/0.npz", ok + [("\x1b[31mred\x07.npy", b"not an npy")])

# HDF5 files as h5py writes them (no checksum): one task, two 600-step episodes, S = 5.
def h5(rel, obs=None, chunks=(250, 5), horizon=600, edit=None, missing_chunk=False):
    r = np.random.default_rng(1)
    n = 1200
    obs = r.standard_normal((n, 5)).astype(np.float32) if obs is None else obs
    with h5py.File(os.path.join(root, rel), "w") as f:
        f.attrs.update(format="harmodt-dataset", format_version=1, family="fuzz", obs_dim=5, act_dim=1,
                       collector="h5py", quality="expert", seed=1, horizon=horizon, return_scale=1.0,
                       target_return=1.0, num_tasks=1)
        g = f.create_group("tasks/a"); g.attrs.update(name="a", index=0, goal=0.5)
        e = g.create_group("episodes")
        d = e.create_dataset("observations", shape=obs.shape, dtype="f4", chunks=chunks,
                             compression="gzip" if chunks else None)
        if missing_chunk:
            d[:250] = obs[:250]; d[500:] = obs[500:]
        else:
            d[...] = obs
        e["actions"] = np.zeros((n, 1), np.float32)
        e["rewards"] = np.zeros(n, np.float32)
        term = np.zeros(n, bool); term[[599, 1199]] = True
        e["terminals"] = term
        e["truncations"] = np.zeros(n, np.uint8)
        e["success"] = np.zeros(n, np.uint8)
        e["episode_offsets"] = np.array([0, 600, 1200], np.int64)
        if edit: edit(f)
    return obs
h5("valid.h5")
o = np.random.default_rng(1).standard_normal((1200, 5)).astype(np.float32); o[250:500] = 0
h5("zero_chunk.h5", obs=o)
h5("zero_block_contiguous.h5", obs=o, chunks=None)
o2 = o.copy(); o2[::3] = 0  # a third of all rows are zero: zeros are part of this data
h5("zeros_common.h5", obs=o2)
h5("missing_chunk.h5", missing_chunk=True)
h5("horizon_short.h5", horizon=10)
h5("param_nan.h5", edit=lambda f: f["tasks/a"].attrs.__setitem__("goal", np.nan))
h5("quality_garbage.h5", edit=lambda f: f.attrs.__setitem__("quality", np.bytes_(b"\x9f\x01\xfe\x02garbage")))
h5("collector_latin1.h5", edit=lambda f: f.attrs.__setitem__("collector", np.bytes_("caf\xe9".encode("latin1"))))
h5("format_deleted.h5", edit=lambda f: f.attrs.__delitem__("format"))
with h5py.File(os.path.join(root, "other.h5"), "w") as f:
    f["x"] = np.arange(3)
)PY";

class Reliability : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    ASSERT_EQ(testing::RunPython(*dir_, kMakeInputs, dir_->path().string()), 0);
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string In(const std::string& rel) { return dir_->File(rel); }
  static TempDir* dir_;
};
TempDir* Reliability::dir_ = nullptr;

// Runs `fn` in a child process (a read that blocks would hang the test) and returns its outcome.
core::IsolatedOutcome Isolated(const std::function<void()>& fn) { return core::RunIsolated(fn, 20); }

void ExpectRefusedInChild(const std::function<void()>& fn, const std::vector<std::string>& parts) {
  const core::IsolatedOutcome out = Isolated(fn);
  ASSERT_EQ(static_cast<int>(out.kind), static_cast<int>(core::IsolatedOutcome::Kind::kUsageError))
      << "kind " << static_cast<int>(out.kind) << ": " << out.message;
  for (const auto& p : parts)
    EXPECT_NE(out.message.find(p), std::string::npos) << p << " not in " << out.message;
  EXPECT_LT(out.seconds, 10);
}

// A task folder whose one episode is `make(path)`.
std::string FolderWith(const TempDir& dir, const std::string& name,
                       const std::function<void(const std::string&)>& make) {
  std::filesystem::create_directories(dir.path() / name / "t");
  const std::string ep = (dir.path() / name / "t" / "0.npz").string();
  make(ep);
  return (dir.path() / name).string();
}

TEST_F(Reliability, NpzEpisodesThatAreNotRegularFilesAreRefusedWithoutBlocking) {
  TempDir dir;
  const std::string fifo =
      FolderWith(dir, "fifo", [](const std::string& p) { ASSERT_EQ(mkfifo(p.c_str(), 0600), 0); });
  ExpectRefusedInChild([&] { ImportNpzDir(fifo, {}); }, {fifo + "/t/0.npz", "a FIFO", "not read"});
  ExpectRefusedInChild([&] { ReadNpz(fifo + "/t/0.npz"); }, {"0.npz", "a FIFO"});  // the reader alone too
  const std::string zero =
      FolderWith(dir, "zero", [](const std::string& p) { std::filesystem::create_symlink("/dev/zero", p); });
  ExpectRefusedInChild([&] { ImportNpzDir(zero, {}); }, {zero + "/t/0.npz", "a character device"});
  ExpectRefusedInChild([&] { ReadNpz(zero + "/t/0.npz"); }, {"a character device"});
  const std::string loop =
      FolderWith(dir, "loop", [](const std::string& p) { std::filesystem::create_symlink(p, p); });
  ExpectRefusedInChild([&] { ImportNpzDir(loop, {}); }, {loop + "/t/0.npz", "cannot read"});
  const std::string sub =
      FolderWith(dir, "subdir", [](const std::string& p) { std::filesystem::create_directory(p); });
  ExpectRefusedInChild([&] { ImportNpzDir(sub, {}); }, {"a directory"});
  // A symlink to a regular file is a regular file.
  const std::string link = FolderWith(
      dir, "link", [](const std::string& p) { std::filesystem::create_symlink(In("good/t/0.npz"), p); });
  EXPECT_EQ(ImportNpzDir(link, {}).Transitions(), 4);
}

TEST_F(Reliability, ArraysOverTheMemoryCapAreRefusedBeforeAllocation) {
  // The header's claim alone decides: 975 M values (7.8 GB as doubles) over the 1 GiB default.
  ExpectRefusedInChild([&] { ImportNpzDir(In("claims_huge"), {}); },
                       {In("claims_huge/t/0.npz"), "key 'observations'", "975000000 values", "memory cap",
                        "--max-episode-mb"});
  // 200000 values take 1.6 MB: read under the default cap, refused under 1 MiB (the cap counts
  // every member of the file: 1 MiB minus nothing left for observations).
  NpzImportOptions opt;
  EXPECT_EQ(ImportNpzDir(In("big"), opt).tasks[0].episodes[0].obs[199999], 199999.f);
  opt.memory_cap = 1 << 20;
  ExpectUsageError([&] { ImportNpzDir(In("big"), opt); },
                   {"big/t/0.npz", "key 'observations'", "memory cap"});
  // The cap is a total: members that fit alone are refused once the cap is spent.
  opt.memory_cap = 1600000 + 100000 * 8 - 1;  // observations fit, actions (200000 values) do not
  ExpectUsageError([&] { ImportNpzDir(In("big"), opt); }, {"memory cap"});
  EXPECT_THROW(ParseNpy(testing::ReadFile(In("split.npy")), "x", 1599999), core::UsageError);
}

TEST_F(Reliability, StreamedMembersAreExactAcrossPieceBoundaries) {
  const NpyArray whole = ParseNpy(testing::ReadFile(In("split.npy")), "split.npy");
  const Episode e = ImportNpzDir(In("split"), {}).tasks[0].episodes[0];
  ASSERT_EQ(whole.values.size(), 200000u);
  ASSERT_EQ(e.obs.size(), 200000u);
  for (size_t i = 0; i < 200000; ++i) {
    ASSERT_EQ(whole.values[i], static_cast<double>(i)) << i;
    ASSERT_EQ(e.obs[i], static_cast<float>(i)) << i;
  }
}

TEST_F(Reliability, NpzMessagesAreOneLineWithControlBytesEscaped) {
  try {
    ImportNpzDir(In("newline"), {});
    ADD_FAILURE() << "expected a UsageError";
  } catch (const core::UsageError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_NE(msg.find("\\x0a"), std::string::npos) << msg;
  }
  try {
    ImportNpzDir(In("ctrl"), {});
    ADD_FAILURE() << "expected a UsageError";
  } catch (const core::UsageError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("\\x1b[31mred\\x07"), std::string::npos) << msg;
    for (char c : msg)
      EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "raw byte " << static_cast<int>(c) << " in " << msg;
  }
}

TEST(TextCheck, EscapesAndFindsBadUtf8) {
  EXPECT_EQ(Printable("a\nb\x1b\xff"), "a\\x0ab\\x1b\\xff");
  EXPECT_EQ(TextProblem("near-optimal", 256), "");
  EXPECT_EQ(TextProblem("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80", 256), "");  // é, €, an emoji
  EXPECT_EQ(TextProblem("caf\xe9", 256), "byte 0xe9 at offset 3 is not valid UTF-8");
  EXPECT_EQ(TextProblem("\xc0\xaf", 256), "byte 0xc0 at offset 0 is not valid UTF-8");      // overlong '/'
  EXPECT_EQ(TextProblem("\xed\xa0\x80", 256), "byte 0xed at offset 0 is not valid UTF-8");  // surrogate
  EXPECT_EQ(TextProblem("\xe2\x82", 256), "byte 0xe2 at offset 0 is not valid UTF-8");      // cut short
  EXPECT_EQ(TextProblem("a\tb", 256), "control byte 0x09 at offset 1");
  EXPECT_EQ(TextProblem(std::string(257, 'x'), 256), "257 bytes long, more than 256");
}

TEST_F(Reliability, ForeignFilesWithMissingOrZeroedChunksAreRefused) {
  ReadHdf5Report report;
  const Dataset ok = ReadHdf5(In("valid.h5"), {}, &report);
  EXPECT_FALSE(report.checksum_verified);
  EXPECT_EQ(report.chunked_datasets, 1);
  EXPECT_EQ(report.chunks_checked, 5);  // 1200 rows in chunks of 250
  EXPECT_EQ(ok.Transitions(), 1200);
  ExpectUsageError([&] { ReadHdf5(In("missing_chunk.h5")); },
                   {In("missing_chunk.h5"), "episodes/observations", "rows 250..499 is not stored", "zeros"});
  ExpectUsageError([&] { ReadHdf5(In("zero_chunk.h5")); },
                   {In("zero_chunk.h5"), "episodes/observations",
                    "rows 250..499 (one chunk) are all exactly 0", "episode 0", "--allow-zero-chunks"});
  ReadHdf5Options allow;
  allow.allow_zero_chunks = true;
  const Dataset zeros = ReadHdf5(In("zero_chunk.h5"), allow, &report);
  EXPECT_EQ(report.zero_chunks_allowed, 1);
  EXPECT_EQ(zeros.tasks[0].episodes[0].obs[250 * 5], 0.f);
  // Not flagged: the same zeros in a contiguous dataset (no chunk index to damage), zeros common
  // across the data, and a sealed file (its checksum verifies its bytes).
  EXPECT_EQ(ReadHdf5(In("zero_block_contiguous.h5")).Transitions(), 1200);
  EXPECT_EQ(ReadHdf5(In("zeros_common.h5")).Transitions(), 1200);
  TempDir dir;
  WriteHdf5(dir.File("sealed.h5"), zeros);
  EXPECT_EQ(ReadHdf5(dir.File("sealed.h5"), {}, &report).Transitions(), 1200);
  EXPECT_TRUE(report.checksum_verified);
  EXPECT_EQ(report.chunks_checked, 0);
}

TEST_F(Reliability, InconsistentMetadataIsRefused) {
  ExpectUsageError([&] { ReadHdf5(In("horizon_short.h5")); },
                   {In("horizon_short.h5"), "task 'a'", "600 steps, more than the dataset's horizon 10"});
  ExpectUsageError([&] { ReadHdf5(In("param_nan.h5")); },
                   {In("param_nan.h5"), "task 'a'", "parameter 'goal' is nan", "damaged"});
  ExpectUsageError([&] { ReadHdf5(In("quality_garbage.h5")); },
                   {In("quality_garbage.h5"), "quality '\\x9f\\x01\\xfe\\x02garbage' is not valid text"});
  ExpectUsageError(
      [&] { ReadHdf5(In("collector_latin1.h5")); },
      {In("collector_latin1.h5"), "collector 'caf\\xe9'", "byte 0xe9 at offset 3 is not valid UTF-8"});
  // The writer refuses the same (it validates first).
  Dataset ds = testing::MakeDataset(3);
  ds.horizon = 5;
  TempDir dir;
  ExpectUsageError([&] { WriteHdf5(dir.File("x.h5"), ds); }, {"more than the dataset's horizon 5"});
  ds.horizon = 0;  // not recorded: no bound
  WriteHdf5(dir.File("x.h5"), ds);
  ds.quality = "q\x01";
  ExpectUsageError([&] { WriteHdf5(dir.File("x.h5"), ds); }, {"quality 'q\\x01' is not valid text"});
}

TEST_F(Reliability, AFileMissingItsFormatSaysDamagedUnlessNothingOfTheSchemaIsThere) {
  ExpectUsageError([&] { ReadHdf5(In("format_deleted.h5")); },
                   {In("format_deleted.h5"), "the file is damaged", "@format_version", "/tasks"});
  try {
    ReadHdf5(In("other.h5"));
    ADD_FAILURE() << "expected a UsageError";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("not a harmodt dataset"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("damaged"), std::string::npos) << e.what();
  }
}

TEST(LongEpisodes, WarnedAboutWhenLongerThanTheTimestepTable) {
  Dataset ds = testing::MakeDataset(5);
  int longest = 0;
  for (const auto& t : ds.tasks)
    for (const auto* set : {&t.episodes, &t.prompts})
      for (const auto& e : *set) longest = std::max(longest, e.length);
  EXPECT_EQ(LongEpisodeWarning("d.h5", ds, longest), "");
  const std::string w = LongEpisodeWarning("d.h5", ds, longest - 1);
  EXPECT_NE(w.find("d.h5: "), std::string::npos) << w;
  EXPECT_NE(
      w.find(fmt::format("longer than model.max_ep_len {} (the longest has {} steps)", longest - 1, longest)),
      std::string::npos)
      << w;
}

}  // namespace
}  // namespace harmodt::data
