"""The estimator's third axis: the depth at the control instant, from the pressure depth and the
DVL's vertical velocity. Pure; one vehicle.

A pressure sensor measures depth itself (a Bar30: 2 mm of noise at OSR 4096), but a sample is
0.1 s from the next and arrives late; a bottom-tracking DVL measures the vertical velocity over
ground vz (m/s, down) with its figure of merit. The depth now is the last pressure depth carried
forward by the vertical velocity measured since (each vz held from its measurement time until
the next, as the horizontal position is carried by u, v):

    z(t) = z_p + integral from t_p to t of vz,     sigma(t)^2 = sigma_p^2 + (fom (t - t_p))^2

(the DVL's error held over the stretch, as a bias: the worst case for one sample). Without a
vertical velocity measured (no DVL, or no bottom lock) the depth stays as measured and its
sigma grows by ``unknown_speed_ms`` (the fastest the vehicle may move vertically) times the age.
"""

from __future__ import annotations

import math
from collections import deque

PRESSURE_SIGMA_M = 0.01  # a pressure depth's standard deviation (m): the Bar30's noise and its drift
UNKNOWN_SPEED_MS = 0.5  # how fast the depth may change when no vertical velocity is measured (m/s)
VZ_HOLD_S = 1.0  # a vertical velocity older than this is not carried on
DEPTH_SIGMA_LIMIT_M = 0.5  # a depth this uncertain is reported at the limit (EKF_STATUS_REPORT's ratio 1)


class DepthTrack:
    def __init__(self, sigma_m: float = PRESSURE_SIGMA_M, unknown_speed_ms: float = UNKNOWN_SPEED_MS):
        self.sigma_m, self.unknown_speed_ms = sigma_m, unknown_speed_ms
        self.t_p = math.nan  # the last pressure depth's measurement time (s)
        self.z_p = math.nan  # ... and its depth (m, down)
        self._vz: deque[tuple[float, float, float]] = deque(maxlen=64)  # (t, vz m/s, fom m/s)

    def pressure(self, t: float, depth_m: float) -> None:
        """A depth from pressure measured at ``t`` (s); an older one than the last is ignored."""
        if math.isfinite(depth_m) and not t < self.t_p:
            self.t_p, self.z_p = t, depth_m

    def vertical_velocity(self, t: float, vz_ms: float, fom_ms: float) -> None:
        """The DVL's vertical velocity over ground (m/s, down) measured at ``t`` with bottom lock."""
        if math.isfinite(vz_ms) and (not self._vz or t > self._vz[-1][0]):
            self._vz.append((t, vz_ms, fom_ms if math.isfinite(fom_ms) else 0.0))

    def at(self, now: float) -> tuple[float, float]:
        """(depth m, its standard deviation m) at ``now``; (NaN, NaN) before any pressure depth."""
        if not math.isfinite(self.z_p):
            return math.nan, math.nan
        z, var, t = self.z_p, self.sigma_m**2, self.t_p
        if now <= t:
            return z, math.sqrt(var)
        pieces = [p for p in self._vz if p[0] > t - VZ_HOLD_S]
        err = covered = 0.0  # the velocity's error over the stretch (m, worst case: held), the time it speaks for
        for i, (tv, vz, fom) in enumerate(pieces):
            end = min(pieces[i + 1][0] if i + 1 < len(pieces) else math.inf, tv + VZ_HOLD_S, now)
            dt = end - max(tv, t)
            if dt > 0.0:
                z, err, covered = z + vz * dt, err + fom * dt, covered + dt
        err += self.unknown_speed_ms * max(0.0, (now - t) - covered)
        return z, math.sqrt(var + err * err)
