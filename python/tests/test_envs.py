"""The Gymnasium API contract of harmodt.Env and harmodt.VectorEnv (run by ctest: `python`)."""
import numpy as np
import pytest

import harmodt


def test_families_and_splits():
    names = harmodt.families()
    assert {"cheetah-vel", "ant-dir", "mt10", "mt50"} <= set(names)
    mt10 = harmodt.family("mt10")
    assert mt10["obs_dim"] == 39 and mt10["act_dim"] == 4
    assert len(mt10["tasks"]) == 10 and mt10["has_success"]
    vel = harmodt.family("cheetah-vel")
    assert len(vel["test_tasks"]) == 5 and not set(vel["test_tasks"]) & set(vel["train_tasks"])
    with pytest.raises(ValueError, match="unknown environment family 'nope'"):
        harmodt.family("nope")


def test_reset_and_step_types_and_shapes():
    env = harmodt.make("mt50/drawer-open", seed=0)
    assert env.observation_space.shape == (39,) and env.action_space.shape == (4,)
    assert env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, -np.ones(4, np.float32))
    np.testing.assert_array_equal(env.action_space.high, np.ones(4, np.float32))
    obs, info = env.reset()
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs.shape == (39,)
    assert isinstance(info, dict) and "seed" in info
    out = env.step(np.zeros(4, np.float32))
    assert len(out) == 5
    obs, reward, terminated, truncated, info = out
    assert obs.shape == (39,) and isinstance(reward, float)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert isinstance(info["success"], bool)
    with pytest.raises(ValueError, match=r"action: expected shape \(4,\), got shape \(3,\)"):
        env.step(np.zeros(3, np.float32))


def rollout(env, seed, steps=15):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(1)
    out = [obs]
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        out.append(obs)
    return np.stack(out)


def test_determinism_under_seeds():
    a, b = harmodt.make("mt10", task="push", seed=3), harmodt.make("mt10", task="push", seed=3)
    np.testing.assert_array_equal(rollout(a, 7), rollout(b, 7))
    assert not np.array_equal(rollout(a, 7)[0], rollout(a, 8)[0]), "the seed sets the random goal"
    # Without a seed, reset() walks make()'s seed stream: the same for the same make seed.
    def first(seed):
        return harmodt.make("mt10", task="push", seed=seed).reset()[0]

    np.testing.assert_array_equal(first(3), first(3))
    assert not np.array_equal(first(3), first(4))
    c = harmodt.make("mt10", task="push", seed=3)
    assert not np.array_equal(c.reset()[0], c.reset()[0]), "each reset() starts a new episode"


def test_truncated_at_the_time_limit_not_terminated():
    env = harmodt.make("cheetah-vel", task="vel-03", seed=0)
    assert env.max_episode_steps == 200
    env.reset()
    flags = [env.step(np.zeros(6, np.float32))[2:4] for _ in range(200)]
    assert all(not t and not u for t, u in flags[:-1])
    assert flags[-1] == (False, True)


def test_nan_action_terminates_with_a_warning():
    env = harmodt.make("cheetah-vel", task="vel-03", seed=0)
    env.reset()
    _, _, terminated, _, info = env.step(np.full(6, np.nan, np.float32))
    assert terminated and info["warning"]


def test_render_returns_rgb():
    env = harmodt.make("mt50/reach", seed=0, width=64, height=48, render_mode="rgb_array")
    assert env.metadata["render_modes"] == ["rgb_array"] and env.metadata["render_fps"] > 0
    env.reset()
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (48, 64, 3)
    assert img.std() > 0, "not a blank frame"
    env.close()
    env.close()  # closing twice is allowed
    with pytest.raises(ValueError, match="closed"):
        env.reset()
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        harmodt.make("mt50/reach").render()


def test_gymnasium_seeding_semantics():
    env = harmodt.make("cheetah-vel", task="vel-03")
    assert env.spec is None and env.unwrapped is env
    a1, info = env.reset(seed=123)
    assert info["seed"] == 123 and env.np_random_seed == 123
    b1, _ = env.reset()
    a2, _ = env.reset(seed=123)
    b2, _ = env.reset()
    np.testing.assert_array_equal(a1, a2)
    np.testing.assert_array_equal(b1, b2)  # a plain reset() continues the generator reset(seed=) seeded
    assert not np.array_equal(a1, b1)
    env.reset(options={})
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"task": "vel-04"})
    with pytest.raises(ValueError, match="seed=-1"):
        env.reset(seed=-1)


def test_spaces_sample_contains_seed():
    box = harmodt.make("mt10", task="reach").action_space
    assert box.seed(5) == [5]
    x = box.sample()
    assert x.dtype == np.float32 and x.shape == (4,) and x in box and box.contains(x)
    box.seed(5)
    np.testing.assert_array_equal(box.sample(), x)
    assert np.full(4, 2, np.float32) not in box and np.zeros(3, np.float32) not in box
    obs_space = harmodt.make("cheetah-vel/vel-03").observation_space  # unbounded: normal samples
    assert obs_space.sample() in obs_space and not obs_space.is_bounded()


def test_family_task_forms_and_names():
    np.testing.assert_array_equal(harmodt.make("cheetah-vel/vel-03").reset(seed=1)[0],
                                  harmodt.make("cheetah-vel", task="vel-03").reset(seed=1)[0])
    with pytest.raises(ValueError, match="no task 'vel-99'.*vel-03"):
        harmodt.make("cheetah-vel/vel-99")
    with pytest.raises(ValueError) as e:
        harmodt.make("nope")
    assert "mt10" in str(e.value) and "mt50/reach" not in str(e.value)


def test_vector_env_rows_equal_single_envs():
    tasks = ["reach", "push", "reach"]
    venv = harmodt.VectorEnv("mt10", tasks=tasks, threads=2)
    assert venv.num_envs == 3 and venv.single_observation_space.shape == (39,)
    assert venv.observation_space.shape == (3, 39) and venv.action_space.shape == (3, 4)
    assert venv.metadata["autoreset_mode"] == "next_step"
    obs, info = venv.reset(seed=11)
    assert obs.shape == (3, 39) and obs.dtype == np.float32
    np.testing.assert_array_equal(info["seed"], [11, 12, 13])  # Gymnasium's seed + i
    singles = [harmodt.make("mt10", task=t) for t in tasks]
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(env.reset(seed=11 + i)[0], obs[i])
    rng = np.random.default_rng(0)
    for _ in range(10):
        acts = rng.uniform(-1, 1, (3, 4)).astype(np.float32)
        obs, rew, term, trunc, infos = venv.step(acts)
        assert rew.shape == (3,) and term.dtype == bool and infos["success"].shape == (3,)
        for i, env in enumerate(singles):
            o, r, *_ = env.step(acts[i])
            np.testing.assert_array_equal(o, obs[i])
            assert r == rew[i]
    with pytest.raises(ValueError, match=r"actions: expected shape \(3, 4\)"):
        venv.step(np.zeros((2, 4), np.float32))


def test_vector_env_next_step_autoreset():
    venv = harmodt.VectorEnv("cheetah-vel/vel-03", num_envs=2)
    single = harmodt.make("cheetah-vel/vel-03")
    venv.reset(seed=4)
    single.reset(seed=4)
    for t in range(200):
        obs, rew, term, trunc, _ = venv.step(np.zeros((2, 6), np.float32))
        o, r, *_ = single.step(np.zeros(6, np.float32))
    assert trunc.all() and not term.any()
    np.testing.assert_array_equal(obs[0], o)  # the last observation of the episode, not a reset one
    obs, rew, term, trunc, info = venv.step(np.full((2, 6), np.nan, np.float32))  # ignored: this step resets
    assert (rew == 0).all() and not (term | trunc).any() and info["_seed"].all()
    np.testing.assert_array_equal(obs[0], single.reset()[0])  # the generator reset(seed=4) seeded
