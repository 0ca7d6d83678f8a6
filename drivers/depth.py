"""Depth from a pressure sensor: the Bar30 on I2C (drivers.ms5837), or a flight controller's
external pressure sensor over MAVLink (SCALED_PRESSURE2, where ArduSub puts it). Pure.

Depth below the surface (m, positive down) = (p - p_surface) / (rho g). The surface pressure is
taken as ArduSub takes its ground pressure: at start-up, the mean of the first
``calibration_s`` of samples, the vehicle at the surface; :meth:`DepthFromPressure.recalibrate`
takes it again (ArduSub's MAV_CMD_PREFLIGHT_CALIBRATION with param3 = 1). ``density_kgm3``:
997 fresh, 1029 salt water (ArduSub's BARO_SPEC_GRAV x 1000 kg/m^3 near enough).

:class:`ScaledPressureReader` turns SCALED_PRESSURE / 2 / 3 into samples on our clock, as
drivers.ahrs does ATTITUDE: its ``time_boot_ms`` mapped by the nav link's NavClock, a boot
clock that jumps back (the flight controller rebooted) starting the mapping over, a message
with a pressure that is not a finite positive number refused and counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drivers.ms5837 import FRESH_WATER, G
from drivers.sender import StreamSender
from drivers.timesync import NavClock

PRESSURE_KINDS = ("SCALED_PRESSURE", "SCALED_PRESSURE2", "SCALED_PRESSURE3")


@dataclass(frozen=True)
class PressureSample:
    t_s: float  # measured at (s, our clock)
    pressure_pa: float  # absolute
    temperature_c: float


@dataclass(frozen=True)
class DepthSample:
    t_s: float
    depth_m: float  # below the surface, positive down
    pressure_pa: float
    temperature_c: float


class DepthFromPressure:
    def __init__(self, density_kgm3: float = FRESH_WATER, calibration_s: float = 2.0):
        if not density_kgm3 > 0 or not calibration_s >= 0:
            raise ValueError(f"density {density_kgm3} kg/m^3 and calibration {calibration_s} s: must be positive")
        self.density_kgm3, self.calibration_s = density_kgm3, calibration_s
        self.surface_pa = math.nan
        self._since: float | None = None  # the first sample of the calibration under way
        self._sum = 0.0
        self._n = 0

    @property
    def calibrated(self) -> bool:
        return math.isfinite(self.surface_pa)

    def recalibrate(self) -> None:
        """Take the surface pressure again from the next samples (the vehicle at the surface)."""
        self.surface_pa, self._since, self._sum, self._n = math.nan, None, 0.0, 0

    def take(self, s: PressureSample) -> DepthSample | None:
        """The sample's depth, or None while the surface pressure is being taken."""
        if not self.calibrated:
            if self._since is None:
                self._since = s.t_s
            self._sum += s.pressure_pa
            self._n += 1
            if s.t_s - self._since < self.calibration_s:
                return None
            self.surface_pa = self._sum / self._n
        return DepthSample(
            s.t_s, (s.pressure_pa - self.surface_pa) / (self.density_kgm3 * G), s.pressure_pa, s.temperature_c
        )


class ScaledPressureReader:
    """SCALED_PRESSURE``instance`` (1: SCALED_PRESSURE, 2: SCALED_PRESSURE2, 3) from ``sysid`` (0: the first
    system and component heard: drivers.sender)."""

    def __init__(self, instance: int = 2, sysid: int = 0, clock: NavClock | None = None):
        if instance not in (1, 2, 3):
            raise ValueError(f"pressure instance {instance}: expected 1, 2 or 3")
        self.kind = PRESSURE_KINDS[instance - 1]
        self.sender = StreamSender("the pressure sensor", sysid)
        self.clock = clock or NavClock("jitter")
        self.counters = {"pressure": 0, "refused": 0, "other_system": 0, "reboots": 0}
        self.last_error = ""
        self._last_stamp: float | None = None

    def on_message(self, msg, arrival_s: float) -> PressureSample | None:
        if msg.get_type() != self.kind:
            return None
        if not self.sender.admits(msg):
            self.counters["other_system"] += 1
            self.last_error = self.sender.last_refusal
            return None
        p_hpa, t_cdeg = msg.press_abs, msg.temperature
        if not (math.isfinite(p_hpa) and p_hpa > 0.0):
            self.counters["refused"] += 1
            self.last_error = f"{self.kind}: press_abs {p_hpa} hPa is not a pressure"
            return None
        stamp = msg.time_boot_ms * 1e-3
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        if self._last_stamp is not None and stamp < self._last_stamp - 1.0:
            self.clock.restart(source)  # the flight controller rebooted
            self.counters["reboots"] += 1
        self._last_stamp = stamp
        self.counters["pressure"] += 1
        return PressureSample(self.clock.local(source, self.kind, stamp, arrival_s), p_hpa * 100.0, t_cdeg / 100.0)
