"""The hull's velocity through the water from the thrust it is given: the model the estimator
dead-reckons on when the DVL loses the bottom. Pure.

Body frame (x forward, y starboard), m/s: surge u_r and sway v_r through the water, integrated
from the surge force tau_u (N) and yaw moment tau_r (N m) actually delivered (the ESCs' reported
RPM through the thrust curve where they report it) with the paper's eq. 1-2
(:func:`autopilot.core.model.hull.accelerations`), the yaw rate r taken as measured (the AHRS's), not
integrated. Velocity over ground is this plus the water current, which the estimator learns
while it has bottom lock (core.navigation.estimator).
"""

from __future__ import annotations

import math

from autopilot.core.model.hull import Hull, accelerations

MAX_STEP_S = 0.05  # the model is integrated in steps of at most this (its time constants are seconds)
INPUT_TIMEOUT_S = 1.0  # thrust not reported for this long: the model is not driven (not used)


class WaterSpeed:
    def __init__(self, hull: Hull):
        self.hull = hull
        self.u_r = self.v_r = 0.0  # through the water, body frame (m/s)
        self.du = self.dv = 0.0  # their last derivatives (m/s^2): to date a late DVL sample
        self.tau_u = self.tau_r = 0.0
        self.t: float | None = None
        self.input_t = -math.inf

    def thrust(self, t: float, tau_u_n: float, tau_r_nm: float) -> None:
        """The surge force (N) and yaw moment (N m) the thrusters give from ``t`` on."""
        if math.isfinite(tau_u_n) and math.isfinite(tau_r_nm) and math.isfinite(t):
            self.tau_u, self.tau_r, self.input_t = tau_u_n, tau_r_nm, max(t, self.input_t)
            if self.t is None:
                self.t = t

    def driven(self, t: float) -> bool:
        """The thrust has been reported recently enough for the model to mean something."""
        return t - self.input_t <= INPUT_TIMEOUT_S

    def advance(self, t: float, r_rads: float, u_c_ms: float = 0.0) -> None:
        """Integrate to ``t`` (s) with the yaw rate r (rad/s) and the current's body-x part u_c."""
        if self.t is None or t <= self.t:
            return
        dt = t - self.t
        n = max(1, math.ceil(dt / MAX_STEP_S))
        h = dt / n
        for _ in range(n):
            du, dv, _ = accelerations(self.hull, self.u_r, self.v_r, r_rads, self.tau_u, self.tau_r, u_c_ms)
            self.u_r += h * du
            self.v_r += h * dv
        self.du, self.dv = du, dv
        self.t = t

    def at(self, t: float) -> tuple[float, float]:
        """(u_r, v_r) at ``t`` shortly before the last step (a late sample's time), m/s."""
        late = min(max((t if self.t is None else self.t) - t, 0.0), 1.0)
        return self.u_r - self.du * late, self.v_r - self.dv * late
