"""`import harmodt.gym` registers every harmodt task with Gymnasium (1.x), as real gymnasium.Env and
gymnasium.vector.VectorEnv classes with gymnasium.spaces:

    env = gymnasium.make("harmodt/mt10-drawer-open-v0")
    venv = gymnasium.make_vec("harmodt/cheetah-vel-vel-03-v0", num_envs=8, vectorization_mode="vector_entry_point")

Ids are harmodt/<family>-<task>-v0 for every task of every family (mt50's tasks as harmodt/mt50-<task>-v0).
The behaviour, seeding included, is harmodt.Env's and harmodt.VectorEnv's (harmodt/envs.py).
"""
import gymnasium
import numpy as np
from gymnasium import spaces as gym_spaces
from gymnasium.vector import AutoresetMode

from . import _core, envs

_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP,
          "disabled": AutoresetMode.DISABLED}


def _gym_box(box):
    return gym_spaces.Box(low=box.low, high=box.high, shape=box.shape, dtype=np.float32)


class GymEnv(envs.Env, gymnasium.Env):
    """harmodt.Env as a gymnasium.Env, with gymnasium.spaces.Box spaces."""

    def __init__(self, env, task=None, render_mode=None, width=480, height=320):
        envs.Env.__init__(self, env, task=task, render_mode=render_mode, width=width, height=height)
        self.observation_space = _gym_box(self.observation_space)
        self.action_space = _gym_box(self.action_space)


class GymVectorEnv(envs.VectorEnv, gymnasium.vector.VectorEnv):
    """harmodt.VectorEnv as a gymnasium.vector.VectorEnv, with gymnasium.spaces and AutoresetMode."""

    def __init__(self, env, num_envs=None, task=None, tasks=None, threads=1, autoreset_mode="next_step",
                 max_episode_steps=None, render_mode=None):
        if render_mode is not None:
            raise _core.UsageError(f"render_mode={render_mode!r}: harmodt's vector environments do not render")
        if isinstance(autoreset_mode, AutoresetMode):
            autoreset_mode = {v: k for k, v in _MODES.items()}[autoreset_mode]
        envs.VectorEnv.__init__(self, env, num_envs=num_envs, task=task, tasks=tasks, threads=threads,
                                autoreset_mode=autoreset_mode)
        horizon = self._single.max_episode_steps
        if max_episode_steps is not None and max_episode_steps != horizon:
            raise _core.UsageError(f"max_episode_steps={max_episode_steps}: harmodt's vector environments end "
                                   f"episodes at the family's horizon, {horizon}")
        self.metadata = {"autoreset_mode": _MODES[autoreset_mode], "render_modes": []}
        self.single_observation_space = _gym_box(self.single_observation_space)
        self.single_action_space = _gym_box(self.single_action_space)
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)


def env_ids():
    """Every id this module registers, with its family and task."""
    out = []
    for fam in _core.families():
        if "/" in fam:  # mt50/<task> is registered as a task of mt50
            continue
        for task in _core.family(fam)["tasks"]:
            out.append((f"harmodt/{fam}-{task}-v0", fam, task))
    return out


def register_all():
    for env_id, fam, task in env_ids():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point=GymEnv, vector_entry_point=GymVectorEnv,
                           kwargs={"env": fam, "task": task},
                           max_episode_steps=_core.family(fam)["horizon"], disable_env_checker=False)


register_all()
