"""Navigation through the onboard estimator, in process: emulated AHRS, DVL and GPS samples into
autopilot.core.navigation.estimator, for the fast simulator and the benches. Pure.

The same estimator the vehicle runs (drivers.sensor_nav wraps it on the vehicle and in SITL)
takes the samples :class:`sitl.plant.sensors.NavSensor` draws from the true state with the nav
conditions' rates, latencies, noise, heading bias and bottom-lock loss: each new attitude sample
(heading, yaw rate) as an AHRS sample, each new velocity sample as a DVL velocity in the DVL's
frame (turned by ``mount_yaw_rad``; bottom lock as its validity; its figure of merit the
velocity sigma), -- inside the ``surfaced`` windows -- a GPS fix every 1 / gps_rate_hz s
(true position plus Gaussian noise of gps_sigma_m, reported with that sigma), and with
``acoustic_rate_hz`` the fixes an Underwater GPS would publish (sitl.devices.ugps_emulator's, outliers
and all), each at its publication with its measurement time (SITL polls the emulator over HTTP
instead). The thrusters' force and moment reach the estimator's water model through
:meth:`thrust`. The position the NavSensor draws is not used: the estimator dead-reckons its
own. One vehicle.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from autopilot.core.geometry.angles import ne_to_body
from autopilot.core.geometry.geo import Home
from autopilot.core.model.hull import Hull
from autopilot.core.navigation.estimator import DeadReckoning, EstimatorSettings
from autopilot.types import NavState
from drivers.sensor_nav import SensorNavSettings
from sitl.devices.ugps_emulator import GNSS_SIGMA_M, UgpsEmulator
from sitl.plant.sensors import NavConditions, NavSensor, _inside

GNSS_UERE_M = SensorNavSettings().ugps_gnss_uere_m  # the driver's default: the topside GNSS's error per HDOP
MIN_FOM_MS = 0.001  # a noiseless DVL still reports some figure of merit


class EstimatedNav:
    def __init__(
        self,
        conditions: NavConditions,
        h: float,
        settings: EstimatorSettings | None = None,
        start_xy: tuple[float, float] = (0.0, 0.0),
        start_sigma_m: float = 0.0,
        hull: Hull | None = None,
        gnss_uere_m: float = GNSS_UERE_M,
        topside_gnss_sigma_m: float = GNSS_SIGMA_M,
    ):
        """``gnss_uere_m``: the estimator's shared-error model (the driver's ugps_gnss_uere_m);
        ``topside_gnss_sigma_m``: the emulated topside GNSS's wandering error (m, each axis)."""
        self.c = conditions
        self.settings = settings or EstimatorSettings(velocity_sigma_ms=max(conditions.velocity_sigma_ms, MIN_FOM_MS))
        self.sensor = NavSensor(conditions, h)
        self.est = DeadReckoning(self.settings, *start_xy, position_sigma_m=start_sigma_m, hull=hull or Hull())
        self.fom = max(conditions.velocity_sigma_ms, MIN_FOM_MS)
        self.rng = np.random.default_rng(conditions.seed + 7919)
        self._next_fix = 0.0
        self.delivered = {"attitude": 0, "velocity": 0, "fixes": 0, "acoustic": 0}
        self.acoustic = (
            UgpsEmulator(
                Home(0.0, 0.0),
                conditions.acoustic_rate_hz,
                conditions.acoustic_latency_s,
                conditions.acoustic_sigma_m,
                conditions.acoustic_outlier_rate,
                conditions.seed,
                gnss_sigma_m=topside_gnss_sigma_m,
            )
            if conditions.acoustic_rate_hz > 0
            else None
        )
        self.gnss_uere_m = gnss_uere_m
        self._truth: deque = deque(maxlen=500)  # the last 10 s of truth (t, x, y): a fix's error at its time
        self.outcomes: list[tuple[float, bool, float, bool]] = []  # per acoustic fix: (t, outlier, error m, taken)

    def sample(self, truth: NavState) -> NavState:
        """The estimator's nav state at ``truth.t_s`` (the true state at that step)."""
        sensor, est = self.sensor, self.est
        before = dict(sensor.delivered)
        got = sensor.sample(truth)
        t = truth.t_s
        if sensor.delivered["attitude"] > before["attitude"]:
            est.ahrs(got.att_time_s, got.psi_rad, got.r_rads)
            self.delivered["attitude"] += 1
        if sensor.delivered["velocity"] > before["velocity"]:
            a = self.settings.mount_yaw_rad  # the body velocity seen in the DVL's axes
            vx, vy = ne_to_body(got.u_ms, got.v_ms, a)
            est.dvl(got.t_s, vx, vy, self.fom, bool(got.vel_ok))
            self.delivered["velocity"] += 1
        c = self.c
        if c.surfaced and t >= self._next_fix - 1e-9:
            self._next_fix = t + 1.0 / c.gps_rate_hz
            if _inside(np.array([t]), c.surfaced)[0]:
                noise = c.gps_sigma_m * self.rng.standard_normal(2)
                est.fix(t, truth.x_m + noise[0], truth.y_m + noise[1], max(c.gps_sigma_m, 0.01))
                self.delivered["fixes"] += 1
        a = self.acoustic
        if a is not None:
            before = a.counters["fixes"]
            a.update(t, truth.x_m, truth.y_m)
            if a.counters["fixes"] > before:
                # as the driver takes it (drivers.ugps): the global position, the acoustic std, the
                # topside GNSS's part shared by every fix
                n, e = a.locator_ne()
                taken = est.fix(a.published_t, n, e, a.published_std, a.hdop * self.gnss_uere_m)
                self.outcomes.append((a.published_t, a.published_outlier, self._fix_error(a.published_t, n, e), taken))
                self.delivered["acoustic"] += 1
        self._truth.append((t, truth.x_m, truth.y_m))
        return est.nav(t)

    def _fix_error(self, t: float, n: float, e: float) -> float:
        """How far the fix measured at ``t`` is from the truth then (m)."""
        for tt, x, y in reversed(self._truth):
            if tt <= t + 1e-9:
                return math.hypot(n - x, e - y)
        return math.nan

    def thrust(self, t: float, tau_u_n: float, tau_r_nm: float) -> None:
        """What the thrusters give from ``t`` on (the estimator's water model; the autopilot's hull)."""
        self.est.thrust(t, tau_u_n, tau_r_nm)

    def error_m(self, x_m: float, y_m: float) -> float:
        """Horizontal distance between the estimate (now) and the true position (m)."""
        return math.hypot(self.est.x - x_m, self.est.y - y_m)
