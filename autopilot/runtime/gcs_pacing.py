"""The GCS's share of the wall-clock loop: its reads and its tick between control ticks.

As in ArduPilot's scheduler, on the wall clock the GCS gets the time between control ticks: its
links pause just before each tick (the loop wakes for that only when a GCS sent something in the
last period; an idle link pauses itself on its first read in the window) and its own tick
(telemetry, parameter bursts) runs right after one, so a flood cannot delay the control step.
On SITL's clock the step waits for the simulator's time anyway and the GCS keeps its own
wall-time timer (no pacing).
"""

from __future__ import annotations

import asyncio
import math

from autopilot.runtime.gcs import TICK_S, GcsService


class GcsPacing:
    def __init__(self, gcs: GcsService, rate_hz: float, loop_clock, wall):
        self.gcs = gcs
        self.rate_hz = rate_hz
        self.wall = wall
        self.loop = None  # the FixedRateLoop calling quiet(): set once it exists
        self._last_tick = -math.inf
        gcs.links.clock = loop_clock  # the links hold reads from the loop's next quiet window on

    def busy(self) -> bool:
        """Did a GCS send anything during the last period? Only then does the loop wake for the
        quiet window: an idle link costs no extra wake-up (a read would pause it anyway)."""
        return self.gcs.links.read_since

    def quiet(self, quiet: bool) -> None:
        links = self.gcs.links
        if not quiet:
            links.hold_from = self.loop.next_quiet  # reads pause themselves from the next window on
            links.read_since = False
        links.pause_reading(quiet)
        # every second control tick at 50 Hz: TICK_S (50 ms) rounded down to whole ticks
        now = self.wall()
        if not quiet and now - self._last_tick >= TICK_S - 0.5 / self.rate_hz:
            self._last_tick = now
            asyncio.get_running_loop().call_soon(self.gcs.tick)  # after this step, well before the next
