// End-to-end tests of `harmodt data stats | import-npz | reseal` through the built binary
// (HARMODT_BIN): exit code 0 with correct output, exit code 2 and a named file on bad input.
#include <fmt/format.h>
#include <hdf5.h>
#include <sys/stat.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "data_test_util.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/npz_import.h"

namespace harmodt::data {
namespace {

using testing::TempDir;

std::string Bin() {
  const char* bin = std::getenv("HARMODT_BIN");
  return bin ? bin : "";
}

// Runs `harmodt ARGS`, capturing stdout and stderr into files of `dir`; returns the exit code.
int Harmodt(const TempDir& dir, const std::string& args, std::string* out = nullptr,
            std::string* err = nullptr) {
  const int rc = testing::Run(Bin() + " " + args + " >" + dir.File("out.txt") + " 2>" + dir.File("err.txt"));
  if (out) *out = testing::ReadFile(dir.File("out.txt"));
  if (err) *err = testing::ReadFile(dir.File("err.txt"));
  return rc;
}

class CliData : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_FALSE(Bin().empty()) << "HARMODT_BIN is not set (run through ctest)"; }
  TempDir dir_;
};

TEST_F(CliData, StatsJsonMatchesTheLibrary) {
  const Dataset ds = testing::MakeDataset(41);
  WriteHdf5(dir_.File("d.h5"), ds);
  std::string out;
  ASSERT_EQ(Harmodt(dir_, "data stats " + dir_.File("d.h5") + " --json", &out), 0);
  const auto j = nlohmann::json::parse(out);
  ASSERT_EQ(j.size(), 3u);
  for (const auto& t : ds.tasks) {
    const ReturnStats r = ComputeReturnStats(t);
    ASSERT_TRUE(j.contains(t.name)) << out;
    EXPECT_EQ(j[t.name]["episodes"].get<int64_t>(), r.episodes);
    EXPECT_EQ(j[t.name]["transitions"].get<int64_t>(), r.transitions);
    EXPECT_DOUBLE_EQ(j[t.name]["mean_return"].get<double>(), r.mean_return);
    EXPECT_DOUBLE_EQ(j[t.name]["max_return"].get<double>(), r.max_return);
    EXPECT_DOUBLE_EQ(j[t.name]["success_share"].get<double>(), r.success_share);
  }
  ASSERT_EQ(Harmodt(dir_, "data stats " + dir_.File("d.h5"), &out), 0);
  EXPECT_NE(out.find("vel-0.5"), std::string::npos);
  EXPECT_NE(out.find("mean_return"), std::string::npos);
}

TEST_F(CliData, BadInputExitsWithCodeTwo) {
  std::string err;
  EXPECT_EQ(Harmodt(dir_, "data stats " + dir_.File("nope.h5"), nullptr, &err), 2);
  EXPECT_NE(err.find("nope.h5"), std::string::npos) << err;
  EXPECT_NE(err.find("no such file"), std::string::npos) << err;
  testing::WriteFile(dir_.File("text.h5"), "hello");
  EXPECT_EQ(Harmodt(dir_, "data stats " + dir_.File("text.h5"), nullptr, &err), 2);
  EXPECT_NE(err.find("not an HDF5 file"), std::string::npos) << err;
  EXPECT_EQ(
      Harmodt(dir_, "data import-npz " + dir_.File("nodir") + " --out " + dir_.File("x.h5"), nullptr, &err),
      2);
  EXPECT_NE(err.find("not a directory"), std::string::npos) << err;
  EXPECT_EQ(Harmodt(dir_, "data import-npz " + dir_.path().string()), 2);  // --out missing
  EXPECT_EQ(Harmodt(dir_, "data"), 2);
  EXPECT_FALSE(std::filesystem::exists(dir_.File("x.h5")));
}

TEST_F(CliData, DamagedChecksumHeaderExitsWithCodeTwo) {
  // A flipped magic byte used to make the file "unsealed", so a data flip passed unnoticed.
  const std::string path = dir_.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(43));
  std::string b = testing::ReadFile(path);
  b[0] ^= 0x01;
  b[b.size() - 64] ^= 0x40;
  testing::WriteFile(path, b);
  std::string out, err;
  EXPECT_EQ(Harmodt(dir_, "data stats " + path, &out, &err), 2);
  EXPECT_NE(err.find(path), std::string::npos) << err;
  EXPECT_NE(err.find("damaged checksum header"), std::string::npos) << err;
  EXPECT_EQ(out, "");
  // A file without user block (as h5py writes) is read, in a child process of the CLI.
  WriteHdf5(path, testing::MakeDataset(43), WriteHdf5Options{/*seal=*/false});
  EXPECT_EQ(Harmodt(dir_, "data stats " + path + " --json", &out, &err), 0) << err;
  EXPECT_EQ(nlohmann::json::parse(out).size(), 3u);
}

TEST_F(CliData, ExtremeRewardsAreRefusedUnlessAllowed) {
  const std::string path = dir_.File("d.h5");
  std::string out, err;
  Dataset ds = testing::MakeDataset(44);
  ds.tasks[0].episodes[0].rewards[0] = 2.1e38f;
  WriteHdf5(path, ds);
  EXPECT_EQ(Harmodt(dir_, "data stats " + path, &out, &err), 2);
  EXPECT_NE(err.find("above 1e+06"), std::string::npos) << err;
  EXPECT_EQ(Harmodt(dir_, "data stats --allow-extreme-values --json " + path, &out, &err), 0) << err;
  EXPECT_GT(nlohmann::json::parse(out)["vel-2.5"]["max_return"].get<double>(), 1e38);
}

TEST_F(CliData, ResealRepairsAnEditedFile) {
  const std::string path = dir_.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(42));
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t a = H5Aopen(f, "return_scale", H5P_DEFAULT);
  const double scale = 250;
  H5Awrite(a, H5T_NATIVE_DOUBLE, &scale);
  H5Aclose(a);
  H5Fclose(f);
  std::string err;
  EXPECT_EQ(Harmodt(dir_, "data stats " + path, nullptr, &err), 2);
  EXPECT_NE(err.find("checksum mismatch"), std::string::npos) << err;
  EXPECT_EQ(Harmodt(dir_, "data reseal " + path), 0);
  EXPECT_EQ(ReadHdf5(path).return_scale, 250);
}

TEST_F(CliData, ImportNpzWritesAReadableFile) {
  std::filesystem::create_directories(dir_.path() / "npz" / "reach");
  ASSERT_EQ(testing::RunPython(dir_,
                               "import sys, numpy as np\n"
                               "for i in range(3): np.savez_compressed(f'{sys.argv[1]}/{i}.npz', "
                               "observations=np.ones((5, 39)), actions=np.zeros((5, 4)), "
                               "rewards=np.full(5, 2.0), dones=np.zeros(5))\n",
                               (dir_.path() / "npz" / "reach").string()),
            0);
  std::string out;
  ASSERT_EQ(Harmodt(dir_,
                    "data import-npz " + dir_.File("npz") + " --out " + dir_.File("mw.h5") +
                        " --family mt50 --return-scale 1000 --target-return 4500 --horizon 500",
                    &out),
            0);
  const Dataset ds = ReadHdf5(dir_.File("mw.h5"));
  EXPECT_EQ(ds.family, "mt50");
  EXPECT_NE(out.find("5 best-return episodes as prompts"), std::string::npos) << out;
  EXPECT_EQ(ds.obs_dim, 39);
  EXPECT_EQ(ds.horizon, 500);
  EXPECT_EQ(ds.return_scale, 1000);
  EXPECT_EQ(ds.target_return, 4500);
  EXPECT_EQ(ds.tasks[0].episodes.size(), 3u);
  EXPECT_EQ(ds.tasks[0].episodes[2].Return(), 10.0);
}

// Actions outside the family's action space (here cheetah-vel's [-1, 1]^6) are warned about, by
// `data stats` and by `train`; actions inside it are not.
TEST_F(CliData, StatsWarnsOnActionsOutsideTheActionSpace) {
  Dataset ds = testing::MakeDataset(41, 20, 6);
  for (auto& t : ds.tasks)
    for (auto* eps : {&t.episodes, &t.prompts})
      for (auto& e : *eps)
        for (float& a : e.actions) a = std::clamp(a, -1.0f, 1.0f);
  WriteHdf5(dir_.File("in.h5"), ds);
  std::string err;
  ASSERT_EQ(Harmodt(dir_, "data stats " + dir_.File("in.h5"), nullptr, &err), 0);
  EXPECT_EQ(err.find("outside the action space"), std::string::npos) << err;

  ds.tasks[1].episodes[0].actions[6 + 3] = 1.5f;  // step 1, dim 3
  ds.tasks[2].episodes[0].actions[0] = -1.25f;
  WriteHdf5(dir_.File("out.h5"), ds);
  ASSERT_EQ(Harmodt(dir_, "data stats " + dir_.File("out.h5"), nullptr, &err), 0);
  int64_t values = 0;
  for (const auto& t : ds.tasks) {
    for (const auto& e : t.episodes) values += static_cast<int64_t>(e.actions.size());
    for (const auto& e : t.prompts) values += static_cast<int64_t>(e.actions.size());
  }
  EXPECT_NE(
      err.find(fmt::format("2 of {} action values lie outside the action space of cheetah-vel", values)),
      std::string::npos)
      << err;
  EXPECT_NE(err.find("the farthest is 1.5 (task vel-0.5, dim 3)"), std::string::npos) << err;
}

// import-npz names the family that `eval` needs: inferred from the task folders, checked when
// given, and a warning (not a silent default) when no harmodt family has the tasks.
TEST_F(CliData, ImportNpzInfersOrChecksTheFamily) {
  const auto write = [&](const std::string& task) {
    std::filesystem::create_directories(dir_.path() / task / task);
    ASSERT_EQ(testing::RunPython(dir_,
                                 "import sys, numpy as np\n"
                                 "np.savez(f'{sys.argv[1]}/0.npz', observations=np.ones((4, 39)), "
                                 "actions=np.zeros((4, 4)), rewards=np.ones(4), dones=np.zeros(4))\n",
                                 (dir_.path() / task / task).string()),
              0);
  };
  write("reach");
  write("my-task");
  std::string out, err;
  ASSERT_EQ(Harmodt(dir_, "data import-npz " + dir_.File("reach") + " --out " + dir_.File("a.h5"), &out), 0);
  EXPECT_EQ(ReadHdf5(dir_.File("a.h5")).family, "mt50/reach");
  EXPECT_NE(out.find("family mt50/reach: inferred"), std::string::npos) << out;

  ASSERT_EQ(
      Harmodt(dir_, "data import-npz " + dir_.File("my-task") + " --out " + dir_.File("b.h5"), &out, &err),
      0);
  EXPECT_EQ(ReadHdf5(dir_.File("b.h5")).family, kImportFamily);
  EXPECT_NE(err.find("warning: no environment family has tasks named like the folders"), std::string::npos)
      << err;
  EXPECT_NE(err.find("--family NAME"), std::string::npos) << err;

  EXPECT_EQ(
      Harmodt(dir_, "data import-npz " + dir_.File("my-task") + " --family mt50 --out " + dir_.File("c.h5"),
              nullptr, &err),
      2);
  EXPECT_NE(err.find("--family mt50: it has no task 'my-task'"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir_.File("c.h5")));

  ASSERT_EQ(
      Harmodt(dir_,
              "data import-npz " + dir_.File("my-task") + " --family other-suite --out " + dir_.File("d.h5"),
              nullptr, &err),
      0);
  EXPECT_EQ(ReadHdf5(dir_.File("d.h5")).family, "other-suite");
  EXPECT_NE(err.find("'other-suite' is not one of harmodt's environment families"), std::string::npos) << err;
}

// One task folder whose 0.npz `python` writes (argv[1]: the file), for the import tests below.
std::string NpzFolder(const TempDir& dir, const std::string& name, const std::string& python) {
  std::filesystem::create_directories(dir.path() / name / "t");
  EXPECT_EQ(testing::RunPython(dir, "import sys, zipfile, struct, numpy as np\n" + python,
                               (dir.path() / name / "t" / "0.npz").string()),
            0);
  return dir.File(name);
}

// The FIFO (an open would block), a header claiming 7.8 GB under `ulimit -v` (an allocation would
// fail: exit 1 before), and the memory cap flag: each exit code 2 naming the file, quickly.
TEST_F(CliData, ImportNpzRefusesFifosAndBombsWithCodeTwo) {
  std::filesystem::create_directories(dir_.path() / "fifo" / "t");
  ASSERT_EQ(mkfifo(dir_.File("fifo/t/0.npz").c_str(), 0600), 0);
  std::string err;
  EXPECT_EQ(
      Harmodt(dir_, "data import-npz " + dir_.File("fifo") + " --out " + dir_.File("f.h5"), nullptr, &err),
      2);
  EXPECT_NE(err.find(dir_.File("fifo/t/0.npz") + "': task 't': the episode file is a FIFO"),
            std::string::npos)
      << err;
  const std::string huge =
      NpzFolder(dir_, "huge",
                "h = b\"{'descr': '<f4', 'fortran_order': False, 'shape': (25000000, 39), }\\n\"\n"
                "z = zipfile.ZipFile(sys.argv[1], 'w', zipfile.ZIP_DEFLATED)\n"
                "z.writestr('observations.npy', b'\\x93NUMPY\\x01\\x00' + struct.pack('<H', "
                "len(h)) + h + bytes(4096))\n");
  const std::string cmd = "data import-npz " + huge + " --out " + dir_.File("h.h5");
  EXPECT_EQ(testing::Run("bash -c 'ulimit -v 6291456; " + Bin() + " " + cmd + "' 2>" + dir_.File("err.txt")),
            2);
  err = testing::ReadFile(dir_.File("err.txt"));
  EXPECT_NE(err.find(huge + "/t/0.npz': key 'observations': its array of 975000000 values"),
            std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  const std::string big = NpzFolder(dir_, "big",
                                    "T = 100000\nnp.savez(sys.argv[1], observations=np.ones((T, 2)), "
                                    "actions=np.zeros((T, 1)), rewards=np.ones(T), terminals=np.zeros(T))\n");
  EXPECT_EQ(Harmodt(dir_, "data import-npz " + big + " --max-episode-mb 1 --out " + dir_.File("b.h5"),
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("over what is left of the memory cap (1.0 MiB)"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir_.File("b.h5")));
  EXPECT_EQ(Harmodt(dir_, "data import-npz " + big + " --max-episode-mb 8 --out " + dir_.File("b.h5")), 0);
  EXPECT_EQ(ReadHdf5(dir_.File("b.h5")).Transitions(), 100000);
  EXPECT_EQ(Harmodt(dir_, "data import-npz " + big + " --max-episode-mb 0 --out " + dir_.File("c.h5"),
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("--max-episode-mb"), std::string::npos) << err;
}

// reseal says what it checked and what it could not verify; a zeroed chunk is refused by stats
// and reseal unless --allow-zero-chunks.
TEST_F(CliData, ResealReportsWhatItCouldNotVerifyAndRefusesZeroChunks) {
  const std::string path = dir_.File("h5py.h5");
  ASSERT_EQ(testing::RunPython(dir_, testing::kH5pyWriteScript, path), 0);
  std::string out, err;
  ASSERT_EQ(Harmodt(dir_, "data reseal " + path, &out, &err), 0) << err;
  EXPECT_NE(out.find("checked: the schema"), std::string::npos) << out;
  EXPECT_NE(out.find("2 chunks of 2 chunked datasets stored"), std::string::npos) << out;
  EXPECT_NE(out.find("Not verifiable without the old checksum: a value changed within those bounds"),
            std::string::npos)
      << out;
  const std::string zeros = dir_.File("zeros.h5");
  ASSERT_EQ(
      testing::RunPython(dir_,
                         "import sys, h5py, numpy as np\n"
                         "f = h5py.File(sys.argv[1], 'w')\n"
                         "f.attrs.update(format='harmodt-dataset', format_version=1, family='x', obs_dim=3, "
                         "act_dim=1, collector='h5py', quality='', seed=0, horizon=100, return_scale=1.0, "
                         "target_return=0.0, num_tasks=1)\n"
                         "g = f.create_group('tasks/a'); g.attrs['name'] = 'a'; g.attrs['index'] = 0\n"
                         "e = g.create_group('episodes')\n"
                         "o = np.arange(300.0).reshape(100, 3) + 1; o[40:60] = 0\n"
                         "e.create_dataset('observations', data=o, chunks=(20, 3), compression='gzip')\n"
                         "e['actions'] = np.zeros((100, 1)); e['rewards'] = np.zeros(100)\n"
                         "for k in ('terminals', 'truncations', 'success'): e[k] = np.zeros(100, np.uint8)\n"
                         "e['episode_offsets'] = np.array([0, 100])\n",
                         zeros),
      0);
  EXPECT_EQ(Harmodt(dir_, "data stats " + zeros, nullptr, &err), 2);
  EXPECT_NE(err.find("rows 40..59 (one chunk) are all exactly 0"), std::string::npos) << err;
  EXPECT_EQ(Harmodt(dir_, "data reseal " + zeros, nullptr, &err), 2);
  EXPECT_EQ(Harmodt(dir_, "data reseal --allow-zero-chunks " + zeros, &out, &err), 0) << err;
  EXPECT_NE(out.find("1 all-zero chunks of observations were kept"), std::string::npos) << out;
  EXPECT_EQ(Harmodt(dir_, "data stats " + zeros), 0);  // sealed now: its checksum verifies it
}

}  // namespace
}  // namespace harmodt::data
