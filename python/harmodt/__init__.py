"""harmodt from Python: HarmoDT environments, datasets, policies, training and evaluation.

Environments follow the Gymnasium 1.x API (harmodt.envs; `import harmodt.gym` registers them with
Gymnasium). The LibTorch-free part (environments, datasets, exported policies) is harmodt._core; the part that
needs LibTorch (run policies, train, evaluate) is harmodt._nn, imported on first use so that
`import harmodt` stays light. docs/python.md has the whole API.
"""
import os as _os

# OpenMP's passive wait, as the CLI runs with (core/threads.h): libgomp reads it once, when it loads
# (with these modules), and its default spinning threads made a run beside a busy process ~10x
# slower. A policy set before the import is kept.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from ._core import ExportedPolicy, UsageError, eval_episode_seed, families, family, read_dataset, write_dataset
from .envs import Env, VectorEnv, make
from .spaces import Box

__all__ = ["Box", "Env", "ExportedPolicy", "Policy", "UsageError", "VectorEnv", "eval_episode_seed",
           "evaluate", "export", "families", "family", "make", "read_dataset", "train", "write_dataset"]


def _lib():
    from . import _nn as nn  # loads LibTorch
    return nn


class Policy:
    """A stateful policy for one task: act(obs, reward) -> action, reset() per episode.

    Policy.load(run_dir, task=...) uses the run's LibTorch model (the evaluator's own code path);
    Policy.load("file.hdtp") an exported policy in harmodt_infer (no LibTorch). With batch=B, obs is
    [B, S] and the action [B, A]; with batch=1 a single obs [S] gives an action [A]. `reward` is the
    reward of the previous action (ignored on the first call after reset()).
    """

    def __init__(self, impl):
        self._impl = impl

    @staticmethod
    def load(path, task=None, batch=1, prompt_data=None, unseen_fraction=None, checkpoint="final",
             unseen_mask="voted"):
        """A run folder (task= a trained task, or an unseen test task: the voted mask of eq. 14,
        with unseen_fraction= the vote threshold as a share of the trained tasks, or with
        unseen_mask="prompt" the trained task's mask or MTDT id that best predicts the task's prompt
        episode; the prompt from prompt_data= or the run's dataset), or an exported .hdtp file (task,
        if given, must match)."""
        if _os.path.isdir(path):
            if task is None:
                raise UsageError(f"Policy.load('{path}'): a run folder needs task=NAME")
            return Policy(_lib().TorchPolicy(path, task, batch, prompt_data, unseen_fraction, checkpoint,
                                             unseen_mask))
        p = ExportedPolicy(path, batch)
        if task is not None and task != p.task:
            raise UsageError(f"Policy.load('{path}'): the file holds task '{p.task}', not '{task}'")
        return Policy(p)

    def reset(self, batch=None):
        """Start new episodes (batch=None keeps the batch size)."""
        self._impl.reset(batch)

    def act(self, obs, reward=None):
        return self._impl.act(obs, reward)

    batch = property(lambda self: self._impl.batch)
    steps = property(lambda self: self._impl.steps, doc="act() calls since reset()")
    task = property(lambda self: self._impl.task)
    family = property(lambda self: self._impl.family)
    method = property(lambda self: self._impl.method)
    conditioning = property(lambda self: self._impl.conditioning,
                            doc="own-mask, voted-mask, prompt-mask, prompt-id or dense")
    chosen_task = property(lambda self: getattr(self._impl, "chosen_task", None),
                           doc="the trained task chosen from the prompt (unseen_mask='prompt'), else None")

    def __repr__(self):
        return f"Policy({self.method} on {self.family}/{self.task}, {self.conditioning}, batch {self.batch})"


def train(config, data, out, steps=None, seed=None, threads=1, progress=False):
    """Trains a run into `out` (resuming from its checkpoint): `config` holds the groups of a
    config.json ({"method": "harmodt-f", "model": {"preset": "small"}, "train": {...}, ...}), `data`
    a dataset file or "synthetic". The GIL is released while it trains. Returns `out`."""
    return _lib().train(config, data, out, steps, seed, threads, progress)


def export(run_dir, task, out, prompt_data=None, unseen_fraction=None, checkpoint="final", unseen_mask="voted"):
    """Writes one task's policy as an .hdtp file for harmodt_infer, as `harmodt export` does
    (unseen_mask= as `--unseen-mask`)."""
    return _lib().export(run_dir, task, out, prompt_data, unseen_fraction, checkpoint, unseen_mask)


def evaluate(run_dir, episodes=10, seeds=(0,), split="train", max_steps=0, threads=1, prompt_data=None,
             unseen_fraction=None, checkpoint="final", write=False, engine="auto", unseen_mask="voted"):
    """Evaluates a run online as `harmodt eval` does; returns the eval.json object as a dict (and
    writes it to run_dir/eval.json when write=True). engine= packed, libtorch or auto (packed where
    the CPU has AVX-512), as `harmodt eval --engine`; unseen_mask= voted or prompt, as
    `harmodt eval --unseen-mask`."""
    return _lib().evaluate(run_dir, episodes, list(seeds), split, max_steps, threads, prompt_data,
                          unseen_fraction, checkpoint, write, engine, unseen_mask)
