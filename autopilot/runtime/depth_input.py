"""Depth at the autopilot's edge: the configured pressure sensor read into depth samples.

``navigation.depth.source``: ``mavlink`` (default: a flight controller's SCALED_PRESSURE2 on the
nav link, ArduSub's place for its Bar30; drivers.depth), ``bar30`` (the sensor on I2C bus
``i2c_bus`` through smbus2, polled at the control tick: drivers.ms5837) or ``none``. Either way
the surface pressure is taken from the first ``calibration_s`` of samples after start-up, as
ArduSub takes its ground pressure, and BARO_SPEC_GRAV gives the water's density.

:meth:`DepthInput.state` says what the vehicle knows of its depth now: the last depth, its age,
whether it is fresh (younger than FS_DEPTH_TOUT), and why not when it is not (no sensor, the
surface pressure still being taken, the Bar30's fault). A Bar30 that cannot be opened or whose
PROM fails its CRC is said once and leaves depth unknown; the loop goes on.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

from autopilot.core.control.depth import DepthSample as LoopSample
from autopilot.runtime.settings import DepthSettings
from drivers.depth import DepthFromPressure, DepthSample, PressureSample, ScaledPressureReader
from drivers.ms5837 import Bar30, Bar30Error
from drivers.timesync import NavClock

LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class DepthState:
    depth_m: float = math.nan  # below the surface, positive down (NaN: unknown)
    age_s: float = math.inf
    t_s: float = math.nan  # when it was measured (our clock)
    fresh: bool = False
    pressure_pa: float = math.nan
    temperature_c: float = math.nan
    why_not: str = "no depth sensor"  # "" while fresh


def density_kgm3(params) -> float:
    return 1000.0 * float(params["BARO_SPEC_GRAV"])


class DepthInput:
    def __init__(self, settings: DepthSettings, params, nav_clock: NavClock, bus=None):
        """``bus``: an smbus2.SMBus-like object for ``bar30`` (None: opened from ``i2c_bus``)."""
        self.settings = settings
        self.timeout_s = float(params["FS_DEPTH_TOUT"])
        self.depth = DepthFromPressure(density_kgm3(params), settings.calibration_s)
        self.reader = ScaledPressureReader(settings.instance, clock=nav_clock) if settings.source == "mavlink" else None
        self.bar30: Bar30 | None = None
        self.error = ""  # why the sensor could not be used at all
        self._last: DepthSample | None = None
        self._pressure: PressureSample | None = None
        self.on_depth: Callable[[float, float], None] | None = None  # each new depth (t s, m): the estimator's
        if settings.source == "bar30":
            self._open_bar30(bus)

    def _open_bar30(self, bus) -> None:
        try:
            if bus is None:
                import smbus2

                bus = smbus2.SMBus(self.settings.i2c_bus)
            bar = Bar30(bus, self.settings.osr)
            bar.start()
            self.bar30 = bar
        except (OSError, Bar30Error) as exc:
            self.error = f"Bar30 on I2C bus {self.settings.i2c_bus}: {exc}"
            LOG.warning("depth: %s; depth unknown", self.error)

    def set_params(self, params) -> None:
        self.timeout_s = float(params["FS_DEPTH_TOUT"])
        self.depth.density_kgm3 = density_kgm3(params)

    def on_message(self, msg, arrival_s: float) -> None:
        if self.reader is not None:
            self._take(self.reader.on_message(msg, arrival_s))

    def poll(self, now: float) -> None:
        """At the control tick: the Bar30's next conversion step."""
        if self.bar30 is not None:
            s = self.bar30.poll(now)
            if s is not None:
                self._take(PressureSample(s.t_s, s.pressure_pa, s.temperature_c))

    def _take(self, s: PressureSample | None) -> None:
        if s is None:
            return
        self._pressure = s
        d = self.depth.take(s)
        if d is not None:
            self._last = d
            if self.on_depth is not None and not (self.bar30 is not None and self.bar30.fault):
                self.on_depth(d.t_s, d.depth_m)

    @property
    def heard(self) -> bool:
        """A pressure sample has come (from the Bar30 or the nav link)."""
        return self._pressure is not None

    def state(self, now: float) -> DepthState:
        p = self._pressure
        pressure = (p.pressure_pa, p.temperature_c) if p is not None else (math.nan, math.nan)
        if self.settings.source == "none":
            return DepthState(why_not="no depth sensor configured")
        if self.error:
            return DepthState(why_not=self.error)
        d = self._last
        if d is None:
            why = "taking the surface pressure" if p is not None else "no pressure received"
            return DepthState(pressure_pa=pressure[0], temperature_c=pressure[1], why_not=why)
        age = now - d.t_s
        fresh = age <= self.timeout_s and not (self.bar30 is not None and self.bar30.fault)
        why = "" if fresh else (self.bar30.fault if self.bar30 is not None and self.bar30.fault else "depth stale")
        return DepthState(d.depth_m, age, d.t_s, fresh, *pressure, why_not=why)

    def sample(self, st: DepthState) -> LoopSample | None:
        """The vehicle's depth input from the tick's :meth:`state` (core.control.depth.DepthSample;
        ok: fresh), None without a sensor configured."""
        if self.settings.source == "none":
            return None
        return LoopSample(st.depth_m, st.t_s, st.fresh)
