"""harmodt.make and harmodt.VectorEnv: harmodt's environments with the Gymnasium 1.x API, without
needing Gymnasium (harmodt.gym registers them with Gymnasium when it is installed).

Seeding is Gymnasium's: reset(seed=s) seeds the environment's np_random and starts the episode from
s (the seed the evaluator gives an episode, harmodt.eval_episode_seed); a plain reset() draws the
next episode's seed from np_random, so it continues that generator. VectorEnv instance i behaves
as an Env reset with seed s + i, and autoresets as Gymnasium's vector API documents
(autoreset_mode "next_step", "same_step" or "disabled").
"""
import numpy as np

from . import _core, spaces

_SEED_BOUND = 2**63 - 1  # episode seeds drawn from np_random lie in [0, 2^63 - 1)


def _episode_seed(rng):
    return int(rng.integers(_SEED_BOUND))


def _check_seed(seed, name="seed"):
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise _core.UsageError(f"{name}={seed!r}: expected a non-negative int or None")
    return int(seed)


def _box(raw):
    return spaces.Box(raw.low, raw.high)


class Env:
    """One environment: reset(seed=None, options=None) -> (obs, info), step(action) -> (obs, reward,
    terminated, truncated, info), render() (render_mode "rgb_array"), close(). info["success"] is the
    task's success; reset's info["seed"] the episode's seed."""

    metadata = {"render_modes": ["rgb_array"]}
    spec = None
    _np_random = None
    _np_random_seed = None

    def __init__(self, env, task=None, seed=None, render_mode=None, width=480, height=320):
        if render_mode not in (None, "rgb_array"):
            raise _core.UsageError(f"render_mode={render_mode!r}: expected None or 'rgb_array'")
        self._raw = _core.RawEnv(env, task, width, height)
        self.render_mode = render_mode
        self.observation_space = _box(self._raw.observation_space)
        self.action_space = _box(self._raw.action_space)
        self.metadata = dict(type(self).metadata, render_fps=1.0 / self._raw.control_dt)
        self._closed = False
        if seed is not None:  # plain reset()s are then reproducible from the first one
            self._np_random, self._np_random_seed = np.random.default_rng(_check_seed(seed)), seed

    @property
    def np_random(self):
        """The environment's generator (seeded by reset(seed=...); random entropy until then)."""
        if self._np_random is None:
            self._np_random_seed = int(np.random.SeedSequence().entropy) % _SEED_BOUND
            self._np_random = np.random.default_rng(self._np_random_seed)
        return self._np_random

    @np_random.setter
    def np_random(self, value):
        self._np_random, self._np_random_seed = value, -1

    @property
    def np_random_seed(self):
        self.np_random  # noqa: B018 (creates the generator when unset, as Gymnasium does)
        return self._np_random_seed

    def reset(self, *, seed=None, options=None):
        self._require_open()
        if options is not None and (not isinstance(options, dict) or options):
            raise _core.UsageError(f"reset(options={options!r}): harmodt environments take no options")
        seed = _check_seed(seed)
        if seed is not None:
            self._np_random, self._np_random_seed = np.random.default_rng(seed), seed
        episode = seed if seed is not None else _episode_seed(self.np_random)
        return self._raw.reset(episode), {"seed": episode}

    def step(self, action):
        self._require_open()
        return self._raw.step(action)

    def render(self):
        """The current frame as an RGB array [height, width, 3] (render_mode "rgb_array")."""
        self._require_open()
        if self.render_mode is None:
            raise _core.UsageError("render(): make the environment with render_mode='rgb_array'")
        return self._raw.render()

    def close(self):
        """Frees the renderer; later calls but close() raise. Closing twice is allowed."""
        if not self._closed:
            self._raw.close()
            self._closed = True

    def _require_open(self):
        if self._closed:
            raise _core.UsageError(f"{self!r} is closed")

    @property
    def unwrapped(self):
        return self

    task = property(lambda self: self._raw.task)
    family = property(lambda self: self._raw.family)
    max_episode_steps = property(lambda self: self._raw.max_episode_steps)

    def __enter__(self):
        return self

    def __exit__(self, *args):
        self.close()
        return False

    def __repr__(self):
        return f"<harmodt.Env {self.family}/{self.task}>"


def make(env, task=None, seed=None, render_mode=None, width=480, height=320):
    """make('mt10', task='drawer-open'), make('mt50/drawer-open') or make('cheetah-vel/vel-03').
    seed= seeds np_random at once (plain reset()s reproducible); width/height size render()."""
    return Env(env, task=task, seed=seed, render_mode=render_mode, width=width, height=height)


AUTORESET_MODES = ("next_step", "same_step", "disabled")


def _tasks_of(env, task, tasks, num_envs):
    """The family and one task name per instance, from make()'s forms and num_envs."""
    if env in _core.families():  # "mt10", or a one-task family such as "mt50/reach"
        fam_name, named = env, None
    else:
        fam_name, _, named = env.partition("/")
        named = named or None
    fam = _core.family(fam_name)  # UsageError naming the known families
    if named is not None and task is not None and task != named:
        raise _core.UsageError(f"VectorEnv: env='{env}' names task '{named}', but task='{task}'")
    task = task if task is not None else named
    if tasks is not None:
        if task is not None:
            raise _core.UsageError("VectorEnv: give task= (one task for every instance) or tasks=, not both")
        if num_envs is not None and num_envs != len(tasks):
            raise _core.UsageError(f"VectorEnv: num_envs={num_envs} but {len(tasks)} tasks")
        return fam_name, list(tasks)
    if task is None:
        if len(fam["tasks"]) != 1:
            raise _core.UsageError(f"VectorEnv: '{env}' has {len(fam['tasks'])} tasks: pass task=NAME or "
                                   f"tasks=[...] (one per instance)")
        task = fam["tasks"][0]
    n = 1 if num_envs is None else num_envs
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise _core.UsageError(f"VectorEnv: num_envs={num_envs!r}: expected a positive int")
    return fam_name, [task] * int(n)


def add_info(infos, info, i, n):
    """Gymnasium's vector info layout: infos[key][i] = info[key] and the mask infos["_" + key][i] =
    True, dicts recursively, arrays of the value's type (object arrays for other values)."""
    for key, value in info.items():
        if key == "final_obs":  # one observation per ended instance, in an object array
            array = infos.get(key, np.full(n, None, dtype=object))
            array[i] = value
        elif isinstance(value, dict):
            array = add_info(infos.get(key, {}), value, i, n)
        else:
            array = infos.get(key)
            if array is None:
                if type(value) in (int, float, bool) or isinstance(value, np.number):
                    array = np.zeros(n, dtype=type(value))
                elif isinstance(value, np.ndarray):
                    array = np.zeros((n,) + value.shape, dtype=value.dtype)
                else:
                    array = np.full(n, None, dtype=object)
            array[i] = value
        mask = infos.get("_" + key, np.zeros(n, dtype=np.bool_))
        mask[i] = True
        infos[key], infos["_" + key] = array, mask
    return infos


class VectorEnv:
    """num_envs instances stepped together on `threads` threads, with the Gymnasium 1.x vector API:
    VectorEnv("mt10", tasks=["reach", "push"]), VectorEnv("cheetah-vel/vel-03", num_envs=8) or
    VectorEnv("mt10", task="reach", num_envs=4). reset(seed=s) seeds instance i with s + i (or a
    list of seeds); step(actions [N, A]) -> (obs [N, S], rewards, terminations, truncations, infos).
    autoreset_mode: "next_step" (Gymnasium's default: the step after an episode ends resets that
    instance, ignoring its action, with reward 0), "same_step" (the reset happens in the ending step;
    infos["final_obs"] and infos["final_info"] hold the last observation and info) or "disabled"
    (reset(options={"reset_mask": mask}) restarts finished instances)."""

    spec = None
    render_mode = None
    _np_random = None
    _np_random_seed = None

    def __init__(self, env, num_envs=None, task=None, tasks=None, threads=1, autoreset_mode="next_step"):
        if autoreset_mode not in AUTORESET_MODES:
            raise _core.UsageError(f"autoreset_mode={autoreset_mode!r}: expected one of {AUTORESET_MODES}")
        family, self.tasks = _tasks_of(env, task, tasks, num_envs)
        self._raw = _core.RawVectorEnv(family, self.tasks, threads)
        self._single = Env(family, task=self.tasks[0])  # the spaces, which every task of a family shares
        self.num_envs = len(self.tasks)
        self.autoreset_mode = autoreset_mode
        self.metadata = {"autoreset_mode": autoreset_mode, "render_modes": []}
        self.single_observation_space = self._single.observation_space
        self.single_action_space = self._single.action_space
        self.observation_space = spaces.batch(self.single_observation_space, self.num_envs)
        self.action_space = spaces.batch(self.single_action_space, self.num_envs)
        self.closed = False
        self._rngs = [None] * self.num_envs  # each instance's np_random, as a single Env's
        self._needs_reset = np.zeros(self.num_envs, dtype=np.bool_)
        self._obs = None

    @property
    def np_random(self):
        if self._np_random is None:
            self._np_random_seed = int(np.random.SeedSequence().entropy) % _SEED_BOUND
            self._np_random = np.random.default_rng(self._np_random_seed)
        return self._np_random

    @property
    def np_random_seed(self):
        self.np_random  # noqa: B018
        return self._np_random_seed

    def _seed_of(self, i, seed):
        """Instance i's episode seed: `seed` (which re-seeds its generator) or its generator's next."""
        if seed is not None:
            self._rngs[i] = np.random.default_rng(seed)
            return seed
        if self._rngs[i] is None:
            self._rngs[i] = np.random.default_rng(self.np_random.integers(_SEED_BOUND))
        return _episode_seed(self._rngs[i])

    def _seeds(self, seed):
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            _check_seed(seed)
            self._np_random, self._np_random_seed = np.random.default_rng(int(seed)), int(seed)
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise _core.UsageError(f"reset(seed=[...]): {len(seeds)} seeds for num_envs={self.num_envs}")
        return [_check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)]

    def reset(self, *, seed=None, options=None):
        self._require_open()
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if options:
            raise _core.UsageError(f"reset(options=...): unknown keys {sorted(options)} (only 'reset_mask')")
        seeds = self._seeds(seed)
        infos = {}
        if mask is None:
            episode = [self._seed_of(i, s) for i, s in enumerate(seeds)]
            self._obs = self._raw.reset_all(episode)
            self._needs_reset[:] = False
            for i, e in enumerate(episode):
                add_info(infos, {"seed": e}, i, self.num_envs)
            return self._obs.copy(), infos
        mask = np.asarray(mask)
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
            raise _core.UsageError(f"reset(options={{'reset_mask': ...}}): expected a bool array of shape "
                                   f"({self.num_envs},) with a True value")
        for i in np.flatnonzero(mask):
            self._reset_one(int(i), seeds[i], infos)
        return self._obs.copy(), infos

    def _reset_one(self, i, seed, infos):
        e = self._seed_of(i, seed)
        self._obs[i] = self._raw.reset_one(i, e)
        self._needs_reset[i] = False
        add_info(infos, {"seed": e}, i, self.num_envs)

    def step(self, actions):
        self._require_open()
        if self._obs is None:
            raise _core.UsageError("step() before reset()")
        if self.autoreset_mode == "disabled" and self._needs_reset.any():
            raise _core.UsageError(f"step(): instances {np.flatnonzero(self._needs_reset).tolist()} ended; "
                                   "reset them with reset(options={'reset_mask': mask}) first (autoreset_mode "
                                   "'disabled')")
        waiting = self._needs_reset.copy()  # next_step: ended at the previous step, so not stepped now
        self._obs, rewards, terms, truncs, raw_infos = self._raw.step(np.asarray(actions, dtype=np.float32))
        ended = terms | truncs
        infos = {}
        for i, info in enumerate(raw_infos):
            if waiting[i]:
                self._reset_one(i, None, infos)
            elif self.autoreset_mode == "same_step" and ended[i]:
                add_info(infos, {"final_obs": self._obs[i].copy(), "final_info": info}, i, self.num_envs)
                self._reset_one(i, None, infos)
            else:
                add_info(infos, info, i, self.num_envs)
        self._needs_reset = ended if self.autoreset_mode != "same_step" else np.zeros_like(ended)
        return self._obs.copy(), rewards, terms, truncs, infos

    def close(self):
        if not self.closed:
            self._single.close()
            self.closed = True

    def _require_open(self):
        if self.closed:
            raise _core.UsageError("the VectorEnv is closed")

    @property
    def unwrapped(self):
        return self

    def __enter__(self):
        return self

    def __exit__(self, *args):
        self.close()
        return False

    def __repr__(self):
        return f"<harmodt.VectorEnv {self.tasks[0]}..., num_envs={self.num_envs}>"
