"""The identification manoeuvre the vehicle flies itself (SYSID mode; uuv-identify fits its log). Pure.

A schedule of segments, each with its own time limit, that excites the surge and the
sway-yaw dynamics one at a time while the loop that is not being excited stays closed, so the
vehicle stays near where it began and at a bounded speed:

=========  ==========================================================================  =======
segment    what is flown                                                               time (s)
=========  ==========================================================================  =======
SETTLE     heading held at the start heading, surge speed held at SID_SPEED: the       20
           force that holds it (its mean over the last 8 s) is the unit F of SURGE
SURGE      heading held; the surge force stepped open loop through                     8 x 15
           :data:`SURGE_LEVELS` x F (one level astern, one coasting)
YAW_SLOW   surge speed held at SID_SPEED / 2; the yaw moment +/-M open loop, switched  60
           after pseudo-random 1-4 s intervals (a PRBS)
YAW        the same at SID_SPEED                                                        60
ZIGZAG     speed held at SID_SPEED; moment +/-M, reversed each time the heading        60
           passes SID_ZZ_DEG either side of where the segment began (the 10/10
           zigzag, with the moment for the rudder)
SPIN       no surge force; moment PRBS: one thruster ahead, the other astern, so       40
           the net surge force shows how much less a propeller gives astern
DIVE       (with a depth measured and SID_DEPTH > 0) heading held, at rest: the depth   60
           loop takes the vehicle to SID_DEPTH
HEAVE      the depth loop holds SID_DEPTH -/+ 1 m, switched every 15 s (dives and      90
           climbs at the vertical speed limits), with a vertical force +/-Z added
           open loop, switched after pseudo-random 1-4 s intervals (a PRBS)
=========  ==========================================================================  =======

M is SID_MOMENT percent of the pair's full moment, Z SID_HEAVE percent of the vertical
thruster's. Six minutes in all (two and a half more with the heave segments); the mode
(core.vehicle.modes.SysidMode) ends it early, in HOLD, on any failsafe or beyond SID_RADIUS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from autopilot.core.geometry.angles import wrap_pi

SURGE_LEVELS = (1.0, 0.4, 1.6, 2.2, 0.7, 0.0, -0.8, 0.0)  # x F, 15 s each
SURGE_STEP_S = 15.0
SETTLE_S = 20.0
SETTLE_MEAN_S = 8.0  # F is the held force's mean over the settle's last seconds
PRBS_S = (1.0, 2.0, 3.0, 4.0)  # the PRBS's intervals, drawn from these
HEAVE_STEP_M, HEAVE_STEP_S = 1.0, 15.0  # the heave segment's depth steps: +/- 1 m every 15 s
_PRBS_SEED = 0x5EED


class Segment(IntEnum):
    """A part of the manoeuvre; its number is the control log's ``sysid`` column (0: none)."""

    SETTLE = 1
    SURGE = 2
    YAW_SLOW = 3
    YAW = 4
    ZIGZAG = 5
    SPIN = 6
    DIVE = 7
    HEAVE = 8


DURATION_S = {
    Segment.SETTLE: SETTLE_S,
    Segment.SURGE: SURGE_STEP_S * len(SURGE_LEVELS),
    Segment.YAW_SLOW: 60.0,
    Segment.YAW: 60.0,
    Segment.ZIGZAG: 60.0,
    Segment.SPIN: 40.0,
    Segment.DIVE: 60.0,
    Segment.HEAVE: 90.0,
}
HEAVE_SEGMENTS = (Segment.DIVE, Segment.HEAVE)
TOTAL_S = sum(d for s, d in DURATION_S.items() if s not in HEAVE_SEGMENTS)  # without the heave segments
HEAVE_TOTAL_S = sum(DURATION_S[s] for s in HEAVE_SEGMENTS)


@dataclass(frozen=True)
class SysidSettings:
    speed_ms: float = 1.0  # SID_SPEED: cruise speed of the yaw segments (m/s over ground)
    moment_nm: float = 3.84  # the yaw excitation's amplitude (N m): SID_MOMENT % of the full moment
    zigzag_rad: float = math.radians(10.0)  # SID_ZZ_DEG
    radius_m: float = 300.0  # SID_RADIUS: ended (HOLD) farther than this from where it began
    max_force_n: float = 160.0  # both thrusters' full surge force: F is kept to a third of it
    heave_depth_m: float = 3.0  # SID_DEPTH (0: no heave segments)
    heave_force_n: float = 6.0  # the heave excitation's amplitude (N): SID_HEAVE % of THR_V_MAX_N

    @classmethod
    def from_params(cls, p) -> SysidSettings:
        full_moment = 2.0 * p["MIX_ARM"] * p["THR_MAX_N"]
        return cls(
            p["SID_SPEED"],
            p["SID_MOMENT"] / 100.0 * full_moment,
            math.radians(p["SID_ZZ_DEG"]),
            p["SID_RADIUS"],
            2.0 * p["THR_MAX_N"],
            p["SID_DEPTH"],
            p["SID_HEAVE"] / 100.0 * p["THR_V_MAX_N"],
        )


@dataclass(slots=True)
class Excitation:
    """One tick of the manoeuvre: what the controllers hold and what is given open loop.

    ``psi_d`` (rad) / ``speed_d`` (m/s) are held by the heading / surge controller; where
    ``tau_r`` (N m) / ``tau_u`` (N) is given instead, that loop is open (its reference NaN).
    """

    segment: Segment
    psi_d: float
    speed_d: float
    tau_u: float | None = None
    tau_r: float | None = None
    done: bool = False  # the manoeuvre is over
    depth_d: float | None = None  # the heave segments: the depth the depth loop holds (m)
    tau_z: float = 0.0  # ... and the vertical force added to its output open loop (N, down)
    # what a GuidanceInfo also carries, so the record and the telemetry read any route's alike
    xtrack_m: float = math.nan
    dist_m: float = math.nan
    beta_i: float = math.nan
    switched: bool = False
    wp_index: int = -1

    @property
    def complete(self) -> bool:
        return self.done


def prbs_switches(duration_s: float, seed: int = _PRBS_SEED) -> list[float]:
    """Times (s from the segment's start) at which the PRBS changes sign: intervals from
    :data:`PRBS_S` by a fixed linear congruential sequence, so every flight of it is the same."""
    out, t, x = [], 0.0, seed
    while True:
        x = (1103515245 * x + 12345) % 2**31
        t += PRBS_S[(x >> 16) % len(PRBS_S)]
        if t >= duration_s:
            return out
        out.append(t)


class Manoeuvre:
    """The schedule, stepped once per control tick from where and how the vehicle began."""

    def __init__(self, settings: SysidSettings, t0: float, psi0_rad: float, heave: bool = False):
        """``heave``: fly the heave segments too (a depth is measured and SID_DEPTH > 0)."""
        self.s = settings
        self.segments = tuple(s for s in Segment if s not in HEAVE_SEGMENTS or (heave and settings.heave_depth_m > 0.0))
        self.t0 = t0
        self.psi0 = psi0_rad
        self.force_n = math.nan  # F, known once SETTLE is over
        self._settle_sum = 0.0
        self._settle_n = 0
        self._switches = {
            seg: prbs_switches(DURATION_S[seg], _PRBS_SEED + int(seg))
            for seg in (Segment.YAW_SLOW, Segment.YAW, Segment.SPIN, Segment.HEAVE)
        }
        self._zz_sign = 1.0
        self._zz_psi0: float | None = None
        self.segment = Segment.SETTLE

    def _where(self, t: float) -> tuple[Segment, float] | None:
        """The segment at ``t`` and the time into it; None once the manoeuvre is over."""
        dt = t - self.t0
        for seg in self.segments:
            d = DURATION_S[seg]
            if dt < d:
                return seg, dt
            dt -= d
        return None

    def _prbs(self, seg: Segment, dt: float, amplitude: float | None = None) -> float:
        flips = sum(1 for ts in self._switches[seg] if ts <= dt)
        return (self.s.moment_nm if amplitude is None else amplitude) * (1.0 if flips % 2 == 0 else -1.0)

    def step(self, t: float, psi_rad: float, tau_u_applied: float) -> Excitation:
        """The excitation at control time ``t`` (s), the vehicle at heading ``psi_rad`` having
        been given ``tau_u_applied`` (N) on the tick before."""
        at = self._where(t)
        if at is None:
            return Excitation(self.segment, math.nan, math.nan, 0.0, 0.0, done=True)
        seg, dt = at
        self.segment = seg
        speed = self.s.speed_ms
        if seg is Segment.SETTLE:
            if dt >= SETTLE_S - SETTLE_MEAN_S:
                self._settle_sum += tau_u_applied
                self._settle_n += 1
            return Excitation(seg, self.psi0, speed)
        if math.isnan(self.force_n):
            mean = self._settle_sum / self._settle_n if self._settle_n else 0.0
            self.force_n = min(max(mean, 0.02 * self.s.max_force_n), self.s.max_force_n / 3.0)
        if seg is Segment.SURGE:
            level = SURGE_LEVELS[min(int(dt // SURGE_STEP_S), len(SURGE_LEVELS) - 1)]
            return Excitation(seg, self.psi0, math.nan, tau_u=level * self.force_n)
        if seg is Segment.YAW_SLOW:
            return Excitation(seg, math.nan, 0.5 * speed, tau_r=self._prbs(seg, dt))
        if seg is Segment.YAW:
            return Excitation(seg, math.nan, speed, tau_r=self._prbs(seg, dt))
        if seg is Segment.ZIGZAG:
            if self._zz_psi0 is None:
                self._zz_psi0 = psi_rad
            off = wrap_pi(psi_rad - self._zz_psi0)
            if self._zz_sign > 0 and off >= self.s.zigzag_rad:
                self._zz_sign = -1.0
            elif self._zz_sign < 0 and off <= -self.s.zigzag_rad:
                self._zz_sign = 1.0
            return Excitation(seg, math.nan, speed, tau_r=self._zz_sign * self.s.moment_nm)
        if seg is Segment.DIVE:
            return Excitation(seg, self.psi0, 0.0, depth_d=self.s.heave_depth_m)
        if seg is Segment.HEAVE:
            force = self._prbs(seg, dt, self.s.heave_force_n)
            depth = self.s.heave_depth_m + (HEAVE_STEP_M if int(dt // HEAVE_STEP_S) % 2 == 0 else -HEAVE_STEP_M)
            return Excitation(seg, self.psi0, 0.0, depth_d=max(depth, HEAVE_STEP_M), tau_z=force)
        return Excitation(seg, math.nan, math.nan, tau_u=0.0, tau_r=self._prbs(seg, dt))
