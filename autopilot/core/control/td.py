"""Han's tracking differentiator (paper eq. 12-13): a time-optimal reference shaper.

``fhan(x1, x2, r, h)`` is Han's discrete time-optimal synthesis function: the acceleration
(bounded by r) that brings the double integrator (x1 = error, x2 = its rate) to rest at zero
in the fewest steps of size h. The TD integrates it, so v1 follows the target with at most
acceleration r and v2 = dv1/dt, with no overshoot.
"""

from __future__ import annotations

import math

from autopilot.core.geometry.angles import wrap_pi
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import Value, clip, on_lanes, sign, sqrt, where


def fhan(x1: Value, x2: Value, r: float, h: float) -> Value:
    """Han's fhan (eq. 13). r: speed factor (max |acceleration|), h: filter step (s)."""
    if type(x1) is float and type(x2) is float:  # one vehicle: the same arithmetic without calls
        d = r * h
        d0 = h * d
        y = x1 + h * x2
        ay = abs(y)
        a0 = math.sqrt(d * d + 8.0 * r * ay)
        a = x2 + 0.5 * (a0 - d) * ((y > 0.0) - (y < 0.0) + 0.0) if ay > d0 else x2 + y / h
        return -r * ((a > 0.0) - (a < 0.0) + 0.0) if abs(a) > d else -r * a / d
    d = r * h
    d0 = h * d
    y = x1 + h * x2
    a0 = sqrt(d * d + 8.0 * r * abs(y))
    a = where(abs(y) > d0, x2 + 0.5 * (a0 - d) * sign(y), x2 + y / h)
    return where(abs(a) > d, -r * sign(a), -r * a / d)


class TrackingDifferentiator:
    """v1 tracks the target with |dv2/dt| <= r; v2 is v1's derivative (eq. 12).

    ``angular=True`` wraps the error to (-pi, pi] and keeps v1 wrapped, so a target crossing
    +/-180 deg is approached the short way round. ``rate_max`` > 0 bounds |v2| (a turn-rate
    limit: fhan then decelerates from the limited rate; 0 = unbounded, as eq. 12);
    ``rate_min`` < 0, if given, bounds v2 from below instead of -rate_max (a depth reference
    that descends and ascends at different speeds).
    """

    __slots__ = ("r", "h0", "angular", "rate_max", "rate_min", "v1", "v2", "lanes")

    def __init__(
        self,
        r: float,
        h0: float,
        angular: bool = False,
        rate_max: float = 0.0,
        lanes: LaneBackend = REFERENCE,
        rate_min: float | None = None,
    ):
        self.lanes = lanes
        self.r = r
        self.h0 = h0
        self.angular = angular
        self.rate_max = rate_max
        self.rate_min = rate_min
        self.v1: Value = 0.0
        self.v2: Value = 0.0

    def reset(self, v1: Value, v2: Value = 0.0) -> None:
        self.v1 = v1
        self.v2 = v2

    def step(self, target: Value, h: float) -> tuple[Value, Value]:
        """Advance one control step of h seconds; returns (v1, v2)."""
        if self.lanes.td_step is not None and on_lanes(self.v1):  # lanes, compiled
            self.v1, self.v2 = self.lanes.td_step(
                self.v1, self.v2, target, self.r, self.h0, h, self.angular, self.rate_max, self.rate_min
            )
            return self.v1, self.v2
        e = self.v1 - target
        if self.angular:
            e = wrap_pi(e)
        fh = fhan(e, self.v2, self.r, self.h0)
        v1 = self.v1 + h * self.v2
        self.v1 = wrap_pi(v1) if self.angular else v1
        v2 = self.v2 + h * fh
        if self.rate_min is not None:
            v2 = clip(v2, self.rate_min, self.rate_max)
        elif self.rate_max > 0.0:
            v2 = clip(v2, -self.rate_max, self.rate_max)
        self.v2 = v2
        return self.v1, self.v2
