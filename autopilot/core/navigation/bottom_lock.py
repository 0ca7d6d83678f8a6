"""Bottom lock: how long velocity over ground has not been measured, and when the pilot starts
learning the crab angle without it (FS_DVL_ACT crab). Pure.

The timer is the navigation's, read by the pilot (crab learning) and through the tick's failsafe
inputs (``velocity_lost_s``) by the bottom-lock failsafe row (core.vehicle.failsafes)."""

from __future__ import annotations

import math

from autopilot.core.lanes.elementwise import Value, minimum, where


class BottomLockTimer:
    """How long velocity over ground has not been measured (s): the one timer behind the
    bottom-lock failsafe and the pilot's crab learning. Elementwise: a lane each for a batch."""

    def __init__(self):
        self.since: Value = math.inf  # when the samples began to come without velocity (inf: they do not)

    def update(self, t: float, vel_ok) -> None:
        """A nav sample at control time ``t`` (s) with (``vel_ok``) or without a velocity."""
        if vel_ok is True and type(self.since) is float and self.since == math.inf:
            return
        self.since = where(vel_ok, math.inf, minimum(self.since, t + 0.0 * vel_ok))

    def lost_s(self, t: float) -> Value:
        """Seconds without a velocity at ``t`` (0 while it is measured)."""
        if type(self.since) is float:
            return max(0.0, t - self.since) if self.since != math.inf else 0.0
        return where(self.since < math.inf, t - self.since, 0.0)


def crab_after_s(params) -> float | None:
    """With FS_DVL_ACT crab (the failsafe action the pilot carries out itself): the pilot learns
    the crab angle once velocity has not been measured for FS_DVL_TOUT s; None otherwise."""
    return params["FS_DVL_TOUT"] if params.choice("FS_DVL_ACT") == "crab" else None
