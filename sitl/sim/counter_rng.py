"""Random numbers that are a function of (seed, stream, index) alone: the draws of a campaign. Pure.

A Monte Carlo campaign cut into chunks of lanes, spread over processes or a cluster, must give
run i the same draws however it was cut and in whatever order the chunks ran. A stateful
generator cannot (its output depends on what was drawn before); a counter-based one can: each
value is a hash of its coordinates. The hash is SplitMix64's finaliser (Steele, Lea, Flood,
"Fast splittable pseudorandom number generators", OOPSLA 2014), applied to the coordinates
mixed with odd constants; uniforms take its top 53 bits, normals come from two uniforms
by Box-Muller. Vectorised over the index (numpy uint64 arithmetic wraps modulo 2^64); with numba
the two uniforms of a LaneNoise's normals come from one compiled loop of the same integer
arithmetic, and numpy's log and cos finish them (the same bits with or without numba).
"""

from __future__ import annotations

import numpy as np

from sitl.plant.compiled_model import AVAILABLE, numba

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
    pair = _pair_compiled(seed, stream, index, sub) if _pairs is not None else None
    if pair is None:
        sub = np.asarray(sub, dtype=np.int64) * 2
        u1 = 1.0 - uniform(seed, stream, index, sub)  # (0, 1]: log is finite
        u2 = uniform(seed, stream, index, sub + 1)
    else:
        u1, u2 = pair
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


_mix = _splitmix  # (on one uint64 in the kernel: the same function, compiled below)


def _pairs_lanes(keys, index, sub, u1, u2):
    """Box-Muller's two uniforms (u1 = 1 - the first) of (keys[i], index[j], sub[j]) into [i, j]:
    bits()'s hashes (the index's inner one serves both), uniform()'s scaling."""
    for i in range(keys.shape[0]):
        for j in range(index.shape[0]):
            inner = _mix(keys[i] ^ (index[j] * _GOLDEN))
            s2 = sub[j] * _TWO
            a = _mix(inner ^ (s2 * _K_SUB))
            b = _mix(inner ^ ((s2 + _ONE) * _K_SUB))
            u1[i, j] = 1.0 - np.float64(a >> _S11) * _INV_2_53
            u2[i, j] = np.float64(b >> _S11) * _INV_2_53


_TWO, _ONE, _INV_2_53 = np.uint64(2), np.uint64(1), 1.0 / 9007199254740992.0


def _pair_compiled(seed: int, stream, index, sub):
    """normal()'s two uniforms by the kernel, for one stream or a sequence of them over one index
    array (a LaneNoise's shapes: (n,) or (m, n)); None for any other shape (numpy's code then)."""
    index, sub, streams = np.asarray(index), np.asarray(sub), np.asarray(stream)
    if index.ndim == 2 and index.shape[0] == 1:  # (a sequence of streams against (1, n) lanes)
        index = index[0]
    if index.ndim != 1 or sub.ndim > 1 or streams.ndim > 2 or (sub.ndim == 1 and sub.shape != index.shape):
        return None
    if streams.ndim == 2 and streams.shape[1] != 1:
        return None
    n = index.shape[0]
    with np.errstate(over="ignore"):
        keys = _splitmix(
            np.uint64(seed & 0xFFFFFFFFFFFFFFFF) * _GOLDEN + streams.reshape(-1).astype(np.uint64) * _K_STREAM
        )
    u1, u2 = np.empty((keys.shape[0], n)), np.empty((keys.shape[0], n))
    subs = np.ascontiguousarray(np.broadcast_to(sub, (n,)), dtype=np.uint64)
    _pairs(keys, np.ascontiguousarray(index, dtype=np.uint64), subs, u1, u2)
    shape = (streams.shape[0], n) if streams.ndim else (n,)
    return u1.reshape(shape), u2.reshape(shape)


_pairs = None
if AVAILABLE:
    # numpy's error model (no ZeroDivisionError tests: the loop vectorises); stated here, as
    # numba's cache checks only this file
    _mix = numba.njit(cache=True, error_model="numpy")(_splitmix)
    _pairs = numba.njit(cache=True, error_model="numpy")(_pairs_lanes)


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
