// Tests of the npz importer on folders made with numpy (stored and savez_compressed files, several
// dtypes, numeric file order) and of its error messages; plus .npy header parsing edge cases.
#include "harmodt/data/npz_import.h"

#include "data_test_util.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/npz_reader.h"

namespace harmodt::data {
namespace {

using testing::ExpectUsageError;
using testing::TempDir;

// Builds every folder the tests below use, with one python run.
constexpr char kMakeFolders[] = R"PY(
import os, sys, numpy as np
root = sys.argv[1]
def save(rel, compressed=False, **arrays):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    (np.savez_compressed if compressed else np.savez)(path, **arrays)
def obs(i, T, S=3):
    t, d = np.meshgrid(np.arange(T), np.arange(S), indexing="ij")
    return (i * 100 + t + d / 8.0)
for i in [0, 1, 2, 10]:
    T = 3 + i
    save(f"good/reach/{i}.npz", compressed=(i == 1), observations=obs(i, T).astype(np.float32),
         actions=np.stack([-(np.arange(T) + i) / 4.0] * 2, axis=1), rewards=(np.arange(T) * 0.5 + i).astype(np.float32),
         terminals=np.zeros(T, dtype=bool))
save("good/push/0.npz", observations=obs(7, 3).astype(">f8"), actions=np.ones((3, 2), dtype=np.float32),
     rewards=np.array([[1], [2], [3]], dtype=np.int32), dones=np.array([0, 0, 1], dtype=np.int8),
     timeouts=np.zeros(3, dtype=np.uint8), success=np.array([False, True, True]), next_observations=np.zeros((3, 3)))
open(os.path.join(root, "good/reach/notes.txt"), "w").write("ignored")
os.makedirs(os.path.join(root, "good/.cache"))
save("oned/t/0.npz", observations=np.zeros((4, 2)), actions=np.arange(4.0), rewards=np.ones(4), terminals=np.zeros(4))
ok = dict(observations=np.zeros((4, 3)), actions=np.zeros((4, 2)), rewards=np.zeros(4), terminals=np.zeros(4))
save("no_rewards/t/0.npz", **{k: v for k, v in ok.items() if k != "rewards"})
save("no_terminals/t/0.npz", **{k: v for k, v in ok.items() if k != "terminals"})
save("short/t/0.npz", **dict(ok, rewards=np.zeros(3)))
save("fortran/t/0.npz", **dict(ok, observations=np.asfortranarray(np.zeros((4, 3)))))
save("nan/t/0.npz", **dict(ok, observations=np.array([[0, 0, 0], [0, np.nan, 0], [0, 0, 0], [0, 0, 0]])))
save("object/t/0.npz", **dict(ok, rewards=np.array([1, "x", None, 2], dtype=object)))
save("flag/t/0.npz", **dict(ok, terminals=np.array([0, 2, 0, 0])))
save("complex/t/0.npz", **dict(ok, rewards=np.zeros(4, dtype=np.complex64)))
save("huge_reward/t/0.npz", **dict(ok, rewards=np.array([0, 0, 2.1e38, 0], dtype=np.float32)))
save("huge_action/t/0.npz", **dict(ok, actions=np.array([[0, 0], [0, 0], [0, 0], [0, -1e7]])))
save("badname/t/ep.npz", **ok)
save("dims/a/0.npz", **ok)
save("dims/b/0.npz", **dict(ok, observations=np.zeros((4, 5))))
save("flat/t/0.npz", **ok)
save("flat/0.npz", **ok)
os.makedirs(os.path.join(root, "empty/t"))
os.makedirs(os.path.join(root, "notzip/t"))
open(os.path.join(root, "notzip/t/0.npz"), "w").write("not a zip file at all, just text")
)PY";

class NpzImport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    ASSERT_EQ(testing::RunPython(*dir_, kMakeFolders, dir_->path().string()), 0);
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Dir(const std::string& rel) { return dir_->File(rel); }
  static TempDir* dir_;
};
TempDir* NpzImport::dir_ = nullptr;

TEST_F(NpzImport, ImportsTasksInNameOrderAndEpisodesInNumericOrder) {
  NpzImportOptions opt;
  opt.family = "mt-demo";
  opt.return_scale = 1000;
  const Dataset ds = ImportNpzDir(Dir("good"), opt);
  ASSERT_EQ(ds.tasks.size(), 2u);
  EXPECT_EQ(ds.tasks[0].name, "push");
  EXPECT_EQ(ds.tasks[1].name, "reach");
  EXPECT_EQ(ds.obs_dim, 3);
  EXPECT_EQ(ds.act_dim, 2);
  EXPECT_EQ(ds.horizon, 13);
  EXPECT_EQ(ds.collector, "npz-import");
  EXPECT_EQ(ds.family, "mt-demo");
  const auto& reach = ds.tasks[1].episodes;
  ASSERT_EQ(reach.size(), 4u);
  const int ids[] = {0, 1, 2, 10};
  for (int k = 0; k < 4; ++k) {
    const int i = ids[k], T = 3 + i;
    ASSERT_EQ(reach[k].length, T) << "episode files not in numeric order";
    for (int t = 0; t < T; ++t) {
      for (int d = 0; d < 3; ++d)
        EXPECT_EQ(reach[k].obs[t * 3 + d], static_cast<float>(i * 100 + t + d / 8.0));
      EXPECT_EQ(reach[k].actions[t * 2 + 1], static_cast<float>(-(t + i) / 4.0));
      EXPECT_EQ(reach[k].rewards[t], static_cast<float>(t * 0.5 + i));
    }
    EXPECT_EQ(reach[k].truncations.back(), 1) << "no terminal, so the time limit ended it";
    EXPECT_EQ(reach[k].terminals.back(), 0);
  }
}

TEST_F(NpzImport, MapsDonesTimeoutsSuccessAndBigEndian) {
  const Dataset ds = ImportNpzDir(Dir("good"), {});
  const Episode& e = ds.tasks[0].episodes[0];
  EXPECT_EQ(e.obs[4], static_cast<float>(701 + 1 / 8.0));   // big-endian float64 input
  EXPECT_EQ(e.rewards, (std::vector<float>{1, 2, 3}));      // [T, 1] int32 input
  EXPECT_EQ(e.terminals, (std::vector<uint8_t>{0, 0, 1}));  // from 'dones'
  EXPECT_EQ(e.truncations, (std::vector<uint8_t>{0, 0, 0}));
  EXPECT_EQ(e.success, (std::vector<uint8_t>{0, 1, 1}));
}

TEST_F(NpzImport, OneDimensionalActionsAndRoundTripThroughHdf5) {
  const Dataset one = ImportNpzDir(Dir("oned"), {});
  EXPECT_EQ(one.act_dim, 1);
  EXPECT_EQ(one.tasks[0].episodes[0].actions, (std::vector<float>{0, 1, 2, 3}));
  const Dataset ds = ImportNpzDir(Dir("good"), {});
  TempDir out;
  WriteHdf5(out.File("d.h5"), ds);
  testing::ExpectSameDataset(ds, ReadHdf5(out.File("d.h5")));
}

TEST_F(NpzImport, BadEpisodeFiles) {
  ExpectUsageError([] { ImportNpzDir(Dir("no_rewards"), {}); },
                   {"0.npz", "task 't'", "key 'rewards'", "missing"});
  ExpectUsageError([] { ImportNpzDir(Dir("no_terminals"), {}); }, {"'terminals'", "nor 'dones'"});
  ExpectUsageError([] { ImportNpzDir(Dir("short"), {}); },
                   {"key 'rewards'", "has shape (3)", "expected 4 rows"});
  ExpectUsageError([] { ImportNpzDir(Dir("fortran"), {}); }, {"key 'observations'", "Fortran-order"});
  ExpectUsageError([] { ImportNpzDir(Dir("nan"), {}); }, {"key 'observations'", "element 4", "finite"});
  ExpectUsageError([] { ImportNpzDir(Dir("object"), {}); }, {"key 'rewards'", "pickled"});
  ExpectUsageError([] { ImportNpzDir(Dir("complex"), {}); },
                   {"key 'rewards'", "dtype '<c8' is not supported"});
  ExpectUsageError([] { ImportNpzDir(Dir("flag"), {}); }, {"key 'terminals'", "value 2 at row 1"});
  ExpectUsageError([] { ImportNpzDir(Dir("huge_reward"), {}); },
                   {"0.npz", "key 'rewards'", "|value| 2.1e+38 at step 2 is above 1e+06"});
  ExpectUsageError([] { ImportNpzDir(Dir("huge_action"), {}); },
                   {"0.npz", "key 'actions'", "1e+07 at step 3, column 1"});
  ExpectUsageError([] { ImportNpzDir(Dir("notzip"), {}); }, {"0.npz", "not a valid .npz"});
}

TEST_F(NpzImport, BadLayouts) {
  ExpectUsageError([] { ImportNpzDir(Dir("missing"), {}); },
                   {"missing", "not a directory", "<task>/<i>.npz"});
  ExpectUsageError([] { ImportNpzDir(Dir("badname"), {}); }, {"ep.npz", "not <i>.npz"});
  ExpectUsageError([] { ImportNpzDir(Dir("empty"), {}); }, {"task 't'", "no <i>.npz"});
  ExpectUsageError([] { ImportNpzDir(Dir("dims"), {}); }, {"task 'b'", "dims 5 / 2 differ", "3 / 2"});
  ExpectUsageError([] { ImportNpzDir(Dir("flat"), {}); }, {"directly in DIR"});
  NpzImportOptions horizon;
  horizon.horizon = 5;
  ExpectUsageError([&] { ImportNpzDir(Dir("good"), horizon); }, {"10.npz", "13 steps", "--horizon 5"});
}

// A .npy blob with `header` (the dict text) and `data` bytes.
std::string Npy(const std::string& header, const std::string& data, char major = 1) {
  std::string h = header + "\n";
  std::string b = std::string("\x93NUMPY", 6) + major + '\0';
  b += static_cast<char>(h.size() & 0xff);
  b += static_cast<char>(h.size() >> 8);
  if (major != 1) b += std::string(2, '\0');
  return b + h + data;
}

TEST(NpyParse, ReadsVersionsAndRejectsBadHeaders) {
  const std::string four(4, '\0');
  NpyArray a = ParseNpy(Npy("{'descr': '<i4', 'fortran_order': False, 'shape': (1,), }", four), "x");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{1}));
  EXPECT_EQ(a.values, (std::vector<double>{0}));
  a = ParseNpy(Npy("{'descr': '<f4', 'fortran_order': False, 'shape': (), }", four, 2), "x");
  EXPECT_TRUE(a.shape.empty());
  EXPECT_EQ(a.Size(), 1);
  ExpectUsageError([&] { ParseNpy("\x93NUMPZ....", "k"); }, {"k", "bad magic"});
  ExpectUsageError(
      [&] { ParseNpy(Npy("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", four, 9), "k"); },
      {"unknown .npy format version 9"});
  ExpectUsageError(
      [&] { ParseNpy(Npy("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (1,), }", four), "k"); },
      {"structured dtypes"});
  ExpectUsageError([&] { ParseNpy(Npy("{'descr': '<f4', 'shape': (1,), }", four), "k"); },
                   {"needs the keys"});
  ExpectUsageError(
      [&] { ParseNpy(Npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }", four), "k"); },
      {"4 data bytes", "need 8"});
  ExpectUsageError(
      [&] { ParseNpy(Npy("{'descr': '<f4', 'fortran_order': Maybe, 'shape': (1,), }", four), "k"); },
      {"bad .npy header", "True or False"});
  ExpectUsageError(
      [&] {
        ParseNpy(
            Npy("{'descr': '<f4', 'fortran_order': False, 'shape': (99999999, 99999999, 999999), }", four),
            "k");
      },
      {"shape too large"});
}

}  // namespace
}  // namespace harmodt::data
