"""The pre-arm checks, as ArduPilot's AP_Arming runs them: which, in what words, how often. Pure.

``ARMING_CHECK`` is a bitmask of the checks to run, ArduPilot's bits where one applies (1 runs
them all, 0 none); the bits a UUV adds are above ArduPilot's. Each check reads what the runtime
measured (the nav solution, the battery monitor, the log, every configured device) and gives
the reason in ArduPilot's words where ArduPilot has them ("Battery 1 unhealthy", "Logging
failed"). What the mode itself needs (its mission, its home, the depth of a depth mode) and the
fence are always checked, whatever ARMING_CHECK says, as ArduPilot's mode and fence checks are.

While disarmed with a check failing, every failing check is told as "PreArm: <reason>" at
CRITICAL severity every :data:`REPORT_PERIOD_S`, the first half a period after start (as
ArduPilot's PREARM_DISPLAY_PERIOD counter starts at half); an arm command refused is answered
"Arm: <reason>". SYS_STATUS carries the verdict in its PREARM_CHECK bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntFlag

REPORT_PERIOD_S = 30.0  # ArduPilot's PREARM_DISPLAY_PERIOD (at its 1 Hz update)
FORCE_ARM_MAGIC = (2989.0, 21196.0)  # COMPONENT_ARM_DISARM param2 arming past the checks: ArduPilot's, the spec's
FORCE_DISARM_MAGIC = 21196.0


class Check(IntFlag):
    """ARMING_CHECK's bits (ArduPilot's AP_Arming::ArmingChecks where one applies)."""

    ALL = 1 << 0
    BARO = 1 << 1  # the depth (pressure) sensor, as ArduSub checks its external barometer
    GPS = 1 << 3  # a configured GPS receiver heard
    INS = 1 << 4  # the navigation solution: attitude and position fresh, position certain enough
    PARAMETERS = 1 << 5  # parameters consistent with each other and with the configuration
    BATTERY = 1 << 8  # the battery monitor reading, above BATT_ARM_VOLT / BATT_ARM_MAH, no failsafe level
    LOGGING = 1 << 10  # the log directory writable
    DVL = 1 << 24  # the DVL connected and reporting (the UUV's own bits from here)
    ACOUSTIC = 1 << 25  # acoustic positioning (Underwater GPS, USBL) answering
    ESC = 1 << 26  # every configured ESC's status frames arriving
    CLOCK = 1 << 27  # the nav link's clock synchronised (TIMESYNC), when navigation.time asks for it


LABELS = {  # each bit as a ground station's bitmask editor names it (ArduPilot's where it has one)
    Check.ALL: "All",
    Check.BARO: "Barometer (depth sensor)",
    Check.GPS: "GPS",
    Check.INS: "Navigation (INS)",
    Check.PARAMETERS: "Parameters",
    Check.BATTERY: "Battery Level",
    Check.LOGGING: "Logging Available",
    Check.DVL: "DVL",
    Check.ACOUSTIC: "Acoustic positioning",
    Check.ESC: "ESC status",
    Check.CLOCK: "Clock sync",
}


@dataclass(frozen=True)
class DeviceStatus:
    """A configured device as the runtime sees it now: its check bit, healthy or why not."""

    name: str  # what the text calls it ("DVL", "GPS 1", "Underwater GPS", "Depth sensor", ...)
    check: Check
    healthy: bool
    why: str = ""  # what is wrong and what to look at, when not healthy


@dataclass(frozen=True)
class Failure:
    check: Check | None  # None: always checked (the mode's needs, the fence)
    reason: str


def enabled(mask: int, check: Check) -> bool:
    """Whether ARMING_CHECK ``mask`` runs ``check`` (bit 0 runs them all)."""
    return bool(mask & Check.ALL) or bool(mask & check)


def device_failures(devices, mask: int) -> list[Failure]:
    return [
        Failure(d.check, f"{d.name}: {d.why}" if d.why else f"{d.name} not healthy")
        for d in devices
        if not d.healthy and enabled(mask, d.check)
    ]


def parameter_problems(params) -> str:
    """What the parameters say that cannot all be true ("": nothing), the PARAMETERS check."""
    p, out = params, []
    if not p["LOS_SS_U0"] < p["LOS_SS_U1"]:
        out.append(f"LOS_SS_U0 ({p['LOS_SS_U0']:g}) must be below LOS_SS_U1 ({p['LOS_SS_U1']:g})")
    if p["SID_DEPTH"] > p["DEPTH_MAX"]:
        out.append(f"SID_DEPTH ({p['SID_DEPTH']:g} m) is beyond DEPTH_MAX ({p['DEPTH_MAX']:g} m)")
    if p["LOIT_SPEED_MIN"] > p["WP_SPEED"]:
        out.append(f"LOIT_SPEED_MIN ({p['LOIT_SPEED_MIN']:g}) is above WP_SPEED ({p['WP_SPEED']:g})")
    return "; ".join(out)


class PreArmReport:
    """When to tell the failing checks again: half a period after the first tick, then every period."""

    def __init__(self, period_s: float = REPORT_PERIOD_S):
        self.period_s = period_s
        self.next_s = math.nan

    def due(self, now: float, failing: bool, armed: bool) -> bool:
        """Whether to tell the failures at this tick (the count runs on whether or not any fails)."""
        if math.isnan(self.next_s):
            self.next_s = now + 0.5 * self.period_s
        if now < self.next_s:
            return False
        self.next_s = now + self.period_s
        return failing and not armed
