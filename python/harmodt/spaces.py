"""harmodt.spaces.Box: a float32 box with the interface of gymnasium.spaces.Box (shape, dtype, low,
high, sample, contains, seed, np_random), without needing Gymnasium. harmodt.gym uses Gymnasium's own."""
import numpy as np


class Box:
    """A box of float32 values; low/high may be infinite (such dimensions sample from a normal)."""

    def __init__(self, low, high, seed=None):
        self.low = np.asarray(low, dtype=np.float32)
        self.high = np.asarray(high, dtype=np.float32)
        if self.low.shape != self.high.shape:
            raise ValueError(f"Box: low has shape {self.low.shape}, high {self.high.shape}")
        self.shape = self.low.shape
        self.dtype = np.dtype(np.float32)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        """Seeds sample(); returns [seed] as Gymnasium's spaces do."""
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        """Uniform where both bounds are finite, exponential on one-sided dims, normal on unbounded."""
        lo, hi, rng = self.low, self.high, self.np_random
        lo_ok, hi_ok = np.isfinite(lo), np.isfinite(hi)
        out = np.empty(self.shape, np.float64)
        both, neither = lo_ok & hi_ok, ~lo_ok & ~hi_ok
        out[both] = rng.uniform(lo[both], hi[both])
        out[neither] = rng.normal(size=int(neither.sum()))
        only_lo, only_hi = lo_ok & ~hi_ok, ~lo_ok & hi_ok
        out[only_lo] = lo[only_lo] + rng.exponential(size=int(only_lo.sum()))
        out[only_hi] = hi[only_hi] - rng.exponential(size=int(only_hi.sum()))
        return np.clip(out, lo, hi).astype(np.float32)

    def contains(self, x):
        """True for an array of this shape, safely castable to float32, inside [low, high] (as Gymnasium)."""
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=np.float32)
            except (TypeError, ValueError):
                return False
        if x.shape != self.shape or not np.can_cast(x.dtype, np.float32):
            return False
        return bool(np.all(x >= self.low) and np.all(x <= self.high))

    __contains__ = contains

    def is_bounded(self, manner="both"):
        below, above = bool(np.all(np.isfinite(self.low))), bool(np.all(np.isfinite(self.high)))
        return {"both": below and above, "below": below, "above": above}[manner]

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, float32)"


def batch(space, n):
    """The Box of n stacked samples of `space` (Gymnasium's batch_space for a Box)."""
    return Box(np.broadcast_to(space.low, (n,) + space.shape), np.broadcast_to(space.high, (n,) + space.shape))
