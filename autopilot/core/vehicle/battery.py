"""The battery as the ESCs report it: charge used, remaining, low and critical levels. Pure.

Inputs each control tick: the pack voltage and current (the mean of the ESCs' input voltages,
the sum of their input currents; None when they do not report them) and the time. As
ArduPilot's AP_BattMonitor does:
- consumed charge = the integral of the current (mAh); remaining = 100 (1 - consumed /
  BATT_CAPACITY) %, unknown without a capacity (0);
- LOW when the voltage stays below BATT_LOW_VOLT for BATT_LOW_TIMER s, or the remaining charge
  falls below BATT_LOW_MAH; CRITICAL likewise with BATT_CRT_VOLT / BATT_CRT_MAH (a threshold of 0
  is off). A level once reached is kept (a sagging pack recovers its voltage at rest; it has not
  recovered its charge), as ArduPilot keeps a battery failsafe until reboot;
- the actions (BATT_FS_LOW_ACT, BATT_FS_CRT_ACT: none, RTL, HOLD) are the vehicle's
  (core.vehicle.failsafes).
A voltage that stops being reported freezes the monitor (no level is raised from silence).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from autopilot.config import Params


class BatteryLevel(IntEnum):
    """MAVLink MAV_BATTERY_CHARGE_STATE, the part of it used here."""

    UNKNOWN = 0
    OK = 1
    LOW = 2
    CRITICAL = 3


@dataclass(frozen=True)
class BatteryState:
    voltage_v: float | None = None
    current_a: float | None = None
    consumed_mah: float = 0.0
    remaining_pct: float | None = None  # None: no capacity set, or nothing reported yet
    level: BatteryLevel = BatteryLevel.UNKNOWN


class BatteryMonitor:
    def __init__(self, params: Params):
        self.set_params(params)
        self.consumed_mah = 0.0
        self.level = BatteryLevel.UNKNOWN
        self._t: float | None = None
        self._low_since: float | None = None
        self._crt_since: float | None = None
        self.state = BatteryState()

    def set_params(self, p: Params) -> None:
        self.capacity_mah = p["BATT_CAPACITY"]
        self.low_v, self.crt_v = p["BATT_LOW_VOLT"], p["BATT_CRT_VOLT"]
        self.low_mah, self.crt_mah = p["BATT_LOW_MAH"], p["BATT_CRT_MAH"]
        self.timer_s = p["BATT_LOW_TIMER"]

    def update(self, now: float, voltage_v: float | None, current_a: float | None) -> BatteryState:
        if voltage_v is None or not math.isfinite(voltage_v):
            self._t = None  # silence: no integration across the gap, no level from it
            self.state = BatteryState(None, None, self.consumed_mah, self._remaining(), self.level)
            return self.state
        if current_a is not None and math.isfinite(current_a) and self._t is not None:
            self.consumed_mah += max(0.0, current_a) * (now - self._t) / 3.6  # A s -> mAh
        self._t = now
        remaining = self._remaining()
        left_mah = None if remaining is None else self.capacity_mah - self.consumed_mah
        self._low_since = self._below(self._low_since, voltage_v, self.low_v, now)
        self._crt_since = self._below(self._crt_since, voltage_v, self.crt_v, now)
        crt = self._held(self._crt_since, now) or (
            left_mah is not None and self.crt_mah > 0 and left_mah < self.crt_mah
        )
        low = self._held(self._low_since, now) or (
            left_mah is not None and self.low_mah > 0 and left_mah < self.low_mah
        )
        level = BatteryLevel.CRITICAL if crt else BatteryLevel.LOW if low else BatteryLevel.OK
        self.level = max(self.level, level)
        self.state = BatteryState(voltage_v, current_a, self.consumed_mah, remaining, self.level)
        return self.state

    def arming_failure(self, arm_volt: float = 0.0, arm_mah: float = 0.0) -> str | None:
        """Why this battery forbids arming, in ArduPilot's words and order (AP_BattMonitor's
        arming checks, battery 1), or None: not reporting; below BATT_ARM_VOLT / BATT_ARM_MAH (0:
        off); at a failsafe threshold now (voltage, or charge left); thresholds inverted."""
        v, left = self.state.voltage_v, self.capacity_mah - self.consumed_mah
        cap = self.capacity_mah > 0
        mah_inverted = self.crt_mah > 0 and self.low_mah > 0 and not self.low_mah > self.crt_mah
        volt_inverted = self.crt_v > 0 and self.low_v > 0 and not self.low_v > self.crt_v
        checks = (
            (v is None, "unhealthy"),
            (v is not None and arm_volt > 0 and v < arm_volt, "below minimum arming voltage"),
            (cap and arm_mah > 0 and left < arm_mah, "below minimum arming capacity"),
            (v is not None and self.low_v > 0 and v < self.low_v, "low voltage failsafe"),
            (cap and self.low_mah > 0 and left < self.low_mah, "low capacity failsafe"),
            (v is not None and self.crt_v > 0 and v < self.crt_v, "critical voltage failsafe"),
            (cap and self.crt_mah > 0 and left < self.crt_mah, "critical capacity failsafe"),
            (mah_inverted, "capacity failsafe critical >= low"),
            (volt_inverted, "voltage failsafe critical >= low"),
        )
        return next((f"Battery 1 {why}" for bad, why in checks if bad), None)

    def _remaining(self) -> float | None:
        if self.capacity_mah <= 0:
            return None
        return max(0.0, min(100.0, 100.0 * (1.0 - self.consumed_mah / self.capacity_mah)))

    @staticmethod
    def _below(since: float | None, v: float, threshold: float, now: float) -> float | None:
        if threshold <= 0 or v >= threshold:
            return None
        return now if since is None else since

    def _held(self, since: float | None, now: float) -> bool:
        return since is not None and now - since >= self.timer_s
