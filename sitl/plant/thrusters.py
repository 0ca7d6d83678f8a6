"""Thruster plant: RPM command -> motor lag -> thrust. Pure; vectorised like the hull model.

The law is the autopilot's own (core.model.thruster_law): thrust T = k n |n| with
k = T_max / n_max^2 (80 N at 2000 rpm, docs/method.md), commands clipped to +/- n_max, a
first-order motor lag tau_m (s) integrated exactly over each step, and the thrust handed to the
hull for the step the one at the step's mean RPM. Here it meets a vehicle's thrusters.

Real thrusters are not symmetric (a scenario's ``thrusters:`` section): astern they give
``astern_ratio`` of the thrust ahead (a propeller shaped for ahead: 0.6-0.8), below
``dead_band_rpm`` none at all, and they spin down (``spin_down_s``) at another rate than up
(``time_constant_s``). The MkII of the paper is the symmetric default; the autopilot's mixer
assumes it, so a scenario with other thrusters flies the vehicle a team really has against a
mixer that does not know it yet.

An ESC stops a thruster whose commands stop arriving for ``command_timeout_s`` (handled by the
SITL ESC emulation, which calls :meth:`ThrusterBank.step` with a zero command then).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from autopilot.config import ConfigError
from autopilot.core.lanes.elementwise import clip
from autopilot.core.model import thruster_law
from autopilot.schema import convert
from autopilot.vehicle_file import ThrustersSection
from sitl.plant import compiled_model


@dataclass(frozen=True)
class ThrusterSpec:
    max_rpm: float = 2000.0
    max_thrust_n: float = 80.0
    time_constant_s: float = 0.1  # spinning up (|n| growing towards the command)
    command_timeout_s: float = 0.5
    astern_ratio: float = 1.0  # thrust astern over thrust ahead at the same |rpm|
    dead_band_rpm: float = 0.0  # below this |rpm| no thrust
    spin_down_s: float | None = None  # the lag while |n| falls or reverses (None: time_constant_s)

    @cached_property  # (a frozen spec: each is worked out once, not at every step)
    def symmetric(self) -> bool:
        """The ideal thruster of the paper (what the compiled lane kernel integrates)."""
        return (
            self.astern_ratio == 1.0
            and self.dead_band_rpm == 0.0
            and (self.spin_down_s is None or self.spin_down_s == self.time_constant_s)
        )

    @cached_property
    def k(self) -> float:
        """Thrust coefficient (N/rpm^2)."""
        return self.max_thrust_n / self.max_rpm**2

    @classmethod
    def from_mapping(cls, d: Any, source: str = "vehicle file", prefix: str = "thrusters.") -> ThrusterSpec:
        """From a ``thrusters:`` section (autopilot.vehicle_file.ThrustersSection); ConfigError
        naming ``source`` and the key."""
        return cls.from_settings(convert(d, ThrustersSection, source, prefix).given(), source, prefix)

    @classmethod
    def from_settings(cls, given: dict[str, float], source: str, prefix: str = "thrusters.") -> ThrusterSpec:
        """The spec with the ``given`` settings, the rest the MkII's; its rules checked."""
        spec = cls(**given)
        where = f"{source}: {prefix}"
        if spec.max_rpm <= 0 or spec.max_thrust_n <= 0:
            raise ConfigError(f"{where.rstrip('.')}: max_rpm and max_thrust_n must be positive")
        if not 0.0 < spec.astern_ratio <= 1.0:
            raise ConfigError(f"{where}astern_ratio: expected a share in (0, 1], got {spec.astern_ratio:g}")
        if spec.dead_band_rpm >= spec.max_rpm:
            raise ConfigError(f"{where}dead_band_rpm: must be below max_rpm")
        return spec


def thrust_n(spec: ThrusterSpec, rpm):
    """Static thrust (N) at ``rpm``: the thrust curve (core.model.thruster_law) with the spec's
    astern ratio, none in the dead band."""
    t = thruster_law.thrust_n(spec.k, spec.astern_ratio, rpm)
    if spec.symmetric:
        return t
    if spec.dead_band_rpm > 0.0:
        t = np.where(abs(rpm) < spec.dead_band_rpm, 0.0, t)
    return t if type(t) is float else float(t) if np.ndim(t) == 0 else t


class ThrusterBank:
    """Port and starboard thrusters of one or N vehicles (RPM state kept here).

    ``alive`` (per thruster) lets a test kill one ESC: a dead thruster spins down to zero.
    """

    def __init__(self, spec: ThrusterSpec, n: int | None = None):
        self.spec = spec
        zero = 0.0 if n is None else np.zeros(n)
        self.rpm_port = zero
        self.rpm_stbd = zero if n is None else np.zeros(n)
        self._lag = ((math.nan, math.nan), (0.0, 0.0))  # ((time constant, h), the lag's weights)

    def step(self, cmd_port, cmd_stbd, h: float):
        """Advance the motors h seconds towards the commands; return (T_port, T_stbd) in N."""
        spec = self.spec
        lim = spec.max_rpm
        cp = clip(cmd_port, -lim, lim)
        cs = clip(cmd_stbd, -lim, lim)
        tau = spec.time_constant_s
        if self._lag[0] != (tau, h):  # (the same every step: the weights once)
            self._lag = ((tau, h), (0.0, 0.0) if tau <= 0.0 else thruster_law.lag_weights(tau, h))
        decay, mean_w = self._lag[1]
        if not spec.symmetric:
            return self._step_real(cp, cs, h)
        if compiled_model.AVAILABLE and type(self.rpm_port) is np.ndarray and self.rpm_port.ndim:  # lanes, compiled
            self.rpm_port, self.rpm_stbd, tp, ts = compiled_model.thrusters_lanes(
                cmd_port, cmd_stbd, self.rpm_port, self.rpm_stbd, lim, decay, mean_w, spec.k
            )
            return tp, ts
        self.rpm_port, mean_p = thruster_law.lag_step(cp, self.rpm_port, decay, mean_w)
        self.rpm_stbd, mean_s = thruster_law.lag_step(cs, self.rpm_stbd, decay, mean_w)
        if type(mean_p) is float and type(mean_s) is float:  # one vehicle: thruster_law.thrust_n, symmetric
            k = spec.k
            return k * mean_p * abs(mean_p), k * mean_s * abs(mean_s)
        return thrust_n(spec, mean_p), thrust_n(spec, mean_s)

    def _step_real(self, cp, cs, h: float):
        """As :meth:`step`, each thruster on its own lag: time_constant_s spinning up (|n| growing
        towards the command, same sign), spin_down_s otherwise."""
        self.rpm_port, tp = motor_step(self.spec, cp, self.rpm_port, h)
        self.rpm_stbd, ts = motor_step(self.spec, cs, self.rpm_stbd, h)
        return tp, ts


def motor_step(spec: ThrusterSpec, cmd, rpm, h: float):
    """One thruster of ``spec`` at ``rpm`` commanded ``cmd`` (clipped already) for h seconds, on
    its own lag (time_constant_s spinning up, spin_down_s otherwise): (the RPM after, the
    step's thrust N)."""
    down = spec.time_constant_s if spec.spin_down_s is None else spec.spin_down_s
    tau = np.where(thruster_law.spinning_up(cmd, rpm), spec.time_constant_s, down)
    decay = np.where(tau > 0.0, np.exp(-h / np.maximum(tau, 1e-12)), 0.0)
    mean_w = np.where(tau > 0.0, np.maximum(tau, 1e-12) / h * (1.0 - decay), 0.0)
    new, mean = thruster_law.lag_step(cmd, rpm, decay, mean_w)
    if type(new) is float or np.ndim(new) == 0:
        return float(new), thrust_n(spec, float(mean))
    return new, thrust_n(spec, mean)


VERTICAL = ThrusterSpec(max_rpm=100.0, max_thrust_n=20.0)  # the MkII's vertical propeller (paper section 2)


class VerticalThruster:
    """The vertical thruster of one or N vehicles: positive RPM pushes down (thrust along +z,
    NED), as a positive heave command asks. Its RPM state is kept here."""

    def __init__(self, spec: ThrusterSpec = VERTICAL, n: int | None = None):
        self.spec = spec
        self.rpm = 0.0 if n is None else np.zeros(n)
        self._lag: tuple = (None, None)  # (h, the lanes' lag weights): uniform_lag's

    def step(self, cmd, h: float):
        """Advance the motor h seconds towards ``cmd`` (rpm); the step's thrust (N, down)."""
        lim = self.spec.max_rpm
        self.rpm, thrust = motor_step(self.spec, clip(cmd, -lim, lim), self.rpm, h)
        return thrust

    def uniform_lag(self, h: float) -> tuple | None:
        """Lanes of a symmetric spec (one lag whether spinning up or down): (decay, mean weight) per
        lane, formed as motor_step forms them, once (one float each where every lane has the same);
        None otherwise."""
        if not (self.spec.symmetric and type(self.rpm) is np.ndarray and self.rpm.ndim):
            return None
        if self._lag[0] != h:
            tau = np.full(self.rpm.shape, self.spec.time_constant_s)
            decay = np.where(tau > 0.0, np.exp(-h / np.maximum(tau, 1e-12)), 0.0)
            mean_w = np.where(tau > 0.0, np.maximum(tau, 1e-12) / h * (1.0 - decay), 0.0)
            if (decay == decay[0]).all() and (mean_w == mean_w[0]).all():  # (one spec: one lag for all)
                decay, mean_w = float(decay[0]), float(mean_w[0])
            self._lag = (h, (decay, mean_w))
        return self._lag[1]
