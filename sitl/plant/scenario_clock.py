"""A scenario's clock: when its t = 0 is on the simulator's clock. Pure.

Every time a scenario gives (the environment's current steps and yaw disturbance, the nav
conditions' windows, the faults) counts from its epoch: in uuv-sim the simulation's start; in
uuv-sitl, by default, the step the thrusters are first commanded to turn (how long after the
simulator starts a ground station arms is wall time, which would put a fault at a different
point of the mission in every run). Before the epoch is known the scenario stands at t = 0.
"""

from __future__ import annotations

import numpy as np


class ScenarioClock:
    def __init__(self, epoch_s: float | None = 0.0):
        self.epoch_s = epoch_s  # sim time (s) of the scenario's t = 0; None: not started yet

    @property
    def started(self) -> bool:
        return self.epoch_s is not None

    def start(self, t: float) -> None:
        """The scenario begins at sim time t (s)."""
        self.epoch_s = t

    def at(self, t):
        """Sim time t (s; float or array) on the scenario's clock: 0 before the epoch, and while it
        is not known."""
        if self.epoch_s is None:
            return 0.0 * t
        return t if self.epoch_s == 0.0 else np.maximum(t - self.epoch_s, 0.0)
