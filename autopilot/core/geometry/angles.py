"""Angles and small geometry: wrapping, saturation, body <-> north-east rotations.

Angles are radians, heading psi from north clockwise (NED). Wrapped to (-pi, pi] wherever
two angles are differenced.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import Value, cos, cos_sin, sin

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def wrap_pi(a: Value) -> Value:
    """Wrap an angle (rad) to (-pi, pi]."""
    if type(a) is float:
        if -_PI < a <= _PI:
            return a
        w = math.fmod(a + _PI, _TWO_PI)
        if w <= 0.0:
            w += _TWO_PI
        return w - _PI
    return a - _TWO_PI * np.ceil(a * (1.0 / _TWO_PI) - 0.5)  # (-pi, pi]: pi stays, -pi -> pi


def heading_cs(psi: Value, lanes: LaneBackend = REFERENCE) -> tuple[Value, Value]:
    """(cos psi, sin psi): for a caller that rotates both ways at one heading, or rotates lanes
    with a backend (``cs=``)."""
    return cos_sin(psi, lanes)


def body_to_ne(u: Value, v: Value, psi: Value, cs: tuple[Value, Value] | None = None) -> tuple[Value, Value]:
    """Body (surge u, sway v) -> north-east components for heading psi (rad)."""
    c, s = cs if cs is not None else (cos(psi), sin(psi))
    return u * c - v * s, u * s + v * c


def ne_to_body(n: Value, e: Value, psi: Value, cs: tuple[Value, Value] | None = None) -> tuple[Value, Value]:
    """North-east components -> body (surge, sway) for heading psi (rad)."""
    c, s = cs if cs is not None else (cos(psi), sin(psi))
    return n * c + e * s, -n * s + e * c
