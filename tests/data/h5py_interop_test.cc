// Interop with Debian's python3-h5py: h5py reads a file harmodt wrote (values checked against a
// raw dump), and harmodt reads a file h5py wrote by following docs/data-format.md.
#include <fstream>

#include "data_test_util.h"
#include "harmodt/data/hdf5_io.h"

namespace harmodt::data {
namespace {

using testing::TempDir;

constexpr char kCheckScript[] = R"PY(
import sys, h5py, numpy as np
path, raw = sys.argv[1], sys.argv[2]
f = h5py.File(path, "r")
a = f.attrs
assert a["format"] == "harmodt-dataset", a["format"]
assert a["format_version"] == 1 and a["obs_dim"] == 4 and a["act_dim"] == 2
assert a["family"] == "cheetah-vel" and a["collector"] == "sac" and a["quality"] == "near-optimal"
assert int(a["seed"]) == 0xFEDCBA9876543210 and a["return_scale"] == 500.0 and a["target_return"] == -12.5
order = sorted(f["tasks"], key=lambda n: f["tasks"][n].attrs["index"])
assert order == ["vel-2.5", "vel-0.5", "goal_7"], order
t = f["tasks/vel-0.5"]
assert t.attrs["name"] == "vel-0.5" and t.attrs["dir"] == -1.0
want = np.fromfile(raw, dtype="<f4")
ep = t["episodes"]
got = np.concatenate([ep["observations"][:].ravel(), ep["actions"][:].ravel(), ep["rewards"][:]])
assert got.dtype == np.float32 and np.array_equal(got.view(np.uint32), want.view(np.uint32)), "values differ"
off = ep["episode_offsets"][:]
assert off[0] == 0 and off[-1] == ep["observations"].shape[0] and np.all(np.diff(off) > 0)
assert set(np.unique(ep["terminals"][:])) <= {0, 1}
assert t["prompts/episode_offsets"][:].tolist() == [0, 7, 10]
assert "prompts" not in f["tasks/vel-2.5"]
print("h5py ok")
)PY";

TEST(H5pyInterop, H5pyReadsWhatHarmodtWrote) {
  TempDir dir;
  const Dataset ds = testing::MakeDataset(21);
  WriteHdf5(dir.File("d.h5"), ds);
  std::ofstream raw(dir.File("raw.f32"), std::ios::binary);
  std::vector<float> all;
  for (auto field : {&Episode::obs, &Episode::actions, &Episode::rewards})
    for (const auto& e : ds.tasks[1].episodes) all.insert(all.end(), (e.*field).begin(), (e.*field).end());
  raw.write(reinterpret_cast<const char*>(all.data()), static_cast<std::streamsize>(all.size() * 4));
  raw.close();
  EXPECT_EQ(testing::RunPython(dir, kCheckScript, dir.File("d.h5") + " " + dir.File("raw.f32")), 0);
}

TEST(H5pyInterop, HarmodtReadsWhatH5pyWrote) {
  TempDir dir;
  ASSERT_EQ(testing::RunPython(dir, testing::kH5pyWriteScript, dir.File("py.h5")), 0);
  const Dataset ds = ReadHdf5(dir.File("py.h5"));
  ASSERT_EQ(ds.tasks.size(), 2u);
  EXPECT_EQ(ds.tasks[0].name, "reach");  // index 0
  EXPECT_EQ(ds.tasks[1].name, "push");
  EXPECT_EQ(ds.tasks[0].params.at("goal_x"), 0.25);
  EXPECT_EQ(ds.target_return, 4500);
  const Episode& e = ds.tasks[1].episodes[1];
  ASSERT_EQ(e.length, 3);
  EXPECT_EQ(e.obs[0], 9.0f / 4);
  EXPECT_EQ(ds.tasks[0].episodes[1].obs[8], 17.0f / 4 + 1);
  EXPECT_EQ(e.actions[2], -0.5f);
  EXPECT_EQ(e.rewards, (std::vector<float>{3, 4, 5}));
  EXPECT_EQ(ds.tasks[1].episodes[0].terminals, (std::vector<uint8_t>{0, 0, 1}));
  EXPECT_EQ(e.truncations, (std::vector<uint8_t>{0, 0, 1}));
  EXPECT_EQ(ds.tasks[1].episodes[0].success, (std::vector<uint8_t>{0, 1, 1}));
}

}  // namespace
}  // namespace harmodt::data
