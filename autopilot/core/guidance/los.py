"""Line-of-sight guidance along a polyline of waypoints (paper eq. 3-5) and two stronger laws.

Geometry per leg p_{k-1} -> p_k (x north, y east, m):

    beta_i  = atan2(y_k - y_{k-1}, x_k - x_{k-1})        path direction (rad, from north)
    delta   = beta_i - atan2(y_k - y_t, x_k - x_t)        (wrapped)
    d       = |p_k - p_t|                                 distance to the leg's end (m)
    eps     = d sin(delta)                                cross-track error, > 0 right of path
    alpha   = asin(eps/Delta) if |eps| <= Delta else pi/2 sign(eps)
    psi_d   = beta_i - alpha - beta                       beta = atan2(v, u), the sideslip

The leg switches to p_k -> p_{k+1} when d < R_accept (a waypoint's own radius if it has one),
or -- unless WP_PASS = 0 -- once the vehicle is past the line through p_k perpendicular to the
leg, as ArduPilot (location_passed_point) and PX4 do: a waypoint missed by more than R_accept
must not send the vehicle along the extended leg for ever. After the last waypoint the mission
is complete. The first leg starts where the vehicle was
when the mission started (as ArduPilot and PX4 do), so the paper's path has 7 legs.

Sideslip beta is computed from velocity *over ground* in body axes (the crab angle a DVL with
bottom lock gives): with water-relative u, v the current's cross-track error would remain
(docs/method.md). It is undefined at rest, so it fades in linearly with surge speed between
LOS_SS_U0 and LOS_SS_U1 (0 below, full above).

With LOS_SS_SRC = 1 (not the paper's) the current's share of the crab is taken from the current
triangle rather than left in the measurement. Measured over ground, a heading change turns the
current's body components at once, so atan2(v, u) and psi_d follow the heading by c_along /
U_og, a positive feedback the heading loop must overcome (0.5 on a leg run with a current half
the speed over ground). So beta = LP(atan2(v, u) - crab_psi) + crab_chi: crab_psi, the crab the
triangle gives at the present heading, is taken out before the LOS_SS_TAU low-pass, and
crab_chi, the one it gives on the desired course chi_d = beta_path - alpha, is added after it.
Both are drawn with the estimated current and the hull's water velocity (its sideslip
atan2(v_w, u_w) and speed U_w, over-ground velocity less the current in body axes) low-passed
over LOS_SS_WTAU, so a sway transient stays in the measured part as in the paper's law. In
steady state crab_psi is the measured crab (an error of the current estimate lands in the water
sideslip), beta = crab_chi, and the course made good is chi_d as with the measured crab.

Laws (LOS_LAW):
- ``los``: the paper's eq. 3-5.
- ``ilos``: integral LOS (Borhaug, Pavlov, Pettersen, CDC 2008):
  psi_d = beta_i - atan((eps + sigma y_int)/Delta), dy_int/dt = Delta eps / ((eps + sigma y_int)^2 + Delta^2);
  the integral takes the place of the measured sideslip.
- ``alos``: adaptive LOS (Fossen, Pettersen, Galeazzi, IEEE TCST 2015):
  psi_d = beta_i - beta_hat - atan(eps/Delta), dbeta_hat/dt = gamma Delta eps / sqrt(Delta^2 + eps^2);
  the crab angle is estimated, no sway velocity needed.
The ILOS integral and ALOS estimate restart at each leg switch (they belong to one leg's
direction relative to the current).

Corners (core.guidance.path, WP_FILLET = 1): a leg is followed from the exit of the corner arc at its
start to the entry of the arc at its end, and on an arc the same laws steer along the circle:
eps = sigma (R - |p - c|) (> 0 right of the arc), the path direction its tangent
atan2(y - y_c, x - x_c) + sigma pi/2. A filleted waypoint is reached when the vehicle passes
the line through it across the arc's middle (the arc passes within R_accept of it by
construction), so psi_d is continuous through the switch: both legs steer along the same arc.
The speed brakes at WP_ACCEL to the corner's speed before an arc or a pivot and leaves it at
the same rate; at a pivot the vehicle turns on the spot, its heading reference moving at
WP_PIVOT_RATE, until it heads within PIVOT_DONE_RAD of the next leg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from autopilot.config import ConfigError, Params
from autopilot.core.geometry.angles import wrap_pi
from autopilot.core.guidance.path import FILLET, NONE, PIVOT, Corners, corners_for, leg_piece, planned_path
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import (
    Value,
    asin,
    atan2,
    clip,
    cos,
    exp,
    maximum,
    minimum,
    sign,
    sin,
    sqrt,
    where,
)

HALF_PI = 0.5 * math.pi
PIVOT_DONE_RAD = math.radians(10.0)  # a pivot ends within this of the next leg (ArduPilot's AR_PivotTurn)
PIVOT_APPROACH_MS = 0.1  # the speed a leg brakes to at a pivot's waypoint (m/s): it stops there, pivoting


@dataclass(slots=True)
class GuidanceInfo:
    psi_d: Value = 0.0  # desired heading (rad)
    speed_d: Value = 0.0  # desired surge speed (m/s)
    xtrack_m: Value = 0.0  # eps: cross-track error from the path flown (leg or corner arc), > 0 right of it (m)
    xtrack_leg_m: Value = 0.0  # cross-track error from the leg's straight line (the polyline; m)
    beta_path: Value = 0.0  # direction of the path flown here: the leg's, or the arc's tangent (rad)
    dist_m: Value = 0.0  # d: distance to the active waypoint (m)
    beta_i: Value = 0.0  # leg direction (rad)
    alpha: Value = 0.0  # LOS angle (rad)
    beta: Value = 0.0  # sideslip used (measured, integral-equivalent or estimated; rad)
    wp_index: Value = 0  # index of the active waypoint (0 = first waypoint)
    complete: Value = False
    switched: Value = False  # a waypoint was reached this step
    pivoting: Value = False  # turning on the spot at a pivot waypoint
    on_arc: Value = False  # on a corner's arc (not the leg's straight line)


def _uniform(flag, mixed: str | None = None):
    """A flag of a parameter as one bool if it is the same in every lane, else the lanes' array
    (``mixed`` given: a ConfigError with that text instead)."""
    if type(flag) is not np.ndarray:
        return bool(flag)
    if flag.all() or not flag.any():
        return bool(flag.all())
    if mixed is not None:
        raise ConfigError(mixed)
    return flag


def los_angle(eps: Value, delta: float) -> Value:
    """Paper eq. 4: asin(eps/Delta) inside the lookahead circle, +/- pi/2 outside."""
    if type(eps) is float:  # one vehicle: the branch taken, the other not computed
        if abs(eps) <= delta:
            q = eps / delta
            return math.asin(-1.0 if q < -1.0 else 1.0 if q > 1.0 else q)
        return HALF_PI * ((eps > 0.0) - (eps < 0.0) + 0.0)
    return where(abs(eps) <= delta, asin(clip(eps / delta, -1.0, 1.0)), HALF_PI * sign(eps))


def fade_in(u: Value, fade_start: float, fade_full: float) -> Value:
    """The sideslip compensation's weight at surge speed u (m/s): 0 below fade_start, 1 above
    fade_full, linear between (the crab angle is undefined at rest)."""
    span = fade_full - fade_start
    return clip((u - fade_start) / span, 0.0, 1.0) if span > 0.0 else where(u >= fade_full, 1.0, 0.0)


def sideslip(u: Value, v: Value, fade_start: float, fade_full: float) -> Value:
    """Over-ground crab angle atan2(v, u), faded in with surge speed (rad)."""
    if type(u) is float and type(v) is float and fade_full > fade_start:  # one vehicle, without calls
        w = (u - fade_start) / (fade_full - fade_start)
        return (0.0 if w < 0.0 else 1.0 if w > 1.0 else w) * math.atan2(v, u if u > 0.0 else 1.0)
    return fade_in(u, fade_start, fade_full) * atan2(v, where(u > 0.0, u, 1.0))


def water_sideslip(u: Value, v: Value, psi: Value, cur_n: Value, cur_e: Value) -> tuple[Value, Value]:
    """The sideslip through the water (rad) and the water speed (m/s): the angle and length of
    the water-relative body velocity, (u, v) over ground less the current (cur_n, cur_e; m/s,
    NED) turned into body axes at the heading psi (rad)."""
    c, s = cos(psi), sin(psi)
    u_w = u - (c * cur_n + s * cur_e)
    v_w = v - (c * cur_e - s * cur_n)
    return atan2(v_w, where(u_w > 0.0, u_w, 1.0)), sqrt(u_w * u_w + v_w * v_w)


def current_crab(cur_n: Value, cur_e: Value, chi_d: Value, speed_w: Value) -> Value:
    """The crab angle (rad) a current (m/s, NED) needs for the course chi_d (rad) at the water
    speed speed_w (m/s): asin(c_perp / U_w), c_perp its component across chi_d (> 0 from port:
    the bow turns to port, into it). Capped at asin(0.95) where the current is too strong."""
    across = cos(chi_d) * cur_e - sin(chi_d) * cur_n
    return asin(clip(across / maximum(speed_w, 1e-3), -0.95, 0.95))


class WaypointGuidance:
    """Follows the legs of a waypoint list; one instance steers one vehicle or N together.

    ``start(start_x, start_y, wps_x, wps_y, radius, speed)`` engages a mission. Per-waypoint
    ``radius``/``speed`` arrays may hold NaN for "use the parameter". Shapes: waypoint arrays
    (M,); start floats for one vehicle or (N,) arrays for N vehicles.

    ``step`` returns ``self.info``, one record updated in place each step (no allocation on the
    hot path): copy the values you keep.
    """

    def __init__(self, params: Params, lanes: LaneBackend = REFERENCE):
        self._backend = lanes  # how a batch's lanes run (self._lanes: their indices)
        self._px = self._py = self._rad = self._spd = None
        self.set_params(params)
        self.info = GuidanceInfo()
        self.k: Value = 0
        self.complete: Value = True
        self.y_int: Value = 0.0
        self.beta_hat: Value = 0.0
        self.beta_f: Value = 0.0  # low-passed measured sideslip (rad)
        self.beta_f1: Value = 0.0  # first stage of the second-order low-pass (rad)
        self.speed_wf: Value = math.nan  # low-passed water speed (LOS_SS_SRC = 1; m/s; NaN: none yet)
        self.beta_wf: Value = 0.0  # low-passed water sideslip (LOS_SS_SRC = 1; rad)
        self.cur_nf: Value = 0.0  # ... and current estimate (m/s, NED)
        self.cur_ef: Value = 0.0
        self._lanes = None
        self._ends_of = None  # (k, xk, yk, x0, y0, beta_i) of the active leg(s)
        self._constants: tuple | None = None  # (the params, the compiled tick's constants: _tick_constants)
        self.corners: Corners | None = None  # the corner paths (None: none, the polyline's legs)
        self._c: Corners | None = None  # the same, as the step reads them
        self.pivoting: Value = False
        self.pivot_psi: Value = 0.0  # the pivot's heading reference (rad)

    def set_params(self, params: Params) -> None:
        self._params = params
        self.law = params.choice("LOS_LAW")
        self.delta = params["LOS_DELTA"]
        self.radius = params["WP_RADIUS"]
        self.cruise = params["WP_SPEED"]
        self.switch_passed = params["WP_PASS"] >= 0.5
        self.ss_u0, self.ss_u1 = params["LOS_SS_U0"], params["LOS_SS_U1"]
        self.ss_tau = params["LOS_SS_TAU"]
        # (either may differ lane by lane: autopilot.config.LaneParams; the filter on or off in all)
        self.ss_filtered = _uniform(self.ss_tau > 0.0, "LOS_SS_TAU: 0 (no filter) in some lanes, not in all")
        self.ss_order = int(params["LOS_SS_ORDER"])
        self.ss_triangle = _uniform(params["LOS_SS_SRC"] >= 0.5)  # True, False, or which lanes
        self.ss_water_tau = params["LOS_SS_WTAU"]
        self.sigma = params["ILOS_SIGMA"]
        self.gamma = params["ALOS_GAMMA"]
        self.beta_max = math.radians(params["ALOS_BMAX"])
        self.accel = params["WP_ACCEL"]
        self.pivot_rate = math.radians(params["WP_PIVOT_RATE"])
        if self._px is not None:
            self._build_corners()

    @property
    def n_waypoints(self) -> int:
        return 0 if self._px is None else self._px.shape[-1] - 1

    def start(self, start_x: Value, start_y: Value, wps_x, wps_y, radius=None, speed=None) -> None:
        wps_x = np.asarray(wps_x, float)
        wps_y = np.asarray(wps_y, float)
        m = wps_x.shape[0]
        if m == 0:
            raise ValueError("a mission needs at least one waypoint")
        nan = np.full(m, np.nan)
        rad = np.asarray(radius if radius is not None else nan, float)
        spd = np.asarray(speed if speed is not None else nan, float)
        if type(start_x) is float:
            self._lanes = None
            self._px = np.concatenate(([start_x], wps_x))  # point j: j = 0 the start, j >= 1 waypoints
            self._py = np.concatenate(([start_y], wps_y))
            self.k = 1
            self.complete = False
            zero = 0.0
        else:
            n = np.shape(start_x)[0]
            self._lanes = np.arange(n)
            self._px = np.concatenate((np.asarray(start_x, float)[:, None], np.broadcast_to(wps_x, (n, m))), axis=1)
            self._py = np.concatenate((np.asarray(start_y, float)[:, None], np.broadcast_to(wps_y, (n, m))), axis=1)
            self.k = np.ones(n, dtype=np.int64)
            self.complete = np.zeros(n, dtype=bool)
            zero = np.zeros(n)
        self._ends_of = None
        self._rad = np.concatenate(([np.nan], rad))
        self._spd = np.concatenate(([np.nan], spd))
        self.y_int = zero
        self.beta_hat = zero
        self.beta_f = zero
        self.beta_f1 = zero
        self.speed_wf = zero + math.nan
        self.beta_wf = self.cur_nf = self.cur_ef = zero
        self.pivoting = False if self._lanes is None else np.zeros(n, dtype=bool)
        self.pivot_psi = zero
        self._build_corners()

    def _build_corners(self) -> None:
        """The corner paths of the legs being followed (core.guidance.path), from this moment's parameters."""
        c = corners_for(self._px, self._py, self._rad, self._spd, self._params)
        self.corners = c if c.any else None
        # one vehicle reads its tables as Python lists: a float from a list costs a fraction of
        # a numpy scalar's, and a step reads ~20 of them
        self._c = (
            None
            if self.corners is None
            else c
            if self._lanes is not None
            else Corners(**{f.name: getattr(c, f.name).tolist() for f in fields(Corners)})
        )

    def planned_path(self, spacing_m: float = 0.25) -> np.ndarray:
        """The path meant to be flown (one vehicle): (K, 2) points north, east (m), from the start
        along the legs and corner arcs (core.guidance.path.planned_path)."""
        if self.corners is None:
            return np.stack([self._px, self._py], axis=1)
        return planned_path(self._px, self._py, self.corners, spacing_m)

    def set_speeds(self, speed) -> None:
        """New per-waypoint speeds (m/s, NaN: WP_SPEED) for the legs being followed (a delayed
        DO_CHANGE_SPEED)."""
        self._spd = np.concatenate(([np.nan], np.asarray(speed, float)))
        self._build_corners()

    def leg_start(self) -> tuple[float, float]:
        """Where the active leg begins (m north, east; one vehicle): the waypoint before, or
        the start point on the first leg."""
        k = int(self.k)
        return float(self._px[k - 1]), float(self._py[k - 1])

    def _at(self, table: np.ndarray, j):
        if self._lanes is None:
            return float(table[j])
        return table[self._lanes, j]

    def _ends(self, k) -> tuple:
        """The active leg's end and start points and its direction (xk, yk, x0, y0 in m, beta_i in
        rad), formed again only when k changes (lanes: when it is a new array; it is replaced,
        never changed in place, when a waypoint is reached)."""
        held = self._ends_of
        if held is None or (held[0] != k if self._lanes is None else held[0] is not k):
            xk, yk, x0, y0 = (
                self._at(self._px, k),
                self._at(self._py, k),
                self._at(self._px, k - 1),
                self._at(self._py, k - 1),
            )
            self._ends_of = held = (k, xk, yk, x0, y0, atan2(yk - y0, xk - x0))
        return held[1:]

    @staticmethod
    def _leg(table: np.ndarray, k):
        """A per-waypoint value (shared by all lanes) of the active waypoint."""
        return float(table[k]) if type(k) is int else table[k]

    def step(
        self,
        x: Value,
        y: Value,
        u: Value,
        v: Value,
        h: float,
        ss_tau: Value | None = None,
        learn_crab: Value = False,
        psi: Value = 0.0,
        cur_n: Value = 0.0,
        cur_e: Value = 0.0,
    ) -> GuidanceInfo:
        """Guidance for the vehicle at (x, y) with over-ground body velocity (u, v); ``ss_tau``
        (s) replaces LOS_SS_TAU for this step (the pilot schedules it with the nav rate).
        ``learn_crab`` (LOS only; per lane): the velocity is not measured (bottom lock lost), so
        the sideslip is learned from the cross-track error as ALOS does, starting from the last
        measured one; when velocity returns the filter starts from the learned crab (no jump).
        ``psi`` (rad): the heading, where a pivot turn starts from and (LOS_SS_SRC = 1) what turns
        the current into body axes; ``cur_n``, ``cur_e`` (m/s, NED): the current's estimate, which
        LOS_SS_SRC = 1 compensates on the desired course."""
        if self._px is None:
            raise RuntimeError("no mission started")
        if (
            self._backend.guidance_tick is not None
            and learn_crab is False
            and type(x) is float
            and self._usual()
            and type(y) is float
            and type(u) is float
            and type(v) is float
        ):
            i = self._tick(x, y, u, v, h, ss_tau)
            if i is not None:
                return i
        k = self.k
        xk, yk, x0, y0, beta_i = self._ends(k)
        corners = self._c
        compiled = (
            self._lanes is not None
            and self._backend.leg_check is not None
            and corners is None
            and self.ss_triangle is False
        )
        d, reached = self._reached(x, y, k, xk, yk, x0, y0, compiled)
        if reached is True or (reached is not False and reached.any()):
            k, xk, yk, x0, y0, beta_i = self._switch(k, reached, psi)
            d = sqrt((xk - x) ** 2 + (yk - y) ** 2)
        law = self.law
        if compiled and law == "los" and learn_crab is False:
            return self._los_compiled(x, y, u, v, h, ss_tau, k, xk, yk, beta_i, d, reached)
        delta_ang = wrap_pi(beta_i - atan2(yk - y, xk - x))
        eps = eps_leg = d * sin(delta_ang)
        beta_path, corner_speed, on_arc = beta_i, None, False
        if corners is not None:
            eps, beta_path, corner_speed, on_arc = self._corner_path(x, y, k, x0, y0, beta_i, eps)
        if law == "los":
            alpha, beta = self._los(eps, u, v, h, ss_tau, learn_crab, psi, cur_n, cur_e, beta_path, on_arc)
        elif law == "ilos":
            alpha, beta = self._ilos(eps, h)
        else:
            alpha, beta = self._alos(eps, h)
        i = self.info
        i.psi_d, i.speed_d = self._course_and_speed(k, psi, h, beta_i, beta_path, alpha, beta, corner_speed)
        i.xtrack_m, i.dist_m, i.beta_i, i.alpha, i.beta = eps, d, beta_i, alpha, beta
        i.xtrack_leg_m, i.beta_path, i.pivoting, i.on_arc = eps_leg, beta_path, self.pivoting, on_arc
        i.wp_index, i.complete, i.switched = k - 1, self.complete, reached
        return i

    def _usual(self) -> bool:
        """One vehicle: whether a backend's compiled ``guidance_tick`` can take this step (LOS with
        the measured crab, no corner paths; the leg kept, which it tells)."""
        return (
            self._lanes is None
            and self._c is None
            and self.law == "los"
            and self.ss_triangle is False
            and self.ss_u1 > self.ss_u0
            and self.pivoting is False
        )

    def _tick_constants(self) -> np.ndarray:
        """What the compiled tick needs that a step does not change, in the kernel's order
        (sitl.sim.compiled_vehicle); 2.0 last (an exponent the kernel must not see as a constant)."""
        c = (self.radius, self.switch_passed, self.delta, self.ss_u0, self.ss_u1, self.ss_filtered, self.ss_order)
        self._constants = (self._params, np.array([*c, self.cruise, 2.0], float))
        return self._constants[1]

    def _tick(self, x: float, y: float, u: float, v: float, h: float, ss_tau) -> GuidanceInfo | None:
        """:meth:`step`'s usual tick through the backend's compiled ``guidance_tick`` (the same
        numbers); None when a waypoint is reached (the step's own code then switches the leg)."""
        k = self.k
        xk, yk, x0, y0, beta_i = self._ends(k)
        c = self._constants
        reached, d, eps, alpha, beta_f, beta_f1, psi_d, speed_d = self._backend.guidance_tick(
            x,
            y,
            u,
            v,
            h,
            self.ss_tau if ss_tau is None else ss_tau,
            xk,
            yk,
            x0,
            y0,
            beta_i,
            self._rad[k],
            self._spd[k],
            self.complete,
            self.beta_f,
            self.beta_f1,
            c[1] if c is not None and c[0] is self._params else self._tick_constants(),
        )
        if reached:
            return None
        self.beta_f = self.beta_hat = beta_f
        self.beta_f1 = beta_f1
        return self._inform_leg(psi_d, speed_d, eps, d, beta_i, alpha, beta_f, k, False)

    def _inform_leg(self, psi_d, speed_d, eps, d, beta_i, alpha, beta, k, switched) -> GuidanceInfo:
        """``self.info`` on a straight leg (no corner path, no pivot), as step() fills it."""
        i = self.info
        i.psi_d, i.speed_d = psi_d, speed_d
        i.xtrack_m, i.dist_m, i.beta_i, i.alpha, i.beta = eps, d, beta_i, alpha, beta
        i.xtrack_leg_m, i.beta_path, i.pivoting, i.on_arc = eps, beta_i, False, False
        i.wp_index, i.complete, i.switched = k - 1, self.complete, switched
        return i

    # -- the steps of step() -------------------------------------------------------------------
    def _reached(self, x, y, k, xk, yk, x0, y0, compiled):
        """(distance to waypoint k (m), whether it is reached this step): within its acceptance
        radius (or WP_RADIUS), or past its perpendicular (WP_PASS); a corner's by its own rule."""
        radius = self._leg(self._rad, k)
        if self._c is not None:
            return self._corner_reached(x, y, k, xk, yk, x0, y0, radius)
        if compiled:
            return self._backend.leg_check(x, y, xk, yk, x0, y0, radius, self.radius, self.complete, self.switch_passed)
        radius = where(radius == radius, radius, self.radius)  # NaN -> parameter
        d = sqrt((xk - x) ** 2 + (yk - y) ** 2)
        near = d < radius
        if self.switch_passed:
            near = near | ((x - xk) * (xk - x0) + (y - yk) * (yk - y0) >= 0.0)
        return d, (near & ~self.complete if self._lanes is not None else (near and not self.complete))

    def _switch(self, k, reached, psi):
        """Waypoint k reached (per lane): the mission complete at the last, else the next leg
        (a pivot starting from heading psi where its corner is one); the new leg's ends."""
        at_end = k >= self.n_waypoints
        self.complete = where(reached & at_end, True, self.complete)
        go_on = reached & ~at_end if self._lanes is not None else (reached and not at_end)
        corners = self._c
        if corners is not None:  # a pivot starts from the heading the vehicle has
            pivot = go_on & (self._at(corners.kind, k) == PIVOT)
            self.pivoting = where(pivot, True, self.pivoting)
            self.pivot_psi = where(pivot, psi, self.pivot_psi)
        k = where(go_on, k + 1, k)
        self.k = k
        self.y_int = where(reached, 0.0, self.y_int)
        self.beta_hat = where(reached, 0.0, self.beta_hat)
        return (k, *self._ends(k))

    def _los(self, eps, u, v, h, ss_tau, learn_crab, psi, cur_n, cur_e, beta_path, on_arc):
        """LOS with sideslip compensation: (alpha, beta) in rad. The measured sideslip (or, with
        LOS_SS_SRC = 1, the current triangle's) low-passed over LOS_SS_TAU; where the velocity is
        not measured (``learn_crab``) the crab is learned from eps as ALOS does."""
        D = self.delta
        alpha = los_angle(eps, D)
        tri, crab_d = self.ss_triangle, 0.0
        if tri is False:
            beta_now = sideslip(u, v, self.ss_u0, self.ss_u1)
        else:
            beta_now, crab_d = self._triangle(u, v, psi, cur_n, cur_e, beta_path - alpha, h, on_arc)
            if tri is not True:  # some lanes the triangle's, the others the measured crab
                beta_now = where(tri, beta_now, sideslip(u, v, self.ss_u0, self.ss_u1))
                crab_d = where(tri, crab_d, 0.0)
        tau = self.ss_tau if ss_tau is None else ss_tau
        if self.ss_filtered and self.ss_order == 2:  # two stages of tau/2: same lag, -40 dB/decade
            a = 1.0 - exp(-2.0 * h / tau)
            self.beta_f1 = self.beta_f1 + a * wrap_pi(beta_now - self.beta_f1)
            self.beta_f = beta = self.beta_f + a * wrap_pi(self.beta_f1 - self.beta_f)
        elif self.ss_filtered:
            self.beta_f = self.beta_f + (1.0 - exp(-h / tau)) * wrap_pi(beta_now - self.beta_f)
            beta = self.beta_f
        else:
            beta = self.beta_f = beta_now
        if tri is True:
            beta = beta + crab_d
        elif tri is not False:
            beta = where(tri, beta + crab_d, beta)
        if learn_crab is False:
            self.beta_hat = beta  # the seed, should the velocity be lost
            return alpha, beta
        grown = clip(self.beta_hat + h * self.gamma * D * eps / sqrt(D * D + eps * eps), -self.beta_max, self.beta_max)
        self.beta_hat = where(learn_crab, grown, beta)
        beta = where(learn_crab, self.beta_hat, beta)
        alpha = where(learn_crab, atan2(eps, D), alpha)
        # the filter restarts from the learned crab less what it does not filter (the current's
        # part, LOS_SS_SRC = 1), so beta does not jump when velocity returns
        rest = self.beta_hat - crab_d
        self.beta_f = where(learn_crab, rest, self.beta_f)
        self.beta_f1 = where(learn_crab, rest, self.beta_f1)
        return alpha, beta

    def _ilos(self, eps, h):
        """Integral LOS: (alpha, beta = 0) in rad; the integral state grows with eps."""
        D = self.delta
        e_int = eps + self.sigma * self.y_int
        alpha = atan2(e_int, D)
        self.y_int = self.y_int + h * D * eps / (e_int * e_int + D * D)
        return alpha, 0.0 * eps

    def _alos(self, eps, h):
        """Adaptive LOS: (alpha, the crab estimate) in rad; the estimate adapts with eps."""
        D = self.delta
        alpha = atan2(eps, D)
        beta = self.beta_hat
        self.beta_hat = clip(
            self.beta_hat + h * self.gamma * D * eps / sqrt(D * D + eps * eps), -self.beta_max, self.beta_max
        )
        return alpha, beta

    def _course_and_speed(self, k, psi, h, beta_i, beta_path, alpha, beta, corner_speed):
        """(psi_d rad, speed_d m/s): the course the law asks for; the leg's speed (or WP_SPEED),
        capped for the corners, none in a pivot or once the mission is complete."""
        speed = self._leg(self._spd, k)
        speed = where(speed == speed, speed, self.cruise)
        psi_d = wrap_pi(beta_path - alpha - beta)
        if corner_speed is not None:
            speed = minimum(speed, corner_speed)
            if self.pivoting is not False:
                psi_d, speed = self._pivot(psi, beta_i, h, psi_d, speed)
        return psi_d, where(self.complete, 0.0, speed)

    def _corner_reached(self, x, y, k, xk, yk, x0, y0, radius):
        """(distance to waypoint k (m), whether it is reached): a filleted one once past the line
        through it across its arc's middle; another as without corners (within R_accept, or past
        its perpendicular). The corner path's counterpart of the backend's leg_check."""
        c = self._c
        fillet = self._at(c.kind, k) == FILLET
        radius = where(radius == radius, radius, self.radius)
        d = sqrt((xk - x) ** 2 + (yk - y) ** 2)
        near = d < radius
        mx = where(fillet, self._at(c.mid_x, k), xk - x0)
        my = where(fillet, self._at(c.mid_y, k), yk - y0)
        passed = (x - xk) * mx + (y - yk) * my >= 0.0
        if self._lanes is None:
            return d, (passed if fillet else (near or (self.switch_passed and passed))) and not self.complete
        return d, np.where(fillet, passed, near | (passed & self.switch_passed)) & ~self.complete

    def _triangle(self, u, v, psi, cur_n, cur_e, chi_d, h, on_arc=False):
        """LOS_SS_SRC = 1: (what the sideslip filter takes, what is added after it; rad). The
        measured crab atan2(v, u) less the crab the current triangle gives at this heading, and
        plus the one it gives on the desired course chi_d; the triangle's water velocity is the
        hull's without its sway transients and the velocity's noise (its sideslip and speed
        low-passed over LOS_SS_WTAU), and so is the current estimate it is drawn with: a filter's
        estimate moves at each velocity sample, and its noise over the water speed would go
        straight into psi_d."""
        bf, wf = self.beta_wf, self.speed_wf
        first = wf != wf  # NaN: the first step of the mission
        a = 1.0 - math.exp(-h / self.ss_water_tau)
        self.cur_nf = cur_n = where(first, cur_n, self.cur_nf + a * (cur_n - self.cur_nf))
        self.cur_ef = cur_e = where(first, cur_e, self.cur_ef + a * (cur_e - self.cur_ef))
        beta_w, speed_w = water_sideslip(u, v, psi, cur_n, cur_e)
        self.speed_wf = wf = where(first, speed_w, wf + a * (speed_w - wf))
        # the water sideslip starts at 0 (it is undefined at rest) and is learned only under way
        # through the water, and not on a corner's arc: the sideslip of the turn is not the next
        # leg's, and the filter would carry it LOS_SS_WTAU into that leg (0.03-0.08 m off the
        # legs after arcs in SITL)
        learn = where(on_arc, 0.0, a * fade_in(speed_w, self.ss_u0, self.ss_u1))
        self.beta_wf = bf = bf + learn * wrap_pi(beta_w - bf)
        heading_w = psi + bf  # where the water velocity points (rad, from north)
        # wrapped here: it is scaled by fade_w below, where a 2 pi offset would not wrap away
        crab_here = wrap_pi(atan2(wf * sin(heading_w) + cur_e, wf * cos(heading_w) + cur_n) - psi)
        # the measured crab fades in with the speed over ground as LOS_SS_SRC = 0's; the triangle's
        # with the speed through the water (drifting at rest, the current would ask for 72 deg)
        fade_w = fade_in(wf, self.ss_u0, self.ss_u1)
        measured = sideslip(u, v, self.ss_u0, self.ss_u1)
        return wrap_pi(measured - fade_w * crab_here), fade_w * (bf + current_crab(cur_n, cur_e, chi_d, wf))

    def _corner_path(self, x, y, k, x0, y0, beta_i, eps_leg):
        """On leg k with its corners: (eps (m), the path's direction (rad), the speed allowed (m/s),
        whether on an arc)."""
        c = self._c
        eps, beta, on_prev, on_next, s, length = leg_piece(c, self._at, k, x, y, beta_i, eps_leg)
        at, a = self._at, self.accel
        kind_p, kind_k = at(c.kind, k - 1), at(c.kind, k)
        v_p, v_k = at(c.speed, k - 1), at(c.speed, k)
        # into a pivot at a creep, not to a standstill: stopped short of its line (a current set
        # the vehicle off the leg while it braked) it would never reach it and never pivot
        v_in = where(kind_k == PIVOT, maximum(v_k, PIVOT_APPROACH_MS), v_k)
        big = 1e9
        cap = minimum(
            where(kind_p != NONE, sqrt(v_p * v_p + 2.0 * a * maximum(s, 0.0)), big),
            where(kind_k != NONE, sqrt(v_in * v_in + 2.0 * a * maximum(length - s, 0.0)), big),
        )
        if on_prev is False and on_next is False:
            return eps, beta, cap, False
        cap = where(on_prev, v_p, where(on_next, v_k, cap))
        return eps, beta, cap, on_prev | on_next

    def _pivot(self, psi, beta_i, h, psi_d, speed):
        """A pivot turn: no way on, the heading reference moving to the leg at WP_PIVOT_RATE; over
        once the vehicle heads within PIVOT_DONE_RAD of the leg."""
        pivoting = self.pivoting
        step = self.pivot_rate * h
        ref = wrap_pi(self.pivot_psi + clip(wrap_pi(beta_i - self.pivot_psi), -step, step))
        done = abs(wrap_pi(beta_i - psi)) < PIVOT_DONE_RAD
        self.pivot_psi = where(pivoting, ref, self.pivot_psi)
        self.pivoting = pivoting & (not done) if type(done) is bool else pivoting & ~done
        return where(pivoting, ref, psi_d), where(pivoting, 0.0, speed)

    def _los_compiled(self, x, y, u, v, h, ss_tau, k, xk, yk, beta_i, d, reached) -> GuidanceInfo:
        """The LOS law's step on lanes through the backend's kernels: the arithmetic compiled, the
        transcendental functions numpy's as in :meth:`step` (numpy's atan2, asin and exp need not
        round as a C library's do), the same numbers."""
        eps, q, inside = self._backend.los_angle_parts(d, beta_i, atan2(yk - y, xk - x), self.delta)
        tau = self.ss_tau if ss_tau is None else ss_tau
        order = 0 if not self.ss_filtered else 2 if self.ss_order == 2 else 1
        a = 0.0 if order == 0 else 1.0 - exp((-2.0 if order == 2 else -1.0) * h / tau)
        alpha, beta, self.beta_f, self.beta_f1, psi_d, speed_d = self._backend.los_tail(
            eps,
            inside,
            asin(q),
            atan2(v, where(u > 0.0, u, 1.0)),
            u,
            beta_i,
            self.beta_f,
            self.beta_f1,
            a,
            order,
            self.ss_u0,
            self.ss_u1,
            self._leg(self._spd, k),
            self.cruise,
            self.complete,
        )
        self.beta_hat = beta  # the seed, should the velocity be lost
        return self._inform_leg(psi_d, speed_d, eps, d, beta_i, alpha, beta, k, reached)
