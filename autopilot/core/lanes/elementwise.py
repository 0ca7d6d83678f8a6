"""Elementwise math for one vehicle (a Python float) or many (a numpy array, one lane each).

The control core is written once on top of these functions. A single vehicle runs on plain
floats through :mod:`math` (about 20x cheaper per operation than a numpy call on a length-1
array, which is what keeps one control step in tens of microseconds); a Monte Carlo batch runs
the very same code on arrays of shape (N,). Each function dispatches on ``type(x) is float``.

Both branches of :func:`where` are evaluated, as with ``numpy.where``: callers keep both sides
finite (clip before ``asin``, no division by a possible zero).
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core.lanes.backend import REFERENCE, LaneBackend

Value = float | np.ndarray


def where(cond, a: Value, b: Value) -> Value:
    """``a`` where ``cond`` holds, else ``b``."""
    if type(cond) is bool:
        return a if cond else b
    return np.where(cond, a, b)


def sign(x: Value) -> Value:
    """-1, 0 or +1 (0 at 0, like numpy.sign)."""
    if type(x) is float:
        return (x > 0.0) - (x < 0.0) + 0.0
    return np.sign(x)


def clip(x: Value, lo: Value, hi: Value) -> Value:
    if type(x) is float:
        return lo if x < lo else hi if x > hi else x
    if np.size(x) <= 64:  # np.clip's definition, without its Python-level wrapper (~1 us a call);
        return np.minimum(np.maximum(x, lo), hi)  # for long arrays np.clip's one pass is the faster
    return np.clip(x, lo, hi)


def minimum(a: Value, b: Value) -> Value:
    if type(a) is float and type(b) is float:
        return a if a < b else b
    return np.minimum(a, b)


def maximum(a: Value, b: Value) -> Value:
    if type(a) is float and type(b) is float:
        return a if a > b else b
    return np.maximum(a, b)


def sqrt(x: Value) -> Value:
    return math.sqrt(x) if type(x) is float else np.sqrt(x)


def sin(x: Value) -> Value:
    return math.sin(x) if type(x) is float else np.sin(x)


def cos(x: Value) -> Value:
    return math.cos(x) if type(x) is float else np.cos(x)


def cos_sin(x: Value, lanes: LaneBackend = REFERENCE) -> tuple[Value, Value]:
    """(cos x, sin x): one rotation's pair (a backend's ``cos_sin`` on lanes)."""
    if type(x) is float:
        return math.cos(x), math.sin(x)
    if lanes.cos_sin is not None and on_lanes(x):
        return lanes.cos_sin(x)
    return np.cos(x), np.sin(x)


def asin(x: Value) -> Value:
    return math.asin(x) if type(x) is float else np.arcsin(x)


def atan2(y: Value, x: Value) -> Value:
    if type(y) is float and type(x) is float:
        return math.atan2(y, x)
    return np.arctan2(y, x)


def exp(x: Value) -> Value:
    return math.exp(x) if type(x) is float else np.exp(x)


def isfinite(x: Value):
    return math.isfinite(x) if type(x) is float else np.isfinite(x)


def per_lane(f, *xs):
    """``f`` of floats, lane by lane where an argument is an (N,) array (per-lane parameters): each
    lane's value exactly the one vehicle's, whatever numpy's vector math would round to."""
    if not any(type(x) is np.ndarray for x in xs):
        return f(*xs)
    m = max(x.shape[0] for x in xs if type(x) is np.ndarray)
    cols = [x.tolist() if type(x) is np.ndarray else [x] * m for x in xs]
    return np.array([f(*vals) for vals in zip(*cols)], float)


def on_lanes(x) -> bool:
    """True for a batch, an (N,) numpy array; False for one vehicle (a float, a 0-d array). Where
    a backend's compiled function may stand in for the numpy code."""
    return type(x) is np.ndarray and x.ndim > 0


def all_finite(*xs: Value, lanes: LaneBackend = REFERENCE):
    """Per lane: True where every one of ``xs`` is finite."""
    if lanes.all_finite is not None and on_lanes(xs[0]):  # lanes, compiled
        return lanes.all_finite(xs)
    ok = True
    for x in xs:  # (isfinite inlined: one vehicle's step takes ~10 of these)
        ok = ok & (math.isfinite(x) if type(x) is float else np.isfinite(x))
    return ok


def all_true(ok) -> bool:
    """True when every lane of ``ok`` holds (the common case: skip the per-lane repair)."""
    return ok if type(ok) is bool else np.count_nonzero(ok) == ok.size  # (a third of ok.all()'s Python)


def keep_good(ok, new: tuple, old: tuple) -> tuple:
    """``new`` in the lanes where ``ok`` holds, ``old`` elsewhere, element by element: a step
    that saw bad input leaves those lanes' state as it was (all of it for one vehicle)."""
    if all_true(ok):
        return new
    return tuple(where(ok, n, o) for n, o in zip(new, old))
