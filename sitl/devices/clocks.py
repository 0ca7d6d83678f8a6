"""The clocks of SITL's emulated devices: each runs with an offset and a drift from the simulator's. Pure.

A vehicle's sensors stamp their samples on clocks of their own (a flight controller's boot
clock, an INS's, a DVL's Unix time), none of them the vehicle computer's. SITL's devices do the
same, so the autopilot must find each sample's age as it does on a vehicle (TIMESYNC, a DVL's
stated delay) and a bug there shows in SITL. ``DeviceClock(0, 0)`` is the simulator's own clock.
"""

from __future__ import annotations

from dataclasses import dataclass

UNIX_2026_S = 1_767_225_600.0  # 2026-01-01T00:00:00Z: where a device on Unix time starts its day in SITL


@dataclass(frozen=True)
class DeviceClock:
    offset_s: float = 0.0  # the device's time when the simulator's is 0 (s)
    drift_ppm: float = 0.0  # how much faster it runs (parts per million)

    def at(self, sim_t_s: float) -> float:
        """The device's reading (s) at simulator time ``sim_t_s``."""
        return self.offset_s + sim_t_s * (1.0 + self.drift_ppm * 1e-6)


@dataclass(frozen=True)
class SensorClocks:
    """The nav link's peer (the AHRS / INS that sends ATTITUDE and ODOMETRY and answers TIMESYNC,
    on its boot clock) and the DVL (Unix time, as the A50 stamps its reports)."""

    nav: DeviceClock = DeviceClock()
    dvl: DeviceClock = DeviceClock()

    @classmethod
    def own(cls, offset_s: float, drift_ppm: float) -> SensorClocks:
        """The nav peer ``offset_s`` ahead and ``drift_ppm`` fast; the DVL on Unix time, as far off
        the other way (so no two clocks agree)."""
        return cls(DeviceClock(offset_s, drift_ppm), DeviceClock(UNIX_2026_S + offset_s, -drift_ppm))


SHARED = SensorClocks()  # every device on the simulator's clock (the old SITL; not what a vehicle has)
