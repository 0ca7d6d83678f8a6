"""Ocean current and external disturbances as functions of time and place. Pure.

An :class:`Environment` answers, for a sim time t (s) and a position (north, east m): the
current's north/east velocity (m/s, the direction it flows *towards*, from north clockwise) and
an external yaw moment (N m). Components add up, so a scenario can combine a constant current, a
step change in it, a sinusoidal yaw moment (the paper's case 2), a slowly rotating current and
one whose speed changes across the area (``gradient_ms_per_km`` along ``gradient_direction_deg``
from the origin: a tidal channel's shear).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from autopilot.core.lanes.elementwise import Value, maximum
from autopilot.schema import Section, convert, number


@dataclass(frozen=True)
class Current:
    speed_ms: float = 0.0
    direction_rad: float = 0.0  # direction the water flows towards
    start_s: float = 0.0  # active from this time (a step change when > 0)
    rotation_rads: float = 0.0  # direction turns at this rate (time-varying current)
    end_s: float = math.inf  # and until this time (a sequence of segments steps the current)
    gradient_ms_per_km: float = 0.0  # the speed changes by this per km ...
    gradient_direction_rad: float = 0.0  # ... along this direction from the origin (never below 0)

    def ne(self, t: float, x_m: Value = 0.0, y_m: Value = 0.0) -> tuple[Value, Value]:
        """(north, east) m/s at sim time t and position (x_m north, y_m east); arrays: one per lane."""
        if not self.start_s <= t < self.end_s:
            return 0.0, 0.0
        d = self.direction_rad + self.rotation_rads * (t - self.start_s)
        speed = self.speed_ms
        if self.gradient_ms_per_km:
            g = self.gradient_direction_rad
            speed = maximum(0.0, speed + 1e-3 * self.gradient_ms_per_km * (x_m * math.cos(g) + y_m * math.sin(g)))
        return speed * math.cos(d), speed * math.sin(d)


@dataclass(frozen=True)
class YawDisturbance:
    """tau_ext = amplitude * sin(2 pi t / period + phase) (N m); the paper: 0.2 N m, 20 pi s."""

    amplitude_nm: float = 0.0
    period_s: float = 20.0 * math.pi
    phase_rad: float = 0.0
    bias_nm: float = 0.0

    def moment(self, t: float) -> float:
        return self.bias_nm + self.amplitude_nm * math.sin(2.0 * math.pi * t / self.period_s + self.phase_rad)


@dataclass(frozen=True)
class Environment:
    currents: tuple[Current, ...] = ()
    disturbances: tuple[YawDisturbance, ...] = ()
    water_depth_m: float = 30.0  # the seabed, below the surface (m): the vehicle cannot go deeper

    def current_ne(self, t: float, x_m: Value = 0.0, y_m: Value = 0.0) -> tuple[Value, Value]:
        n = e = 0.0
        for c in self.currents:
            cn, ce = c.ne(t, x_m, y_m)
            n += cn
            e += ce
        return n, e

    def yaw_moment(self, t: float) -> float:
        m = 0.0
        for d in self.disturbances:
            m += d.moment(t)
        return m

    @classmethod
    def from_mapping(cls, d: dict[str, Any] | None, source: str = "scenario") -> Environment:
        """From a scenario's ``environment:`` section (degrees at this edge)."""
        return cls.from_section(convert(as_lists(d), EnvironmentSection, source, "environment."))

    @classmethod
    def from_section(cls, e: EnvironmentSection) -> Environment:
        return cls(
            tuple(
                Current(
                    speed_ms=c.speed_ms,
                    direction_rad=math.radians(c.direction_deg),
                    start_s=c.start_s,
                    rotation_rads=math.radians(c.rotation_dps),
                    end_s=math.inf if c.end_s is None else c.end_s,
                    gradient_ms_per_km=c.gradient_ms_per_km,
                    gradient_direction_rad=math.radians(c.gradient_direction_deg),
                )
                for c in _listed(e.current)
            ),
            tuple(
                YawDisturbance(
                    amplitude_nm=y.amplitude_nm,
                    period_s=y.period_s,
                    phase_rad=math.radians(y.phase_deg),
                    bias_nm=y.bias_nm,
                )
                for y in _listed(e.yaw_disturbance)
            ),
            e.water_depth_m,
        )

    def describe(self) -> dict[str, Any]:
        return {
            "current": [
                {
                    "speed_ms": c.speed_ms,
                    "direction_deg": math.degrees(c.direction_rad),
                    "start_s": c.start_s,
                    "rotation_dps": math.degrees(c.rotation_rads),
                    **(
                        {
                            "gradient_ms_per_km": c.gradient_ms_per_km,
                            "gradient_direction_deg": math.degrees(c.gradient_direction_rad),
                        }
                        if c.gradient_ms_per_km
                        else {}
                    ),
                    **({"end_s": c.end_s} if math.isfinite(c.end_s) else {}),
                }
                for c in self.currents
            ],
            "yaw_disturbance": [
                {
                    "amplitude_nm": y.amplitude_nm,
                    "period_s": y.period_s,
                    "phase_deg": math.degrees(y.phase_rad),
                    "bias_nm": y.bias_nm,
                }
                for y in self.disturbances
            ],
            "water_depth_m": self.water_depth_m,
        }


class CurrentSection(Section):
    """One current in ``environment.current`` (degrees, towards which the water flows)."""

    speed_ms: number(0.0) = 0.0
    direction_deg: number() = 0.0
    start_s: number(0.0) = 0.0
    rotation_dps: number() = 0.0
    end_s: number(0.0) | None = None  # none: for ever
    gradient_ms_per_km: number() = 0.0
    gradient_direction_deg: number() = 0.0


class YawDisturbanceSection(Section):
    amplitude_nm: number() = 0.0
    period_s: number(1e-6) = 20.0 * math.pi
    phase_deg: number() = 0.0
    bias_nm: number() = 0.0


class EnvironmentSection(Section):
    """A scenario's ``environment:``; each part a list (a lone mapping is read as a list of one)."""

    current: list[CurrentSection] | None = None
    yaw_disturbance: list[YawDisturbanceSection] | None = None
    water_depth_m: number(0.5, 11000.0, unit="m") = 30.0  # coastal water, within a DVL A50's 50 m


def as_lists(d: Any) -> Any:
    """An ``environment:`` tree with each lone mapping (one current) made a list of one."""
    return {k: [v] if isinstance(v, dict) else v for k, v in d.items()} if isinstance(d, dict) else d


def _listed(x: list | None) -> list:
    return x or []
