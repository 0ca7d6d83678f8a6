"""Random numbers that are a function of (seed, stream, index) alone: the draws of a campaign. Pure.

A Monte Carlo campaign cut into chunks of lanes, spread over processes or a cluster, must give
run i the same draws however it was cut and in whatever order the chunks ran. A stateful
generator cannot (its output depends on what was drawn before); a counter-based one can: each
value is a hash of its coordinates. The hash is SplitMix64's finaliser (Steele, Lea, Flood,
"Fast splittable pseudorandom number generators", OOPSLA 2014), applied to the coordinates
mixed with odd constants; uniforms take its top 53 bits, normals come from two uniforms
by Box-Muller. Vectorised over the index (numpy uint64 arithmetic wraps modulo 2^64).
"""

from __future__ import annotations

import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_K_STREAM = np.uint64(0xD6E8FEB86659FD93)
_K_SUB = np.uint64(0xA0761D6478BD642F)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)


def _splitmix(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


def bits(seed: int, stream, index, sub=0) -> np.ndarray:
    """64 random bits for each (seed, stream, index, sub); stream, index and sub broadcast (ints >= 0)."""
    with np.errstate(over="ignore"):
        idx = np.asarray(index, dtype=np.uint64)
        sub = np.asarray(sub, dtype=np.uint64)
        key = _splitmix(
            np.uint64(seed & 0xFFFFFFFFFFFFFFFF) * _GOLDEN + np.asarray(stream, dtype=np.uint64) * _K_STREAM
        )
        return _splitmix(_splitmix(key ^ (idx * _GOLDEN)) ^ (sub * _K_SUB))


def uniform(seed: int, stream, index, sub=0) -> np.ndarray:
    """Uniform in [0, 1)."""
    return (bits(seed, stream, index, sub) >> _S11).astype(np.float64) * (1.0 / 9007199254740992.0)


def normal(seed: int, stream, index, sub=0) -> np.ndarray:
    """Standard normal (Box-Muller on two uniforms of the coordinates)."""
    sub = np.asarray(sub, dtype=np.int64) * 2
    u1 = 1.0 - uniform(seed, stream, index, sub)  # (0, 1]: log is finite
    u2 = uniform(seed, stream, index, sub + 1)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


class LaneNoise:
    """Per-lane Gaussian noise keyed by each lane's run index, for sitl.plant.sensors.NavSensor: the
    noise of sample k on lane j is normal(seed, stream, run[j], k), whatever the lanes beside it."""

    def __init__(self, seed: int, runs: np.ndarray):
        self.seed = seed
        self.runs = np.asarray(runs, dtype=np.int64)

    def normal(self, stream, k, lanes: np.ndarray | None = None) -> np.ndarray:
        """Noise for sample k (per lane, or one k for all) of channel ``stream``: shape (n,), or
        (m, n) for a sequence of m streams (one call: what a sample of several channels needs);
        with ``lanes`` (indices), those lanes' only (k then per lane of ``lanes``)."""
        k = np.maximum(np.asarray(k, dtype=np.int64), 0)
        runs = self.runs if lanes is None else self.runs[lanes]
        if np.ndim(stream):
            return normal(self.seed, np.asarray(stream)[:, None], runs[None, :], k)
        return normal(self.seed, stream, runs, k)
