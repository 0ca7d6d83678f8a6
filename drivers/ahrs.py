"""An AHRS over MAVLink (a flight controller on the vehicle): ATTITUDE / ATTITUDE_QUATERNION -> heading samples. Pure.

A flight controller (ArduPilot, PX4, or any AHRS that speaks MAVLink) streams its attitude; the
heading psi is its yaw (rad from north, clockwise), the yaw rate r its body yawspeed (rad/s: for a
level vehicle the same), both measured at ``time_boot_ms``. ``yaw_offset_rad`` is the unit's
mounting (its x axis turned that far to starboard of the hull's): psi_hull = yaw - offset.
``sysid`` (0: the first system and component heard) keeps another system's attitude on the same
link out (drivers.sender: a second FC, another vehicle's GCS stream sent to the wrong port).

Times: the flight controller's boot clock is mapped onto ours by the nav link's
:class:`drivers.timesync.NavClock` (its TIMESYNC answers, or the jitter correction). A boot
clock that jumps back (the FC rebooted) starts the mapping over. A message with a non-finite
field, or a quaternion that is not one, is refused and counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drivers.nav import yaw_from_quaternion
from drivers.sender import StreamSender
from drivers.timesync import NavClock

KINDS = ("ATTITUDE", "ATTITUDE_QUATERNION")


@dataclass(frozen=True)
class AhrsSample:
    t_s: float  # measured at (s, our clock)
    psi_rad: float  # hull heading, from north (rad, wrapped to [-pi, pi))
    r_rads: float  # yaw rate (rad/s)


class AhrsReader:
    def __init__(self, sysid: int = 0, yaw_offset_rad: float = 0.0, clock: NavClock | None = None):
        self.sender, self.yaw_offset_rad = StreamSender("the AHRS", sysid), yaw_offset_rad
        self.clock = clock or NavClock("jitter")
        self.counters = {"attitude": 0, "refused": 0, "other_system": 0, "reboots": 0}
        self.last_error = ""
        self._last_stamp: float | None = None

    def on_message(self, msg, arrival_s: float) -> AhrsSample | None:
        """The sample in an attitude message, or None (another kind, system, or refused)."""
        kind = msg.get_type()
        if kind not in KINDS:
            return None
        if not self.sender.admits(msg):
            self.counters["other_system"] += 1
            self.last_error = self.sender.last_refusal
            return None
        if kind == "ATTITUDE":
            yaw, rate = msg.yaw, msg.yawspeed
        else:
            q = (msg.q1, msg.q2, msg.q3, msg.q4)
            norm = math.sqrt(sum(c * c for c in q)) if all(math.isfinite(c) for c in q) else math.nan
            if not abs(norm - 1.0) < 0.05:
                return self._refuse(f"{kind}: quaternion of norm {norm:.3g}")
            yaw, rate = yaw_from_quaternion(*q), msg.yawspeed
        if not (math.isfinite(yaw) and math.isfinite(rate)):
            return self._refuse(f"{kind}: yaw {yaw} or yawspeed {rate} not finite")
        stamp = msg.time_boot_ms * 1e-3
        if self._last_stamp is not None and stamp < self._last_stamp - 1.0:
            self.clock.restart((msg.get_srcSystem(), msg.get_srcComponent()))  # the flight controller rebooted
            self.counters["reboots"] += 1
        self._last_stamp = stamp
        t = self.clock.local((msg.get_srcSystem(), msg.get_srcComponent()), kind, stamp, arrival_s)
        self.counters["attitude"] += 1
        return AhrsSample(t, math.remainder(float(yaw) - self.yaw_offset_rad, 2.0 * math.pi), float(rate))

    def _refuse(self, why: str) -> None:
        self.counters["refused"] += 1
        self.last_error = why
        return None
