"""The velocity dead reckoning goes on with when bottom lock is lost and no water model helps. Pure.

One DVL sample's noise held for a minute is a metre: what is held is the body-frame velocity
over ground averaged over ``tau_s`` (an exponential average; the first samples weighed equally),
or over the samples since the heading last changed by more than ``turn_rad`` if that is shorter
(in a current, a turn changes the body-frame velocity over ground).
"""

from __future__ import annotations

import math

from autopilot.core.geometry.angles import wrap_pi


class HeldVelocity:
    def __init__(self, tau_s: float, turn_rad: float):
        self.tau_s, self.turn_rad = tau_s, turn_rad
        self.u = self.v = 0.0  # the average (m/s, body frame)
        self._n = 0  # samples in it since the last turn
        self._psi = 0.0  # the heading when it began (rad)

    def take(self, u: float, v: float, psi_rad: float, since_last_s: float) -> None:
        """A DVL velocity (m/s, body frame) at heading psi, ``since_last_s`` after the one before (inf: none)."""
        if math.isfinite(since_last_s) and self.tau_s > 0 and abs(wrap_pi(psi_rad - self._psi)) <= self.turn_rad:
            self._n += 1
            a = max(1.0 / self._n, 1.0 - math.exp(-since_last_s / self.tau_s))
            self.u += a * (u - self.u)
            self.v += a * (v - self.v)
        else:
            self.u, self.v, self._n, self._psi = u, v, 1, psi_rad
