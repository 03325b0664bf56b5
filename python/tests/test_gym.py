"""harmodt under Gymnasium 1.x: `import harmodt.gym` registers every task; Gymnasium's own checker
passes on one task of every family (render check included) with no warning but the infinite
observation bounds; the vector env steps exactly as Gymnasium's SyncVectorEnv over the single
envs in every autoreset mode. Uses an installed gymnasium, else the vendored copy beside the project."""
import os
import sys
import warnings

import numpy as np
import pytest

try:
    import gymnasium  # noqa: F401
except ImportError:
    _VENDOR = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "vendor", "gymnasium-1.4.0")
    if not os.path.isdir(_VENDOR):
        pytest.skip("gymnasium is not installed and ../shared/vendor/gymnasium-1.4.0 is absent",
                    allow_module_level=True)
    sys.path.insert(0, os.path.abspath(_VENDOR))

import gymnasium  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

import harmodt  # noqa: E402
import harmodt.gym  # noqa: E402

ONE_TASK_PER_FAMILY = sorted({fam: env_id for env_id, fam, _ in harmodt.gym.env_ids()}.values())
INFINITE_BOUNDS = ("Box observation space minimum value is -infinity",
                   "Box observation space maximum value is infinity")


def test_every_task_of_every_family_is_registered():
    ids = harmodt.gym.env_ids()
    for fam in harmodt.families():
        if "/" not in fam:
            tasks = harmodt.family(fam)["tasks"]
            assert {f"harmodt/{fam}-{t}-v0" for t in tasks} <= {i for i, *_ in ids}
    assert "harmodt/mt10-drawer-open-v0" in gymnasium.registry
    env = gymnasium.make("harmodt/mt10-drawer-open-v0")
    assert isinstance(env.unwrapped, gymnasium.Env)
    assert isinstance(env.observation_space, gymnasium.spaces.Box)
    assert env.spec.max_episode_steps == env.unwrapped.max_episode_steps


@pytest.mark.parametrize("env_id", ONE_TASK_PER_FAMILY)
def test_gymnasium_check_env_passes(env_id):
    env = gymnasium.make(env_id).unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=False)
    others = [str(w.message) for w in caught if not any(b in str(w.message) for b in INFINITE_BOUNDS)]
    assert others == [], others
    env.close()


def test_seeding_follows_gymnasium():
    env = gymnasium.make("harmodt/cheetah-vel-vel-03-v0").unwrapped
    a1, _ = env.reset(seed=123)
    b1, _ = env.reset()
    a2, _ = env.reset(seed=123)
    b2, _ = env.reset()
    np.testing.assert_array_equal(a1, a2)
    np.testing.assert_array_equal(b1, b2)  # a plain reset() continues the seeded generator
    assert not np.array_equal(a1, b1)
    assert env.np_random_seed == 123
    # reset(seed=s) starts the episode the evaluator starts from s
    raw = harmodt.make("cheetah-vel/vel-03")
    s = harmodt.eval_episode_seed(0, 3, 1)
    np.testing.assert_array_equal(raw.reset(seed=s)[0], env.reset(seed=s)[0])


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_vector_env_equals_sync_vector_env(mode):
    """harmodt's vector env against Gymnasium's SyncVectorEnv of single harmodt envs, through episode ends."""
    env_id = "harmodt/cheetah-vel-vel-03-v0"
    n, steps = 3, 450  # episodes of 200 steps: two autoresets per instance
    ours = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                              autoreset_mode=mode.value.replace("Step", "_step").lower())
    theirs = SyncVectorEnv([lambda: gymnasium.make(env_id) for _ in range(n)], autoreset_mode=mode)
    assert isinstance(ours, gymnasium.vector.VectorEnv) and ours.metadata["autoreset_mode"] == mode
    assert ours.single_observation_space == theirs.single_observation_space
    assert ours.observation_space == theirs.observation_space and ours.action_space == theirs.action_space
    o1, i1 = ours.reset(seed=7)
    o2, i2 = theirs.reset(seed=7)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(i1["seed"], i2["seed"])
    rng = np.random.default_rng(0)
    ends = 0
    for t in range(steps):
        act = rng.uniform(-1, 1, (n, 6)).astype(np.float32)
        r1, r2 = ours.step(act), theirs.step(act)
        for x, y in zip(r1[:4], r2[:4]):
            np.testing.assert_array_equal(x, y, err_msg=f"step {t}")
        assert set(r1[4]) == set(r2[4]), (t, set(r1[4]) ^ set(r2[4]))
        for k in r1[4]:
            if k == "final_obs":
                for a, b in zip(r1[4][k], r2[4][k]):
                    assert (a is None and b is None) or np.array_equal(a, b)
            elif not isinstance(r1[4][k], dict):
                np.testing.assert_array_equal(r1[4][k], r2[4][k], err_msg=f"{k} at step {t}")
        done = r1[2] | r1[3]
        ends += int(done.sum())
        if mode == AutoresetMode.DISABLED and done.any():
            o1, _ = ours.reset(options={"reset_mask": done})
            o2, _ = theirs.reset(options={"reset_mask": done})
            np.testing.assert_array_equal(o1, o2)
    assert ends == 2 * n
    ours.close(), theirs.close()


def test_make_vec_refuses_another_time_limit():
    with pytest.raises(ValueError, match="max_episode_steps=50"):
        gymnasium.make_vec("harmodt/cheetah-vel-vel-03-v0", num_envs=2, vectorization_mode="vector_entry_point",
                           max_episode_steps=50)
