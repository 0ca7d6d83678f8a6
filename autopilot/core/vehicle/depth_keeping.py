"""The vehicle's depth: the depth it holds, the loop that holds it, surfacing. Pure.

Each armed tick the mode says what depth it wants (core.vehicle.modes: ``depth_target``): a
depth (m, down), 0 (the surface), or None (the vertical thruster off: MANUAL, or no depth
sensor). The depth a mode holds where it began (``held``) is taken at its first tick with a
measured depth, as ArduSub's ALT_HOLD takes the depth where it was engaged.

- A target within SURFACE_M of the surface is the surface: with the vehicle there too, the thruster
  is off (a buoyant hull floats at the top); deeper, the loop climbs at DEPTH_SPD_UP. A mode begun
  at the surface (the sensor's noise about 0) holds the surface, so a 2-D mission never turns it.
- Surfacing without a depth (the sensor lost): the thruster pushes up at OPEN_LOOP_UP of its
  thrust, open loop, which cannot harm a vehicle at the surface; never down.
- Every other target is the loop's (core.control.depth), which gives no thrust on a stale depth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.config import Params
from autopilot.core.control.depth import DepthLoop, DepthOutput, DepthSample, fresh
from autopilot.core.lanes.elementwise import Value, where
from autopilot.core.vehicle.thruster_health import ThrusterHealth

SURFACE_M = 0.1  # within this of the surface, asked for the surface, the vertical thruster is off
OPEN_LOOP_UP = 0.5  # of the vertical thruster's thrust, up, surfacing without a depth
_LOOP_PARAMS = ("ADZ_", "PIDZ_", "DEPTH_", "THR_V_", "NAV_PRED", "FS_DEPTH")  # a change rebuilds the loop


def depth_to_hold(depth_m: Value) -> Value:
    """The depth a mode holds where it began at ``depth_m`` (m): the surface within SURFACE_M of it."""
    return where(depth_m > SURFACE_M, depth_m, 0.0)


def at_surface(target_m: Value, depth_m: Value) -> Value:
    """Asked for the surface and there: the vertical thruster is off (floats or lanes, m)."""
    return (target_m <= SURFACE_M) & (depth_m <= SURFACE_M)


@dataclass(slots=True)
class VerticalCommand:
    rpm: float = 0.0  # the vertical thruster (rpm, positive pushes down)
    thrust_n: float = 0.0  # its thrust (N, down)
    target_m: float = math.nan  # the depth asked (m; NaN: none)
    loop: DepthOutput | None = None  # the loop's step, when it ran


class DepthKeeping:
    def __init__(self, params: Params, h: float = 0.02):
        self.h = h
        self.params = params
        self.loop = DepthLoop(params)
        self.stale_s = params["FS_DEPTH_TOUT"]
        self.held: float | None = None  # the depth the mode holds where it began (m)
        self.last_depth = math.nan  # the last fresh depth (m)
        self._off_since: float | None = None  # since when the depth is FS_DEPTH_ERR off its reference
        self.health = ThrusterHealth(params["THR_V_MAX_N"], h, thrusters=1)  # the vertical thruster's

    def set_params(self, params: Params) -> None:
        """Only a change of the loop's own parameters rebuilds it (its observer's estimate is kept otherwise)."""
        changed = any(params[k] != self.params[k] for k in params if k.startswith(_LOOP_PARAMS))
        self.params, self.stale_s = params, params["FS_DEPTH_TOUT"]
        if changed:
            self.loop.set_params(params)

    def fresh(self, sample: DepthSample | None, now: float) -> bool:
        """A depth measured within FS_DEPTH_TOUT."""
        return fresh(sample, now, self.stale_s)

    def mode_began(self) -> None:
        """A new mode: the depth it holds is taken afresh."""
        self.held = None
        self._off_since = None
        self.loop.disengage()

    def observe(self, sample: DepthSample | None, now: float) -> bool:
        """A tick's depth: the last fresh one kept; the depth to hold taken, if none is held yet.
        Returns whether it is fresh."""
        if not self.fresh(sample, now):
            return False
        d = self.last_depth = float(sample.depth_m)
        if self.held is None:
            self.held = float(depth_to_hold(d))  # at the surface (the sensor's noise about 0): the surface
        return True

    def step(
        self, target_m: float | None, sample: DepthSample | None, now: float, extra_n: float = 0.0
    ) -> VerticalCommand:
        """The vertical thruster's command this tick for ``target_m`` (None: off); ``extra_n``: a
        force (N, down) added to the loop's, open loop (an identification's excitation)."""
        if target_m is None or sample is None:
            self.loop.disengage()
            return VerticalCommand()
        fresh = self.fresh(sample, now)
        law = self.loop.thruster
        if target_m <= SURFACE_M and (not fresh or at_surface(target_m, sample.depth_m)):
            self.loop.disengage()
            if fresh:  # at the surface
                return VerticalCommand(target_m=0.0)
            up = -OPEN_LOOP_UP * law.max_n
            rpm, applied = law.command(up)
            return VerticalCommand(rpm, applied.tau_z_n, 0.0)
        out = self.loop.step(max(0.0, target_m), sample, now, self.h, extra_n)
        limit = self.params["FS_DEPTH_ERR"]
        off = out.active and limit > 0.0 and abs(float(sample.depth_m) - float(out.info.v1)) > limit
        self._off_since = (self._off_since if self._off_since is not None else now) if off else None
        return VerticalCommand(out.rpm, out.applied.tau_z_n if out.active else 0.0, max(0.0, target_m), out)

    @property
    def below_surface(self) -> bool:
        """Last known deeper than SURFACE_M."""
        return self.last_depth > SURFACE_M

    def error_s(self, now: float) -> float:
        """How long the depth has been more than FS_DEPTH_ERR from the loop's reference (s)."""
        return 0.0 if self._off_since is None else now - self._off_since

    def count(self, cmd: VerticalCommand) -> None:
        """An armed tick's vertical thrust into the thruster health."""
        self.health.update(cmd.thrust_n, 0.0)
