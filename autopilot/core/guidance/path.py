"""The path the vehicle is meant to fly through a polyline's corners: fillet arcs, or a pivot.

A planner's polyline has a heading step at every waypoint. Flown leg by leg, each step reaches
the thrusters as full ahead on one side and astern on the other (a chorded curve: one step
per chord). Here every interior waypoint j (legs p_{j-1} -> p_j -> p_{j+1}, x north, y east,
m) gets one of:

- a **fillet**: the circular arc of radius R tangent to both legs. Its entry T_in lies on the
  leg before, t = R tan(theta/2) short of p_j, its exit T_out as far along the leg after
  (theta = the corner's deflection, 0..pi). R is the largest radius that

  * leaves half of each adjacent leg to the corners at its ends: t <= L/2, so arcs never
    overlap -- and a planner's chords of one circle (equal chords, equal deflections) get the
    arcs of that circle back, each tangent to its chord at the chord's middle;
  * passes within the waypoint's acceptance radius of it: the corner cut
    R (1/cos(theta/2) - 1) <= R_accept (the waypoint's own radius, or WP_RADIUS).

  The speed on the arc is at most ATC_STR_RAT_MAX * R (the turn rate the hull is allowed) and
  the leg's speed; the legs brake to it at WP_ACCEL before the arc and leave it as fast.
- a **pivot** when theta > WP_PIVOT_ANGLE (0: never): the vehicle stops at the waypoint, turns
  on the spot at WP_PIVOT_RATE and sets off along the next leg (ArduPilot Rover's pivot turn).
- nothing: the first point (where the mission started), the last waypoint, a straight-on
  waypoint (theta < 1e-6 rad), a corner whose arc would be tighter than MIN_ARC_RADIUS_M (a
  reversal, when pivots are off), or WP_FILLET = 0 (the paper: legs switched at R_accept).

Tables are arrays over the points (M + 1,) for one vehicle, (N, M + 1) for N vehicles (each
starting at a point of its own, so its first corner is its own).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.core.geometry.angles import wrap_pi
from autopilot.core.lanes.elementwise import atan2, cos, sin, sqrt, where

NONE, FILLET, PIVOT = 0, 1, 2
MIN_DEFLECTION_RAD = 1e-6
MAX_RADIUS_M = 1e6  # a nearly straight corner's arc: radius bounded so its centre stays finite
MIN_ARC_RADIUS_M = 0.5  # a corner whose arc would be tighter is switched as a plain one (an out-and-back's
# reversal: its arc, cut within R_accept, shrinks to a point the vehicle would brake to a stop at)


@dataclass(frozen=True)
class Corners:
    """Per point j: ``kind`` (NONE, FILLET, PIVOT), ``sigma`` (+1: a right turn, -1: left),
    ``radius`` (m), arc centre ``cx, cy``, entry ``in_x, in_y`` and exit ``out_x, out_y`` (m),
    ``mid_x, mid_y`` (unit tangent at the arc's middle: the corner is passed once the vehicle is
    beyond the line through p_j across it), ``speed`` (m/s through the corner: on the arc, 0 at
    a pivot), ``deflection`` (rad, 0..pi)."""

    kind: np.ndarray
    sigma: np.ndarray
    radius: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    in_x: np.ndarray
    in_y: np.ndarray
    out_x: np.ndarray
    out_y: np.ndarray
    mid_x: np.ndarray
    mid_y: np.ndarray
    speed: np.ndarray
    deflection: np.ndarray

    @property
    def any(self) -> bool:
        return bool((self.kind != NONE).any())


def build_corners(
    px: np.ndarray,
    py: np.ndarray,
    accept_m: np.ndarray,
    leg_speed: np.ndarray,
    rate_max_rads: float,
    pivot_angle_rad: float,
    fillet: bool = True,
    stops=None,
) -> Corners:
    """The corners of the polyline through points ``px, py`` (..., M + 1) (point 0 the start).

    ``accept_m`` (M + 1,): each waypoint's acceptance radius (m, the corner cut allowed);
    ``leg_speed`` (M + 1,): the speed on the leg ending at each point (m/s); ``rate_max_rads``:
    the turn rate allowed on an arc; ``pivot_angle_rad``: pivot above this deflection (0: never);
    ``stops`` (M + 1,) bool: points the vehicle stops at (a hold time: no corner, it goes there).
    """
    px = np.asarray(px, float)
    py = np.asarray(py, float)
    shape = px.shape
    z = np.zeros(shape)
    kind = np.zeros(shape, np.int64)
    out = {
        k: z.copy()
        for k in ("sigma", "radius", "cx", "cy", "in_x", "in_y", "out_x", "out_y", "mid_x", "mid_y", "deflection")
    }
    out["in_x"][...], out["in_y"][...] = px, py
    out["out_x"][...], out["out_y"][...] = px, py
    speed = np.broadcast_to(np.asarray(leg_speed, float), shape).copy()
    if shape[-1] >= 3:
        j = slice(1, -1)  # the interior points: every waypoint but the last
        dx1, dy1 = px[..., 1:-1] - px[..., :-2], py[..., 1:-1] - py[..., :-2]
        dx2, dy2 = px[..., 2:] - px[..., 1:-1], py[..., 2:] - py[..., 1:-1]
        l1, l2 = np.hypot(dx1, dy1), np.hypot(dx2, dy2)
        with np.errstate(invalid="ignore", divide="ignore"):
            e1x, e1y, e2x, e2y = dx1 / l1, dy1 / l1, dx2 / l2, dy2 / l2
            turn = np.arctan2(e1x * e2y - e1y * e2x, e1x * e2x + e1y * e2y)  # > 0: heading grows, a right turn
            theta = np.abs(turn)
            ok = (l1 > 0.0) & (l2 > 0.0) & (theta >= MIN_DEFLECTION_RAD)
            half_tan = np.tan(0.5 * theta)
            r_legs = 0.5 * np.minimum(l1, l2) / half_tan
            cut = 1.0 / np.cos(0.5 * theta) - 1.0
            r_cut = np.asarray(accept_m, float)[1:-1] / cut
            r = np.minimum(np.minimum(r_legs, r_cut), MAX_RADIUS_M)
            if stops is not None:
                ok = ok & ~np.asarray(stops, bool)[1:-1]
            pivot = ok & (pivot_angle_rad > 0.0) & (theta > pivot_angle_rad)
            arc = ok & ~pivot & fillet & (r >= MIN_ARC_RADIUS_M)  # a reversal's arc shrinks to a point
            t = r * half_tan
            bx, by = e2x - e1x, e2y - e1y  # towards the inside of the turn
            bl = np.hypot(bx, by)
            to_centre = r / np.cos(0.5 * theta)
            mx, my = e1x + e2x, e1y + e2y
            ml = np.hypot(mx, my)
        k = kind[..., j]
        k[arc] = FILLET
        k[pivot] = PIVOT
        pxj, pyj = px[..., j], py[..., j]
        with np.errstate(invalid="ignore", divide="ignore"):  # the NaN of corners that are not arcs: not kept
            values = (
                ("sigma", np.sign(turn)),
                ("radius", r),
                ("cx", pxj + bx / bl * to_centre),
                ("cy", pyj + by / bl * to_centre),
                ("in_x", pxj - e1x * t),
                ("in_y", pyj - e1y * t),
                ("out_x", pxj + e2x * t),
                ("out_y", pyj + e2y * t),
                ("mid_x", mx / ml),
                ("mid_y", my / ml),
            )
        for name, value in values:
            o = out[name][..., j]
            o[arc] = value[arc]
        d = out["deflection"][..., j]
        d[ok] = theta[ok]
        s = speed[..., j]
        nxt = speed[..., 2:]
        through = np.minimum(np.minimum(s, nxt), rate_max_rads * r)
        s[arc] = through[arc]
        s[pivot] = 0.0
    return Corners(kind=kind, speed=speed, **out)


def corners_for(px, py, radius, speed, params, stops=None) -> Corners:
    """The corners of points ``px, py`` as the vehicle with ``params`` flies them: ``radius`` and
    ``speed`` per point (NaN: WP_RADIUS, WP_SPEED; point 0's is not used), WP_FILLET,
    ATC_STR_RAT_MAX, WP_PIVOT_ANGLE."""
    radius = np.asarray(radius, float)
    speed = np.asarray(speed, float)
    return build_corners(
        px,
        py,
        np.where(np.isnan(radius), params["WP_RADIUS"], radius),
        np.where(np.isnan(speed), params["WP_SPEED"], speed),
        math.radians(params["ATC_STR_RAT_MAX"]),
        math.radians(params["WP_PIVOT_ANGLE"]),
        params["WP_FILLET"] >= 0.5,
        stops,
    )


def leg_piece(c: Corners, at, k, x, y, beta_i, eps_leg):
    """Where on leg k (from point k-1 to point k, direction ``beta_i`` rad) the vehicle at (x, y)
    is, and its error from the path there: (eps (m, > 0 right of the path), the path's
    direction (rad), on the arc of corner k-1, on the arc of corner k, s along the line from
    the arc before (m), the line's length (m)). ``eps_leg``: the cross-track from the leg's line.
    ``at(table, j)`` reads a table at point j (per lane, or per sample for a log). The line runs
    from the exit of corner k-1's arc to the entry of corner k's; before it the vehicle is on
    the first, beyond it on the second (the arcs are as long as the corner needs)."""
    kind_p, kind_k = at(c.kind, k - 1), at(c.kind, k)
    ex, ey = cos(beta_i), sin(beta_i)
    ax, ay = at(c.out_x, k - 1), at(c.out_y, k - 1)
    s = (x - ax) * ex + (y - ay) * ey
    length = (at(c.in_x, k) - ax) * ex + (at(c.in_y, k) - ay) * ey
    on_prev = (kind_p == FILLET) & (s < 0.0)
    on_next = (kind_k == FILLET) & (s > length)
    on_next = on_next & (not on_prev) if type(on_prev) is bool else on_next & ~on_prev
    eps, beta = eps_leg, beta_i
    for on, j in ((on_prev, k - 1), (on_next, k)):
        if on is False:
            continue
        sigma, dxc, dyc = at(c.sigma, j), x - at(c.cx, j), y - at(c.cy, j)
        eps = where(on, sigma * (at(c.radius, j) - sqrt(dxc * dxc + dyc * dyc)), eps)
        beta = where(on, wrap_pi(atan2(dyc, dxc) + sigma * (0.5 * math.pi)), beta)
    return eps, beta, on_prev, on_next, s, length


def path_error(px, py, corners: Corners, k, x, y):
    """Samples of a run (arrays (K,)): the cross-track error (m, > 0 right) from the path
    flown on leg ``k`` (the leg ending at point k, 1..M) and whether on an arc -- the figures the
    guidance reports, for a position it did not see (the true one, or a GCS's view)."""
    px, py = np.asarray(px, float), np.asarray(py, float)
    k = np.asarray(k, np.int64)
    x, y = np.asarray(x, float), np.asarray(y, float)
    beta = np.arctan2(py[k] - py[k - 1], px[k] - px[k - 1])
    eps_leg = (y - py[k - 1]) * np.cos(beta) - (x - px[k - 1]) * np.sin(beta)
    eps, _, on_prev, on_next, _, _ = leg_piece(corners, lambda table, j: table[j], k, x, y, beta, eps_leg)
    return eps, on_prev | on_next


def planned_path(px, py, corners: Corners, spacing_m: float = 0.25) -> np.ndarray:
    """The path meant to be flown (one vehicle): points (K, 2) north, east (m) along the lines
    and arcs, at most ``spacing_m`` apart on the arcs. For drawing it and measuring against it."""
    px, py = np.asarray(px, float), np.asarray(py, float)
    pts = [(px[0], py[0])]
    for j in range(1, px.shape[0]):
        if corners.kind[j] != FILLET:
            pts.append((px[j], py[j]))
            continue
        a0 = math.atan2(corners.in_y[j] - corners.cy[j], corners.in_x[j] - corners.cx[j])
        sweep = corners.sigma[j] * corners.deflection[j]
        n = max(2, int(math.ceil(abs(sweep) * corners.radius[j] / spacing_m)) + 1)
        for a in a0 + np.linspace(0.0, sweep, n):
            pts.append(
                (corners.cx[j] + corners.radius[j] * math.cos(a), corners.cy[j] + corners.radius[j] * math.sin(a))
            )
    return np.array(pts)


def distance_to_path(x, y, path: np.ndarray, chunk: int = 1024) -> np.ndarray:
    """Unsigned distance (m) from points (x, y) (arrays (K,)) to the polyline ``path`` (P, 2);
    ``chunk`` points at a time (memory ~ chunk x P floats)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ax, ay = path[:-1, 0][None, :], path[:-1, 1][None, :]
    dx, dy = (path[1:, 0] - path[:-1, 0])[None, :], (path[1:, 1] - path[:-1, 1])[None, :]
    ll = dx * dx + dy * dy
    out = np.empty(x.shape[0])
    for lo in range(0, x.shape[0], chunk):
        px, py = x[lo : lo + chunk, None], y[lo : lo + chunk, None]
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.clip(np.where(ll > 0.0, ((px - ax) * dx + (py - ay) * dy) / ll, 0.0), 0.0, 1.0)
        out[lo : lo + chunk] = np.sqrt((px - ax - s * dx) ** 2 + (py - ay - s * dy) ** 2).min(axis=1)
    return out
