"""Datasets through numpy: a round trip, and the CLI's checks raised as ValueError."""
import numpy as np
import pytest

import harmodt


def episode(rng, T):
    return {
        "observations": rng.normal(size=(T, 20)).astype(np.float32),
        "actions": rng.uniform(-1, 1, (T, 6)).astype(np.float32),
        "rewards": rng.normal(size=T).astype(np.float32),
        "terminals": np.zeros(T, bool),
        "truncations": np.eye(1, T, T - 1, dtype=bool)[0],
    }


def make_dataset(rng):
    return {
        "family": "cheetah-vel", "obs_dim": 20, "act_dim": 6, "quality": "near-optimal",
        "return_scale": 500.0, "target_return": 0.0,
        "tasks": {
            "vel-00": {"params": {"goal_velocity": 0.075}, "episodes": [episode(rng, 7), episode(rng, 3)],
                       "prompts": [episode(rng, 5)]},
            "vel-01": {"episodes": [episode(rng, 4)]},
        },
    }


def test_round_trip(tmp_path):
    ds = make_dataset(np.random.default_rng(0))
    path = str(tmp_path / "d.h5")
    harmodt.write_dataset(path, ds)
    back = harmodt.read_dataset(path)
    assert back["family"] == "cheetah-vel" and back["obs_dim"] == 20 and back["horizon"] == 7
    assert list(back["tasks"]) == ["vel-00", "vel-01"]
    assert back["tasks"]["vel-00"]["params"] == {"goal_velocity": 0.075}
    for name, task in ds["tasks"].items():
        for kind in ("episodes", "prompts"):
            for a, b in zip(task.get(kind, []), back["tasks"][name][kind], strict=True):
                for key in ("observations", "actions", "rewards", "terminals", "truncations"):
                    np.testing.assert_array_equal(a[key], b[key])
                assert not b["success"].any()


def test_default_horizon_covers_prompts_longer_than_every_episode(tmp_path):
    rng = np.random.default_rng(2)
    ds = make_dataset(rng)
    ds["tasks"]["vel-01"]["prompts"] = [episode(rng, 9)]  # longer than every training episode (7 at most)
    path = str(tmp_path / "p.h5")
    harmodt.write_dataset(path, ds)
    back = harmodt.read_dataset(path)
    assert back["horizon"] == 9
    assert len(back["tasks"]["vel-01"]["prompts"][0]["rewards"]) == 9


def test_bad_input_names_the_cause(tmp_path):
    ds = make_dataset(np.random.default_rng(1))
    ds["tasks"]["vel-01"]["episodes"][0]["actions"] = np.zeros((4, 5), np.float32)
    with pytest.raises(ValueError, match=r"task 'vel-01', episode 0: key 'actions' has 20 values, expected 4 x 6"):
        harmodt.write_dataset(str(tmp_path / "x.h5"), ds)
    ds = make_dataset(np.random.default_rng(1))
    ds["tasks"]["vel-00"]["episodes"][1]["rewards"][0] = 1e30
    with pytest.raises(ValueError, match="above 1e\\+06"):
        harmodt.write_dataset(str(tmp_path / "y.h5"), ds)
    assert not (tmp_path / "x.h5").exists() and not (tmp_path / "y.h5").exists()
    with pytest.raises(ValueError, match="nope.h5"):
        harmodt.read_dataset(str(tmp_path / "nope.h5"))
