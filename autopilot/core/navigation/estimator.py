"""Dead reckoning from an AHRS, a DVL and the hull's speed through the water, with the water
current, corrected by position fixes (GPS, acoustic): the nav state the pilot uses. Pure.

Samples come with their measurement times (s, the autopilot's clock):
- AHRS: heading psi (rad, from north) and yaw rate r (rad/s) -- taken as they are;
- DVL: velocity over ground in the DVL's frame (vx forward, vy starboard when mounted as shipped),
  its figure of merit (m/s, the expected error) and bottom lock. The DVL's x axis is turned
  ``mount_yaw_rad`` from the vehicle's (to starboard positive), so the body velocity is
      u = vx cos a - vy sin a,   v = vx sin a + vy cos a;
  a sample without bottom lock or with fom above ``max_fom_ms`` is not used (``rejected``);
- fixes: a position (north, east m from the origin) with its standard deviation and measurement
  time: GPS while surfaced, acoustic positioning (USBL, Water Linked Underwater GPS) underwater.

A Kalman filter over five states: position (north, east m), the water current (north, east
m/s), the AHRS's heading bias b (rad; measured heading = true + b), and the error acoustic
fixes share (an Underwater GPS's topside GNSS: in the covariance only), one 7 x 7 covariance P.

Between samples the position is carried forward with the last body velocity rotated by the
heading estimate psi - b at each step (dead reckoning: x' = u cos psi - v sin psi, y' = u sin psi +
v cos psi); when the next sample comes, the stretch between the two is taken on their mean
(trapezoidal: the velocity changed along it). A wrong bias turns that velocity, so P carries the
position's coupling to it (d(x', y')/db = (y', -x')): a heading error does not average out, it
grows a sideways error with the distance run, and fixes tell it.

The water current is measured by each bottom-track sample once the thrust is known
(:meth:`thrust`, the hull's speed through the water from core.navigation.water_speed): velocity over
ground less velocity through the water, a Kalman update against the current's random walk
(``current_walk_ms``). Without lock the position goes on by the water model's velocity plus that
current (a turn turns the hull's part, not the current's), and the current's uncertainty flows
into the position's through P (P_pp += dt (P_pc + P_cp) + dt^2 P_cc).

Uncertainty (one standard deviation per horizontal axis, m: the mean of P's two position
variances), as the errors really behave:
- a DVL sample's error is held for as long as the sample is used (dt_k, ~0.2 s at 5 Hz), so
  each sample adds (fom dt_k)^2: a random walk, sigma ~ fom sqrt(T dt); and the position walks
  by ``position_walk_ms`` for what that stated noise leaves out (scale, alignment, timing);
- the heading bias (``heading_sigma_rad`` before anything is known of it, drifting by
  ``heading_walk_rads``) and the current, through P;
- while bottom lock is lost the velocity dead-reckoned on is wrong by a bias that grows the
  error linearly, kept beside P as lost_sd: ``water_sigma_ms`` (the hull model's error, seen
  once the hull has turned from the heading the current was learnt at) or, without the water
  model, ``lost_sigma_ms`` (the held velocity's) x the time without lock.
A fix (GPS at the surface, an acoustic position underwater) is a Kalman update of the whole state
with lost_sd folded into the position's variance: K = P H' S^-1, S = P_pp + sigma_fix^2 (current
and bias corrected where dead reckoning coupled them to the position), lost_sd = 0, the
correction K (z - x(t_fix)) taken against the position *when the fix was measured* (a short
history of the carried position: acoustic fixes come 1-2 s late) and fed in over ``spread_s``
at most ``spread_max_ms`` (1 m/s: 0.02 m a 50 Hz tick; a 0.5 m jump into the pilot is a thruster
slam). An innovation beyond ``fix_gate`` (Mahalanobis) sigma is refused and counted (multipath
outliers of 5-20 m), unless ``fix_gate_reset`` in a row agree with each other: then the estimate
had drifted and is reset.

One vehicle (floats). :meth:`nav` gives the NavState the pilot uses (heading: psi - b; the current
estimate in it). With bottom lock, position
and velocity are those *at the last DVL sample's time* (t_s = its measurement time; the pilot
carries them to the control instant, and its observers take each velocity once); heading and
yaw rate at the last AHRS sample's (att_t_s). Without lock for longer than ``lock_timeout_s``
(vel_ok False) dead reckoning goes on with the water model plus the current (u, v that velocity
over ground in the body frame) once the current is known; before that, or with no thrust told,
with the velocity averaged over ``hold_tau_s`` before the loss, or since the last turn if that is
shorter (one sample's noise held for a minute would be a metre; a turn changes the body-frame
velocity over ground). The position is the dead-reckoned one at the last AHRS sample; the
observers ignore u, v without lock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.core.geometry.angles import body_to_ne, heading_cs, ne_to_body, wrap_pi
from autopilot.core.model.hull import Hull
from autopilot.core.navigation.corrections import Corrections
from autopilot.core.navigation.depth_track import DEPTH_SIGMA_LIMIT_M, DepthTrack
from autopilot.core.navigation.held_velocity import HeldVelocity
from autopilot.core.navigation.water_speed import WaterSpeed
from autopilot.types import NavState


def _symmetric(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + P.T)


def _inv2(a: float, b: float, d: float) -> np.ndarray:
    """The inverse of the symmetric 2 x 2 [[a, b], [b, d]], in closed form (numpy's costs ~20 us a call)."""
    det = a * d - b * b
    return np.array([[d / det, -b / det], [-b / det, a / det]])


def _fix_gain(P: np.ndarray, r: float, shared: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P H', H P H' + R, its inverse) for a position fix of variance ``r`` an axis: H picks the
    position, and with ``shared`` the shared fix error beside it (z = p + f + v)."""
    PH = P[:, 0:2] + P[:, 5:7] if shared else P[:, 0:2].copy()
    S = PH[0:2] + PH[5:7] if shared else PH[0:2].copy()
    S[0, 0] += r
    S[1, 1] += r
    return PH, S, _inv2(S[0, 0], 0.5 * (S[0, 1] + S[1, 0]), S[1, 1])


def _schmidt(P: np.ndarray, K: np.ndarray, PH: np.ndarray, S: np.ndarray) -> np.ndarray:
    """The covariance after an update with gain ``K`` whose consider rows are zero:
    P - K (P H')' - P H' K' + K S K' (for the optimal K, the usual P - K H P)."""
    KPH = K @ PH.T
    return _symmetric(P - KPH - KPH.T + K @ S @ K.T)


def _mahalanobis2(inv: np.ndarray, x: float, y: float) -> float:
    """(x, y) inv (x, y)' for a symmetric 2 x 2 ``inv``."""
    return float(inv[0, 0] * x * x + 2.0 * inv[0, 1] * x * y + inv[1, 1] * y * y)


_DIAG = np.diag_indices(7)
_CONSIDER = slice(5, 7)  # the shared fix error: in P, never estimated (a Schmidt filter's consider states)
MAX_SPEED_MS = 10.0  # a DVL velocity beyond this is not this vehicle's (a corrupted report)
MAX_RATE_RADS = 20.0  # ... nor a yaw rate beyond this


@dataclass(frozen=True)
class EstimatorSettings:
    mount_yaw_rad: float = 0.0  # DVL x axis from the vehicle's x, positive to starboard
    max_fom_ms: float = 0.05  # DVL samples with a worse figure of merit are not used
    velocity_sigma_ms: float = 0.02  # when the DVL gives no fom
    heading_sigma_rad: float = math.radians(1.0)  # the AHRS's heading bias before fixes tell it (a state of the filter;
    # a magnetic heading's is commonly 1-2 deg)
    heading_walk_rads: float = 2e-5  # how fast that bias may drift: a random walk, rad per sqrt(s)
    lock_timeout_s: float = 1.0  # bottom lock lost this long: velocity not measured (vel_ok False)
    lost_sigma_ms: float = 0.1  # how wrong the held velocity may be while bottom lock is lost
    max_sample_s: float = 1.0  # a DVL sample is held at most this long in the random-walk term
    hold_tau_s: float = 20.0  # without lock, dead reckoning goes on with the velocity averaged over this ...
    hold_turn_rad: float = math.radians(10.0)  # ... or since the heading last changed by more than this
    trapezoid: bool = True  # the stretch between two DVL samples on their mean (False: on the first)
    fix_gate: float = 3.0  # a fix further than this many sigma (estimate and fix together) is refused ...
    fix_gate_reset: int = 5  # ... unless this many in a row are, and agree with each other: the estimate is wrong
    history_s: float = 5.0  # how long ago a fix may have been measured (its position then is looked up)
    spread_s: float = 2.0  # a fix's correction is fed in over about this long (0: at once) ...
    spread_max_ms: float = 1.0  # ... and never faster than this (m/s): no position step into the pilot,
    snap_sigma_m: float = 5.0  # unless the estimate was this uncertain: then it is taken at once (a first fix)
    current_sigma_ms: float = 0.5  # the water current's uncertainty before anything is known of it (each axis)
    position_walk_ms: float = 0.03  # what the DVL's stated noise leaves out (scale, alignment, timing): a random
    # walk of the position, m/s per sqrt(s); without it a filter fed 1 Hz fixes believes itself to 0.1 m
    current_walk_ms: float = 0.005  # how fast the current may change: a random walk, m/s per sqrt(s)
    shared_tau_s: float = 60.0  # the correlation time of an acoustic system's shared fix error (its topside GNSS's)
    water_sigma_ms: float = 0.03  # how wrong the hull model's speed through the water may be (a bias, m/s):
    # the current learnt with lock absorbs it at that heading; after a turn it shows, growing with the time lost


@dataclass(frozen=True)
class EstimatorHealth:
    position_sigma_m: float
    velocity_ok: bool  # bottom lock within lock_timeout_s
    attitude_age_s: float  # since the last AHRS sample's measurement
    velocity_age_s: float  # since the last accepted DVL sample's
    fom_ms: float  # the last accepted DVL sample's figure of merit
    fixes: int  # position fixes taken (GPS, acoustic)
    fixes_refused: int = 0  # ... refused by the innovation gate (or too late to place)
    fix_ratio: float = 0.0  # the last fix's innovation over its gate (<= 1 taken, 0 before any)
    current_n_ms: float = 0.0  # the water current's estimate, north and east (m/s)
    current_e_ms: float = 0.0
    current_sigma_ms: float = 0.0  # ... its standard deviation, each axis
    heading_bias_rad: float = 0.0  # the AHRS's heading bias the filter estimates (measured = true + bias) ...
    heading_bias_sigma_rad: float = 0.0  # ... and its standard deviation
    depth_m: float = math.nan  # the depth now (m, down; core.navigation.depth_track), NaN before any
    depth_sigma_m: float = math.nan


class DeadReckoning:
    def __init__(
        self,
        settings: EstimatorSettings = EstimatorSettings(),
        x_m: float = 0.0,
        y_m: float = 0.0,
        position_sigma_m: float = 0.0,
        hull: Hull | None = None,
    ):
        self.s = settings
        self.x, self.y = x_m, y_m
        self.cn = self.ce = 0.0  # the water current, north and east (m/s)
        self.b = 0.0  # the AHRS's heading bias (rad): measured = true + b
        self._shared_sigma = 0.0  # the acoustic fixes' shared error (m, each axis; 0 before any says so)
        self._F = np.eye(7)  # the step's transition matrix (kept: only its coupling terms change)
        # covariance of (north, east, current north, current east, heading bias, shared fix error
        # north, east): the position's random walk, the current and the bias, with what dead
        # reckoning on them couples, and the error acoustic fixes share (zero until one says so)
        self.P = np.diag(
            [
                position_sigma_m**2,
                position_sigma_m**2,
                settings.current_sigma_ms**2,
                settings.current_sigma_ms**2,
                settings.heading_sigma_rad**2,
                0.0,
                0.0,
            ]
        )
        self.water = WaterSpeed(hull) if hull is not None else None  # speed through the water (None: no model)
        self.lost_sd = 0.0  # the held or modelled velocity's error integrated since the last fix (m)
        self.on_water = False  # without lock: dead reckoning on the water model plus the current
        self.psi = self.r = 0.0
        self.u = self.v = 0.0
        self.held = HeldVelocity(settings.hold_tau_s, settings.hold_turn_rad)  # what is held without lock
        self._psi_vel = 0.0  # the heading when the last DVL sample was taken in (rad)
        self.t = None  # the instant the position refers to
        self.att_t = -math.inf
        self.vel_t = -math.inf  # last accepted DVL sample
        self.vel_x = self.vel_y = 0.0  # the position at vel_t
        self.sigma_v = settings.velocity_sigma_ms
        self.counters = {
            "ahrs": 0,
            "dvl": 0,
            "rejected": 0,
            "fixes": 0,
            "fixes_refused": 0,
            "fixes_late": 0,
            "current": 0,
        }
        self.corrections = Corrections(settings.history_s, settings.spread_s, settings.spread_max_ms)
        self.fix_ratio = 0.0
        self.fix_t = -math.inf  # when the last fix (taken or refused) was measured
        self.last_refusal = ""  # why the last fix refused was: how far off and by how much of its gate, or its age
        self.vel_ratio = 0.0  # the last current measurement's innovation over its gate
        self._refused: list[tuple[float, float]] = []  # the innovations of the fixes refused in a row
        self.vertical = DepthTrack()  # the third axis: pressure depth carried by the DVL's vz

    def depth(self, t: float, depth_m: float) -> None:
        """A depth from pressure (m, down) measured at ``t`` (s)."""
        self.vertical.pressure(t, depth_m)

    @property
    def heading(self) -> float:
        """The heading estimate (rad): the AHRS's less its estimated bias."""
        return wrap_pi(self.psi - self.b)

    # -- samples -----------------------------------------------------------------------------
    def ahrs(self, t: float, psi_rad: float, r_rads: float) -> None:
        if not (math.isfinite(t) and math.isfinite(psi_rad) and abs(r_rads) <= MAX_RATE_RADS):
            self.counters["rejected"] += 1
            return
        self._advance(t)
        self.psi, self.r, self.att_t = wrap_pi(psi_rad), r_rads, max(t, self.att_t)
        self.counters["ahrs"] += 1

    def thrust(self, t: float, tau_u_n: float, tau_r_nm: float) -> None:
        """The surge force (N) and yaw moment (N m) the thrusters give from ``t`` on (the water model's input)."""
        if self.water is not None:
            if self.t is not None:  # (the estimate's time starts with the first sensor sample)
                self._advance(t)
            self.water.thrust(t, tau_u_n, tau_r_nm)

    def dvl(self, t: float, vx: float, vy: float, fom_ms: float | None, valid: bool, vz: float = math.nan) -> bool:
        """A DVL velocity (``vz``: its vertical one, m/s down, NaN: not given); False when it was
        not used (no bottom lock, fom too large, not finite)."""
        fom = self.s.velocity_sigma_ms if fom_ms is None else fom_ms
        if (
            not valid
            or not (math.isfinite(t) and abs(vx) <= MAX_SPEED_MS and abs(vy) <= MAX_SPEED_MS and math.isfinite(fom))
            or fom > self.s.max_fom_ms
            or t <= self.vel_t
        ):
            self.counters["rejected"] += 1
            return False
        self._advance(t)
        held = min(t - self.vel_t, self.s.max_sample_s) if math.isfinite(self.vel_t) else 0.0
        P = self.P
        P[0, 0] += (self.sigma_v * held) ** 2  # the sample now replaced was wrong by ~its fom all along
        P[1, 1] += (self.sigma_v * held) ** 2
        u, v = body_to_ne(vx, vy, self.s.mount_yaw_rad)  # the DVL's axes turned onto the hull's
        # a late sample (the AHRS already carried the position past t): the position at t, and the
        # stretch since t redone with the new velocity
        late = self.t - t
        psi = self.heading
        cs = heading_cs(psi)
        n_old, e_old = body_to_ne(self.u, self.v, psi, cs)
        self.vel_x = self.x - n_old * late
        self.vel_y = self.y - e_old * late
        if self.s.trapezoid and 0.0 < held < self.s.max_sample_s and self.velocity_ok(t):
            # the stretch from the last sample to this one was carried on the last velocity alone:
            # take it on the mean of the two (trapezoidal), as the velocity changed along it
            # (a turn in a current turns the body-frame velocity over ground); heading: its middle
            mid = self._psi_vel + 0.5 * wrap_pi(psi - self._psi_vel)
            dn, de = body_to_ne(0.5 * (u - self.u) * held, 0.5 * (v - self.v) * held, mid)
            self.vel_x += dn
            self.vel_y += de
        n_new, e_new = body_to_ne(u, v, psi, cs)
        self.x = self.vel_x + n_new * late
        self.y = self.vel_y + e_new * late
        self._psi_vel = psi
        self.held.take(u, v, self.psi, t - self.vel_t)
        self.u, self.v = u, v
        self.vel_t, self.sigma_v = t, max(fom, 1e-6)
        self.vertical.vertical_velocity(t, vz, fom)
        self.counters["dvl"] += 1
        self._measure_current(t, u, v, cs, max(fom, 1e-6))
        return True

    def _measure_current(self, t: float, u: float, v: float, cs, fom: float) -> None:
        """Velocity over ground (bottom track) less the hull's through the water: the current.

        A Kalman update of the current with noise fom^2 + water_sigma_ms^2; what dead reckoning
        on a wrong current had done to the position (their covariance) is corrected with it."""
        w = self.water
        if w is None or not w.driven(t):
            return
        u_r, v_r = w.at(t)
        zn, ze = body_to_ne(u - u_r, v - v_r, self.heading, cs)
        r = fom**2 + self.s.water_sigma_ms**2
        P = self.P
        # z = R(psi - b) dv: the current, and a wrong bias turns it (dz/db = (ze, -zn))
        PH = P[:, 2:4] + np.outer(P[:, 4], (-ze, zn))  # P H', H = [[0 0 1 0 -ze], [0 0 0 1 zn]]
        S = PH[2:4] + np.outer((-ze, zn), PH[4])  # H P H'
        S[0, 0] += r
        S[1, 1] += r
        inv = _inv2(S[0, 0], 0.5 * (S[0, 1] + S[1, 0]), S[1, 1])
        K = PH @ inv
        K[_CONSIDER] = 0.0
        yn, ye = zn - self.cn, ze - self.ce
        if self.s.fix_gate > 0:
            self.vel_ratio = math.sqrt(max(_mahalanobis2(inv, yn, ye), 0.0)) / self.s.fix_gate
        self._update(K @ (yn, ye))
        self.P = _schmidt(P, K, PH, S)
        self.counters["current"] += 1

    def fix(self, t: float, north_m: float, east_m: float, sigma_m: float, shared_sigma_m: float = 0.0) -> bool:
        """A position fix measured at ``t`` (m from the origin) with its standard deviation (m);
        False when it was refused.

        It is compared with the position *at t* (looked up in the history: an acoustic fix comes
        1-2 s late); the innovation, beyond ``fix_gate`` sigma of estimate and fix together, is
        refused (a multipath outlier) unless ``fix_gate_reset`` refused in a row agree with each
        other (then the estimate had drifted, and is reset to them). The correction is the same
        at t and now (dead reckoning carries positions by velocity alone) and is fed in over
        ``spread_s`` (at once when the estimate was more than ``snap_sigma_m`` uncertain).

        ``shared_sigma_m`` > 0: the fix's error has a part every fix of its system shares (an
        Underwater GPS's topside GNSS, wandering over ``shared_tau_s``); ``sigma_m`` is its own
        part alone. The shared part is carried in the covariance and never estimated (a Schmidt
        filter's consider state): so many fixes are not taken to average it out, and it cannot
        soak up the drift of a heading bias."""
        if not (
            math.isfinite(t)
            and math.isfinite(north_m)
            and math.isfinite(east_m)
            and math.isfinite(sigma_m)
            and sigma_m > 0
        ):
            return False
        at = self.position_at(t)
        if at is None:
            self.counters["fixes_late"] += 1
            first = self.corrections.oldest_t()
            self.last_refusal = (
                f"measured {self.t - t:.1f} s ago, before the {self.t - first:.1f} s of estimate kept"
                if self.t is not None and math.isfinite(first)
                else "measured before the estimate began"
            )
            return False
        s = self.s
        shared = shared_sigma_m > 0.0 and math.isfinite(shared_sigma_m)
        if shared:
            if self._shared_sigma == 0.0:  # the first: the shared error's prior
                self.P[5, 5] = self.P[6, 6] = shared_sigma_m**2
            self._shared_sigma = shared_sigma_m
        dn, de = north_m - at[0], east_m - at[1]
        prior = self.variance()
        P = self.P.copy()  # the position's covariance with the terms kept beside it folded in
        extra = prior - 0.5 * (P[0, 0] + P[1, 1])
        P[0, 0] += extra
        P[1, 1] += extra
        r = sigma_m**2
        PH, S, inv = _fix_gain(P, r, shared)
        d2 = _mahalanobis2(inv, dn, de)  # squared Mahalanobis distance (chi-square, 2 dof)
        ratio = math.sqrt(d2) / s.fix_gate if s.fix_gate > 0 else 0.0
        self.fix_ratio, self.fix_t = ratio, max(t, self.fix_t)
        if ratio > 1.0:
            self.last_refusal = f"{math.hypot(dn, de):.1f} m off, {ratio:.1f}x gate"
            self._refused.append((dn, de))
            if len(self._refused) < s.fix_gate_reset or not self._agree(sigma_m):
                self.counters["fixes_refused"] += 1
                return False
            grow = max(0.0, dn * dn + de * de - prior)  # they agree: the estimate was wrong, take them
            P[0, 0] += grow
            P[1, 1] += grow
            PH, S, inv = _fix_gain(P, r, shared)
        self._refused.clear()
        K = PH @ inv
        K[_CONSIDER] = 0.0
        self._update(K @ (dn, de))
        if s.spread_s <= 0.0 or prior > s.snap_sigma_m**2:  # (a reset after refusals is fed in, capped)
            self._feed(math.inf)
        self.P = _schmidt(P, K, PH, S)  # H = [I 0 0 0 0] (+ [0 0 0 I] with the shared error)
        self.lost_sd = 0.0
        self.counters["fixes"] += 1
        return True

    def _update(self, dx: np.ndarray) -> None:
        """A Kalman correction of the state: the position fed in, the current and bias at once."""
        dn, de, dcn, dce, db = (float(v) for v in dx[:5])  # (floats: one vehicle's nav state is never numpy's)
        self.cn += dcn
        self.ce += dce
        self.b = wrap_pi(self.b + db)
        self.corrections.add(dn, de)  # fed in over spread_s (no step into the pilot)

    def _agree(self, sigma_m: float) -> bool:
        """The last fix_gate_reset refused innovations lie within a few fix sigmas of each other."""
        last = self._refused[-self.s.fix_gate_reset :]
        mn = sum(d[0] for d in last) / len(last)
        me = sum(d[1] for d in last) / len(last)
        return all(math.hypot(d[0] - mn, d[1] - me) <= 3.0 * sigma_m for d in last)

    def position_at(self, t: float) -> tuple[float, float] | None:
        """The estimate at ``t``, with every correction taken so far (fed in or not); None: before
        the history kept."""
        c = self.corrections
        if self.t is None or t >= self.t:
            return (self.x + c.pending_n, self.y + c.pending_e)
        return c.position_at(t)

    def _feed(self, dt: float) -> None:
        """Feed the pending correction in (Corrections.feed): the position and the one at vel_t move."""
        c = self.corrections
        if c.pending_n == 0.0 and c.pending_e == 0.0:
            return
        cn, ce = c.feed(dt)
        self.x += cn
        self.y += ce
        self.vel_x += cn
        self.vel_y += ce

    # -- the state ---------------------------------------------------------------------------
    def _advance(self, t: float) -> None:
        """Carry the position to t with the last velocity and heading (no step back in time)."""
        if self.t is None:
            self.t = t
            return
        dt = t - self.t
        if dt <= 0.0:
            return
        s, w = self.s, self.water
        psi = self.heading
        cs = heading_cs(psi)
        if w is not None:
            w.advance(t, self.r, self.cn * cs[0] + self.ce * cs[1])
        self.on_water = False
        if self.velocity_ok(t):
            n, e = body_to_ne(self.u, self.v, psi, cs)
            hn, he = n, e  # the part a heading error turns
        elif w is not None and w.driven(t) and self.current_known():
            # over ground = through the water (the hull model) + the current learnt with lock
            self.on_water = True
            hn, he = body_to_ne(w.u_r, w.v_r, psi, cs)
            n, e = hn + self.cn, he + self.ce
            self.lost_sd += s.water_sigma_ms * dt
        else:
            n, e = body_to_ne(self.held.u, self.held.v, psi, cs)  # one sample's noise held for minutes is metres
            hn, he = n, e
            self.lost_sd += s.lost_sigma_ms * dt
        self._propagate(dt, hn, he)
        self.x += n * dt
        self.y += e * dt
        self.t = t
        self._feed(dt)
        self.corrections.remember(t, self.x, self.y)

    def _propagate(self, dt: float, hn: float, he: float) -> None:
        """P = F P F' + Q over dt: the position moves with the current (on the water model) and is
        turned by a heading bias ((hn, he): the velocity the heading rotated; d(vn, ve)/db = (he, -hn))."""
        F = self._F
        c = dt if self.on_water else 0.0
        F[0, 2] = F[1, 3] = c
        F[0, 4], F[1, 4] = he * dt, -hn * dt
        s = self.s
        a = math.exp(-dt / s.shared_tau_s) if s.shared_tau_s > 0 else 0.0  # the shared error: Gauss-Markov
        F[5, 5] = F[6, 6] = a
        P = F @ self.P @ F.T
        shared_q = self._shared_sigma**2 * (1.0 - a * a)
        P[_DIAG] += (
            s.position_walk_ms**2 * dt,
            s.position_walk_ms**2 * dt,
            s.current_walk_ms**2 * dt,
            s.current_walk_ms**2 * dt,
            s.heading_walk_rads**2 * dt,
            shared_q,
            shared_q,
        )
        self.P = P

    def variance(self) -> float:
        """Position variance, each axis (m^2): the covariance's (the heading bias's and the current's
        errors carried in) and the held or modelled velocity's bias while lock is lost (with the time)."""
        P = self.P
        return 0.5 * (P[0, 0] + P[1, 1]) + self.lost_sd**2

    def position_sigma(self) -> float:
        """The uncertainty of the position the pilot is given (m, each axis): the filter's, and the
        part of the fixes' corrections not fed in yet (the pilot's position is off by that much)."""
        c = self.corrections
        return math.sqrt(self.variance() + 0.5 * (c.pending_n**2 + c.pending_e**2))

    def current_sigma(self) -> float:
        """The current's standard deviation, each axis (m/s)."""
        return math.sqrt(0.5 * (self.P[2, 2] + self.P[3, 3]))

    def current_known(self) -> bool:
        """The current has been learnt (its sigma below half the prior's): dead reckoning may use it."""
        return self.current_sigma() < 0.5 * self.s.current_sigma_ms

    def velocity_ok(self, now: float) -> bool:
        return now - self.vel_t <= self.s.lock_timeout_s

    def nav(self, now: float) -> NavState:
        """The state for the control instant ``now`` (times: the samples' own; see the module)."""
        if self.t is not None and now > self.t and not self.velocity_ok(now):
            self._advance(now)  # without lock nothing else moves the position on
        if self.velocity_ok(now):
            return NavState(
                self.vel_t,
                self.vel_x,
                self.vel_y,
                self.heading,
                self.u,
                self.v,
                self.r,
                self.cn,
                self.ce,
                att_t_s=self.att_t,
            )
        t = self.t if self.t is not None else now
        u, v = self.held.u, self.held.v
        if self.on_water:  # the water model's velocity plus the current, in the body frame
            cn, ce = ne_to_body(self.cn, self.ce, self.heading)
            u, v = self.water.u_r + cn, self.water.v_r + ce
        return NavState(
            t, self.x, self.y, self.heading, u, v, self.r, self.cn, self.ce, att_t_s=self.att_t, vel_ok=False
        )

    def health(self, now: float) -> EstimatorHealth:
        c = self.counters
        return EstimatorHealth(
            self.position_sigma(),
            self.velocity_ok(now),
            now - self.att_t,
            now - self.vel_t,
            self.sigma_v,
            c["fixes"],
            c["fixes_refused"] + c["fixes_late"],
            self.fix_ratio,
            self.cn,
            self.ce,
            self.current_sigma(),
            self.b,
            math.sqrt(self.P[4, 4]),
            *self.vertical.at(now),
        )


@dataclass(frozen=True)
class EstimatorStatus:
    """What the ground station is told about the onboard estimator (EKF_STATUS_REPORT, SYS_STATUS).

    Ratios as ArduPilot's EKF reports its test ratios: 0 good, 1 at the limit."""

    attitude_ok: bool  # the AHRS heard within FS_NAV_TOUT
    velocity_ok: bool  # bottom lock: velocity over ground measured
    position_ok: bool  # the position's uncertainty within FS_POS_SIGMA (and the AHRS heard)
    attitude_ratio: float  # attitude age / FS_NAV_TOUT
    velocity_ratio: float  # the current measurement's innovation / its gate (or the DVL's fom / max_fom_ms)
    position_ratio: float  # the last fix's innovation / its gate (or position sigma / FS_POS_SIGMA, 20 m with no limit)
    position_sigma_m: float
    gps: bool | None = None  # a GPS fix in the last GPS_FRESH_S (None: no GPS configured)
    fixes: int = 0  # position fixes taken (GPS, acoustic) ...
    fixes_refused: int = 0  # ... and refused (the innovation gate, or too late to place)
    current_n_ms: float = 0.0  # the water current's estimate (m/s, north, east) ...
    current_e_ms: float = 0.0
    current_sigma_ms: float = math.nan  # ... and its standard deviation, each axis
    heading_bias_rad: float = 0.0  # the AHRS's heading bias as estimated ...
    heading_bias_sigma_rad: float = math.nan  # ... and its standard deviation
    acoustic: AcousticReport | None = None  # the last acoustic fix (None: none yet, or none configured)
    depth_m: float = math.nan  # the depth now (m, down; NaN: no pressure depth yet) ...
    depth_sigma_m: float = math.nan  # ... and its standard deviation

    @property
    def depth_ok(self) -> bool:
        """The depth known within DEPTH_SIGMA_LIMIT_M (EKF_STATUS_REPORT's vertical position flag)."""
        return self.depth_sigma_m <= DEPTH_SIGMA_LIMIT_M  # False for NaN

    @property
    def depth_ratio(self) -> float:
        """The depth's sigma over DEPTH_SIGMA_LIMIT_M (1 at the limit; 0 with no depth sensor)."""
        return min(self.depth_sigma_m / DEPTH_SIGMA_LIMIT_M, 99.0) if math.isfinite(self.depth_sigma_m) else 0.0


@dataclass(frozen=True)
class AcousticReport:
    """An acoustic position fix as it came (GPS2_RAW): where, how good, when, and the estimator's verdict."""

    t_s: float  # measured (the autopilot's clock)
    north_m: float
    east_m: float
    sigma_m: float
    taken: bool  # False: refused by the innovation gate (or too late to place)


class RefusalNotice:
    """When to tell the ground station that fixes were refused: at the first, then at most every
    ``every_s`` with how many since (a multipath patch refuses one a second for minutes)."""

    def __init__(self, every_s: float = 10.0):
        self.every_s = every_s
        self.told = 0
        self.told_t = -math.inf

    def news(self, now: float, est: DeadReckoning) -> str | None:
        """The STATUSTEXT detail to send now, None: nothing new or told too recently."""
        n = est.counters["fixes_refused"] + est.counters["fixes_late"]
        if n <= self.told or now - self.told_t < self.every_s:
            return None
        new, self.told, self.told_t = n - self.told, n, now
        return f"{new} ({n} in all), {est.last_refusal}"


GPS_FRESH_S = 5.0
FIX_FRESH_S = 10.0  # a fix this recent gives EKF_STATUS_REPORT's position ratio its innovation


def estimator_status(
    est: DeadReckoning,
    now: float,
    attitude_timeout_s: float,
    max_sigma_m: float,
    gps_last_s: float | None = None,
    acoustic: AcousticReport | None = None,
) -> EstimatorStatus:
    """The ratios from the filter's own innovations where it has them, as ArduPilot's EKF reports:
    velocity, the last current measurement's (bottom track against the water model; the DVL's
    figure of merit over its gate without the model); position, the last fix's while fixes come
    (FIX_FRESH_S), else the position sigma over FS_POS_SIGMA."""
    h = est.health(now)
    att_ok = h.attitude_age_s <= attitude_timeout_s
    limit = max_sigma_m if max_sigma_m > 0 else 20.0
    measured = est.water is not None and est.water.driven(now) and h.velocity_ok and est.counters["current"] > 0
    vel_ratio = est.vel_ratio if measured else h.fom_ms / est.s.max_fom_ms
    pos_ratio = est.fix_ratio if now - est.fix_t <= FIX_FRESH_S else h.position_sigma_m / limit
    return EstimatorStatus(
        att_ok,
        h.velocity_ok,
        att_ok and (max_sigma_m <= 0 or h.position_sigma_m <= max_sigma_m),
        min(h.attitude_age_s / attitude_timeout_s, 99.0),
        vel_ratio,
        pos_ratio,
        h.position_sigma_m,
        None if gps_last_s is None else now - gps_last_s <= GPS_FRESH_S,
        h.fixes,
        h.fixes_refused,
        h.current_n_ms,
        h.current_e_ms,
        h.current_sigma_ms,
        h.heading_bias_rad,
        h.heading_bias_sigma_rad,
        acoustic,
        h.depth_m,
        h.depth_sigma_m,
    )
