"""Station keeping for an underactuated hull: LOITER, HOLD (HOLD_KEEP_POS = 1), waypoint holds. Pure.

An underactuated vehicle cannot push sideways, so it cannot hold a point the way a thruster-
vectored ROV does. It does what ArduPilot Rover's loiter does for a boat: inside LOIT_RADIUS
of the point the thrusters are off and the vehicle drifts; pushed outside it, it turns to the
point and drives there, and stops again once close. In a current the vehicle settles nose into
the current, drifting back, driving up, with thrust that never needs to reverse.

Entered at speed (a pause mid-leg), the vehicle first brakes: heading held, surge speed over
ground driven to zero (with the gentle astern thrust the pilot allows) until |u| < BRAKED_MS,
so it stops near the point instead of coasting metres past it. Then, per step (x north,
y east, m; the point (x_p, y_p)):

    d      = |p - x|                          distance to the point (m)
    b      = atan2(y_p - y, x_p - x)          bearing to it (rad, from north)
    approach starts when d > R (LOIT_RADIUS) and ends when d < R_STOP_FRACTION * R, or when the
    point falls abeam or behind after the vehicle had turned to it (it drove past);
    while approaching: psi_d = b, speed_d = clip(LOIT_SPEED_GAIN * d, LOIT_SPEED_MIN, WP_SPEED)
                       scaled by 1 - 0.5 min(|b - psi| / 90 deg, 1) (Rover's slow-down while
                       turning: half speed at 90 deg off); a point astern when the approach
                       begins is approached stern first at LOIT_SPEED_MIN (Rover's LOIT_TYPE 0:
                       reverse to a point behind rather than turn round for it) -- unless the
                       point gets ASTERN_MAX_FRACTION x R away meanwhile: then bow first;
    while drifting:    thrust off (``approach`` False: the pilot commands zero and does not run
                       the controllers; they are engaged afresh when an approach starts).

One vehicle (floats); the batch simulator does not loiter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.config import Params
from autopilot.core.geometry.angles import wrap_pi

R_STOP_FRACTION = 0.25  # an approach ends this close to the point, as a share of LOIT_RADIUS
BRAKED_MS = 0.1  # braking on entry ends below this surge speed over ground (m/s)
ASTERN_MAX_FRACTION = 2.0  # a stern-first approach that lets the point get this far (x LOIT_RADIUS) turns round


@dataclass(slots=True)
class LoiterInfo:
    psi_d: float = 0.0  # desired heading (rad)
    speed_d: float = 0.0  # desired surge speed over ground (m/s)
    dist_m: float = 0.0  # distance to the point (m)
    approach: bool = False  # driving to the point (False: thrusters off, drifting)
    started: bool = False  # an approach began this step (the controllers engage afresh)
    aligned: bool = False  # during this approach the leading end has pointed within 45 deg of the point
    astern: bool = False  # this approach goes stern first (the point was astern when it began)
    # what a GuidanceInfo also carries, so telemetry reads either the same way
    xtrack_m: float = 0.0  # the distance again (the cross-track of station keeping)
    beta_i: float = 0.0  # the bearing to the point (rad)
    complete: bool = False
    switched: bool = False
    wp_index: int = 0


class StationKeeping:
    def __init__(self, params: Params):
        self.set_params(params)
        self.x_p = self.y_p = 0.0
        self.info = LoiterInfo()

    def set_params(self, params: Params) -> None:
        self.radius = params["LOIT_RADIUS"]
        self.gain = params["LOIT_SPEED_GAIN"]
        self.speed_min = params["LOIT_SPEED_MIN"]
        self.speed_max = max(params["WP_SPEED"], self.speed_min)

    def start(self, x_p: float, y_p: float) -> None:
        """Keep station at (x_p, y_p) m north/east of the origin: brake, then drift until pushed out."""
        self.x_p, self.y_p = float(x_p), float(y_p)
        self.info = LoiterInfo()
        self.braking = True
        self._brake_psi: float | None = None

    def step(self, x: float, y: float, psi: float, u: float = 0.0) -> LoiterInfo:
        """One step at (x, y) m, heading psi (rad), surge speed over ground u (m/s)."""
        i = self.info
        if self.braking:
            if abs(u) >= BRAKED_MS:
                i.started = not i.approach
                i.approach = True
                if self._brake_psi is None:
                    self._brake_psi = psi
                i.psi_d, i.speed_d = self._brake_psi, 0.0
                i.dist_m = i.xtrack_m = math.hypot(self.x_p - x, self.y_p - y)
                i.beta_i = math.atan2(self.y_p - y, self.x_p - x)
                return i
            self.braking = False
            i.approach = False
        dx, dy = self.x_p - x, self.y_p - y
        d = math.hypot(dx, dy)
        b = math.atan2(dy, dx)
        off = wrap_pi(b - psi)
        was = i.approach
        if not was and d > self.radius:  # an approach starts: bow first, or stern first if the point is astern
            i.astern = abs(off) > 0.5 * math.pi
        elif was and i.astern and d > ASTERN_MAX_FRACTION * self.radius:
            i.astern, i.aligned = False, False  # losing ground stern first (a current too strong astern): turn round
        rel = wrap_pi(off - math.pi) if i.astern else off  # the point's bearing off the end that leads
        if was:
            i.aligned = i.aligned or abs(rel) < 0.25 * math.pi
            i.approach = d >= R_STOP_FRACTION * self.radius and not (i.aligned and abs(rel) > 0.5 * math.pi)
        else:
            i.approach = d > self.radius
            i.aligned = abs(rel) < 0.25 * math.pi
        i.started = i.approach and not was
        i.dist_m = i.xtrack_m = d
        i.beta_i = b
        if i.approach:
            i.psi_d = wrap_pi(b + math.pi) if i.astern else b
            top = self.speed_min if i.astern else self.speed_max
            speed = min(max(self.gain * d, self.speed_min), top) * (1.0 - 0.5 * min(abs(rel) / (0.5 * math.pi), 1.0))
            i.speed_d = -speed if i.astern else speed
        else:
            i.psi_d, i.speed_d = psi, 0.0
        return i
