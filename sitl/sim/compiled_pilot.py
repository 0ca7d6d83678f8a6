"""The pilot's hottest lane code compiled by numba: optional, the same arithmetic as the core's.

A batch of N vehicles runs the core's control code on (N,) arrays, each operation one numpy
call over all lanes. Most of a step goes to the DS-ADRC observers' timed correction (per tick
``substeps`` Euler steps of the ESO with two fal evaluations each: ~120 numpy calls for the
heading ESO alone) and the two tracking differentiators. This module writes those functions out
per lane, in the core's operation order (no fast-math, no fused multiply-add), and hands them
out as a :class:`autopilot.core.lanes.backend.LaneBackend`; the core stays numpy only and its code
is the reference (tests/unit/test_compiled_pilot.py holds the two equal to 1e-12; here they are
bitwise equal). One vehicle on floats never runs this: it flies the core's own code.

:func:`lane_backend` is that backend when numba imports and ``UUV_NUMBA`` is not 0
(sitl.plant.compiled_model decides), else the reference; the in-process simulator hands it to
the pilot of a batch (sitl.sim.closed_loop.simulate_batch). Importing this module installs
nothing anywhere.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import per_lane
from autopilot.core.navigation.nav_stats import CLIP, full_bandwidth_density
from sitl.plant.compiled_model import _F8, AVAILABLE, FILLED_MAX, contiguous_lanes, cos_sin, numba, one_or_lanes
from sitl.plant.compiled_model import lane_array as _lanes

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI
_HALF_PI = 0.5 * math.pi


def _wrap_pi(a):
    """core.geometry.angles.wrap_pi's array form on one float."""
    return a - _TWO_PI * np.ceil(a * _INV_TWO_PI - 0.5)


def _sign(x):
    """np.sign on one float: -1, 0 (for either zero) or +1, NaN for NaN (numba's np.sign keeps -0.0)."""
    return x if x != x else (x > 0.0) - (x < 0.0) + 0.0


def _fal(e, alpha, delta, linear):
    """core.control.eso.fal's array form on one float; ``linear`` = delta ** (alpha - 1). Both
    sides are formed and one chosen (a select, not a branch: the lane loops vectorise)."""
    a = abs(e)
    if alpha == 0.5:
        p = math.sqrt(a)
    elif alpha == 0.25:
        p = math.sqrt(math.sqrt(a))
    else:
        p = a**alpha
    return e * linear if a <= delta else p * _sign(e)


def _fal_half_quarter(e, delta, lin5, lin25):
    """(fal(e, 0.5), fal(e, 0.25)) of the heading ESO: sqrt(sqrt(a)) starts from sqrt(a), so one
    square root serves both (the same values as two calls)."""
    a = abs(e)
    p = math.sqrt(a)
    q = math.sqrt(p)
    s = _sign(e)
    inside = a <= delta
    return (e * lin5 if inside else p * s), (e * lin25 if inside else q * s)


def _at(x, lane):
    """x[lane] of a lane array, x itself of one value for all lanes: a kernel typed for either
    (numba compiles one for each), so a gain the same on every lane is a register, not an array
    read from memory every step."""
    return x[lane] if type(x) is np.ndarray else x


if AVAILABLE:
    import numba.extending

    @numba.extending.overload(_at, inline="always")
    def _at_typed(x, lane):
        if isinstance(x, numba.types.Array):
            return lambda x, lane: x[lane]
        return lambda x, lane: x


def _overlap(a, b, t0, end, n):
    """eso._pieces for one lane: whether the input piece [a, b] overlaps the lane's [t0, end] (s),
    the time from t0 to where it starts there, and the substep length over the overlap."""
    start = a if a > t0 else t0  # as np.maximum and np.minimum: a NaN time gives NaN, no overlap
    length = (b if b < end else end) - start
    return length > 0.0, start - t0, length / n


def _piece_lanes(a, b, u, lanes, t0, end, b0, n, on, since, hs, bu):
    """_overlap of the input piece [a, b] for every lane, into on, since, hs and bu = b0 u (b0 one
    a lane; u the input of every lane of the batch, lane i's at u[lanes[i]])."""
    for lane in range(t0.shape[0]):
        on[lane], since[lane], hs[lane] = _overlap(a, b, t0[lane], end[lane], n)
        bu[lane] = _at(b0, lane) * u[lanes[lane]]


# The ESO kernels run substep by substep over all lanes (the lane loop innermost, without
# branches), as numpy does, rather than lane by lane: the lanes then vectorise, and a lane's
# fal inside or outside its linear band costs no mispredicted branch. A catch-up runs on the lanes
# that took a sample only, gathered side by side (_taking: with drawn rates, most steps a few
# lanes): a lane without one would go through every piece with its substeps selected away. Piece
# k's input is row rows[k] of ``inputs`` (the InputHistory's ring of every lane's inputs, read at
# the lanes' indices ``lanes``: nothing gathered for the pieces). Every
# gain of a kernel is an (N,) array, one value a lane (the wrappers fill one given for all): a
# batch may fly several gain sets (autopilot.config.LaneParams).


def _heading_lanes(
    z1, z2, z3, y0, slope, t0, end, seg_a, seg_b, inputs, rows, lanes, b1, b2, b3, b0, delta, lin5, lin25, n
):
    """eso._catch_up(HeadingESO._piece): each piece of input on the lanes it overlaps, in order."""
    m = z1.shape[0]
    a1, a2, a3 = z1.copy(), z2.copy(), z3.copy()
    on, since, hs, bu = np.empty(m, np.bool_), np.empty(m), np.empty(m), np.empty(m)
    for k in range(seg_a.shape[0]):
        _piece_lanes(seg_a[k], seg_b[k], inputs[rows[k]], lanes, t0, end, b0, n, on, since, hs, bu)
        for j in range(n):
            for lane in range(m):
                h, x1, x2, x3 = hs[lane], a1[lane], a2[lane], a3[lane]
                e = x1 - (y0[lane] + slope[lane] * (since[lane] + j * h))
                fe, fe1 = _fal_half_quarter(e, delta, lin5, lin25)
                go = on[lane]
                a1[lane] = x1 + h * (x2 - _at(b1, lane) * e) if go else x1
                a2[lane] = x2 + h * (x3 - _at(b2, lane) * fe + bu[lane]) if go else x2
                a3[lane] = x3 - (h * _at(b3, lane)) * fe1 if go else x3
    return a1, a2, a3


def _surge_lanes(z1, z2, y0, slope, t0, end, seg_a, seg_b, inputs, rows, lanes, b1, b2, b0, alpha, delta, lin, n):
    """eso._catch_up(SurgeESO._piece): each piece of input on the lanes it overlaps, in order."""
    m = z1.shape[0]
    a1, a2 = z1.copy(), z2.copy()
    on, since, hs, bu = np.empty(m, np.bool_), np.empty(m), np.empty(m), np.empty(m)
    for k in range(seg_a.shape[0]):
        _piece_lanes(seg_a[k], seg_b[k], inputs[rows[k]], lanes, t0, end, b0, n, on, since, hs, bu)
        for j in range(n):
            if alpha == 0.5:  # (the default: a square root, which vectorises, where a power does not)
                for lane in range(m):
                    h, x1, x2 = hs[lane], a1[lane], a2[lane]
                    e = x1 - (y0[lane] + slope[lane] * (since[lane] + j * h))
                    f = e * lin if abs(e) <= delta else math.sqrt(abs(e)) * _sign(e)
                    go = on[lane]
                    a1[lane] = x1 + h * (x2 - _at(b1, lane) * e + bu[lane]) if go else x1
                    a2[lane] = x2 - (h * _at(b2, lane)) * f if go else x2
                continue
            for lane in range(m):
                h, x1, x2 = hs[lane], a1[lane], a2[lane]
                e = x1 - (y0[lane] + slope[lane] * (since[lane] + j * h))
                f = _fal(e, alpha, delta, lin)
                go = on[lane]
                a1[lane] = x1 + h * (x2 - _at(b1, lane) * e + bu[lane]) if go else x1
                a2[lane] = x2 - (h * _at(b2, lane)) * f if go else x2
    return a1, a2


def _heading_update_lanes(z1, z2, z3, y_prev, psi, u, h, b1, b2, b3, b0, delta, lin5, lin25, n, angular):
    """HeadingESO.update (``angular`` False: the same observer of a depth, nothing wrapped)."""
    m = z1.shape[0]
    hs = h / n
    a1, a2, a3, dy, bu = np.empty(m), z2.copy(), z3.copy(), np.empty(m), np.empty(m)
    for lane in range(m):
        y0 = y_prev[lane]
        step, off = psi[lane] - y0, z1[lane] - y0
        dy[lane] = (_wrap_pi(step) if angular else step) / n
        a1[lane] = y0 + (_wrap_pi(off) if angular else off)
        bu[lane] = _at(b0, lane) * u[lane]
    for j in range(n):
        for lane in range(m):
            x1, x2, x3 = a1[lane], a2[lane], a3[lane]
            e = x1 - (y_prev[lane] + j * dy[lane])
            fe, fe1 = _fal_half_quarter(e, delta, lin5, lin25)
            a1[lane] = x1 + hs * (x2 - _at(b1, lane) * e)
            a2[lane] = x2 + hs * (x3 - _at(b2, lane) * fe + bu[lane])
            a3[lane] = x3 - hs * _at(b3, lane) * fe1
    if angular:
        for lane in range(m):
            a1[lane] = _wrap_pi(a1[lane])
    return a1, a2, a3


def _surge_update_lanes(z1, z2, y_prev, speed, u, h, b1, b2, b0, alpha, delta, lin, n):
    """SurgeESO.update."""
    m = z1.shape[0]
    hs = h / n
    a1, a2, dy, bu = z1.copy(), z2.copy(), np.empty(m), np.empty(m)
    for lane in range(m):
        dy[lane] = (speed[lane] - y_prev[lane]) / n
        bu[lane] = _at(b0, lane) * u[lane]
    for j in range(n):
        for lane in range(m):
            x1, x2 = a1[lane], a2[lane]
            e = x1 - (y_prev[lane] + j * dy[lane])
            a1[lane] = x1 + hs * (x2 - _at(b1, lane) * e + bu[lane])
            a2[lane] = x2 - hs * _at(b2, lane) * _fal(e, alpha, delta, lin)
    return a1, a2


def _predict_lanes(x1, x2, accel, b0, t_from, t_to, seg_a, seg_b, inputs, rows, second):
    """eso.predict_chain per lane (t_from per lane, t_to common; piece k's inputs the row
    rows[k] of ``inputs``); x2 only if ``second``."""
    o1, o2 = np.empty(x1.shape[0]), np.empty(x1.shape[0])
    _predict_into(x1, x2, accel, b0, t_from, t_to, seg_a, seg_b, inputs, rows, second, o1, o2)
    return o1, o2


def _predict_into(x1, x2, accel, b0, t_from, t_to, seg_a, seg_b, inputs, rows, second, o1, o2):
    """_predict_lanes into o1, o2: a piece at a time over all lanes (each lane's pieces in order,
    as the reference: the same numbers), so the lane loop reads each piece's inputs in a row and
    vectorises. ``t_from`` one time for all lanes (a batch's depth observer: one sensor schedule)
    or one a lane."""
    o1[:] = x1
    o2[:] = x2
    for k in range(seg_a.shape[0]):
        a, b = seg_a[k], (seg_b[k] if seg_b[k] < t_to else t_to)
        u = inputs[rows[k]]
        for lane in range(o1.shape[0]):
            tf = _at(t_from, lane)
            dt = b - (a if a > tf else tf)  # np.maximum: a NaN time gives NaN
            dt = 0.0 if dt < 0.0 else dt
            acc = accel[lane] + _at(b0, lane) * u[lane]
            if second:
                v = o2[lane]
                o1[lane] = o1[lane] + dt * (v + 0.5 * acc * dt)
                o2[lane] = v + acc * dt
            else:
                o1[lane] = o1[lane] + acc * dt


def _heading_law_lanes(psi, r, v1, v2, alpha, z3, ok, k1, k2, tau, b0, decay, angular):
    """DsAdrcHeading.step's law per lane (eq. 31-32), after the TD and the ESO (``angular`` False:
    DsAdrcDepth's, the same law on a depth, nothing wrapped)."""
    m = psi.shape[0]
    s1, s2, u0, out, alpha_new = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    good = np.empty(m, np.bool_)
    for lane in range(m):
        a = alpha[lane]
        e1 = _wrap_pi(psi[lane] - v1[lane]) if angular else psi[lane] - v1[lane]
        alpha_bar = v2[lane] - _at(k1, lane) * e1
        e2 = r[lane] - a
        w0 = (alpha_bar - a) / _at(tau, lane) - _at(k2, lane) * e2
        o = (w0 - z3[lane]) / _at(b0, lane)
        s1[lane], s2[lane], u0[lane], out[lane] = e1, e2, w0, o
        alpha_new[lane] = alpha_bar + (a - alpha_bar) * _at(decay, lane)
        good[lane] = ok[lane] and math.isfinite(o)
    return s1, s2, u0, out, alpha_new, good


# The depth's step in four passes over the lanes, each few enough arrays that LLVM vectorises it
# (one loop over all of them did not: ~2.5x slower), its intermediate arrays the kernel's own.


def _depth_td(target, v1, v2, r, h0, h, lo, hi, n1, n2):
    """_td_lanes unwrapped, into n1, n2."""
    for lane in range(target.shape[0]):
        x1, x2 = v1[lane], v2[lane]
        w = x2 + h * _fhan(x1 - target[lane], x2, _at(r, lane), h0)
        w = lo if w < lo else w
        n1[lane], n2[lane] = x1 + h * x2, hi if w > hi else w


def _depth_law(z1, z2, zp, wp, lost, n1, n2, alpha, z3, k1, k2, tau, b0, ok, s1, s2, u0, out, bar, good):
    """_heading_law_lanes unwrapped on the predicted depth and rate (a ``lost`` lane's coasted
    estimate), its output 0 where not valid; alpha_bar into ``bar``."""
    for lane in range(z1.shape[0]):
        a, gone = alpha[lane], _at(lost, lane)
        e1 = (z1[lane] if gone else zp[lane]) - n1[lane]
        alpha_bar = n2[lane] - _at(k1, lane) * e1
        e2 = (z2[lane] if gone else wp[lane]) - a
        w0 = (alpha_bar - a) / _at(tau, lane) - _at(k2, lane) * e2
        o = (w0 - z3[lane]) / _at(b0, lane)
        g = _at(ok, lane) & (abs(o) < math.inf)
        s1[lane], s2[lane], u0[lane], out[lane], bar[lane], good[lane] = e1, e2, w0, o if g else 0.0, alpha_bar, g


def _depth_state(good, n1, n2, v1, v2, alpha, bar, decay, o1, o2, o3):
    """The TD's state and the filtered alpha, kept where the step was not valid (keep_good)."""
    for lane in range(good.shape[0]):
        g, a, ab = good[lane], alpha[lane], bar[lane]
        o1[lane] = n1[lane] if g else v1[lane]
        o2[lane] = n2[lane] if g else v2[lane]
        o3[lane] = ab + (a - ab) * _at(decay, lane) if g else a


def _depth_thrust(out, run, max_n, k, tau, force, rpm, hi, lo):
    """0 where not ``run``, then VerticalThrusterLaw.command: |T| <= max_n, rpm_for(k, 1, T)."""
    for lane in range(out.shape[0]):
        x = out[lane] if _at(run, lane) else 0.0
        y = -max_n if x < -max_n else x  # np.clip
        y = max_n if x > max_n else y
        tau[lane], force[lane], rpm[lane], hi[lane], lo[lane] = x, y, _sign(y) * math.sqrt(abs(y) / k), x > y, x < y


def _depth_lanes(
    target, v1, v2, r, h0, h, lo, hi, z1, z2, z3, x1, x2, b0, t_from, t, seg_a, seg_b, inputs, rows, lost, alpha,
    k1, k2, tau, decay, ok, run, max_n, k_rpm, f, b,
):  # fmt: skip
    """DsAdrcDepth.control's TD, prediction (_predict_lanes from (x1, x2) at t_from to t: the ESO's
    (z1, z2) at its sample's time, or an earlier step's prediction carried on) and law
    (_heading_law_lanes unwrapped), then DepthLoop.step_lanes's zero where not ``run`` and the
    vertical thruster's law (VerticalThrusterLaw.command) per lane; a ``lost`` lane's estimate as
    it coasted. f (12, m): v1, v2, alpha (the state, kept where the law's input or output was not
    finite), s1, s2, u0, the law's output (0 where not valid), tau_z asked (0 where not ``run``),
    the force allowed, rpm, the predicted depth and rate; b (3, m): valid, cut from above, cut
    from below."""
    m = target.shape[0]
    _predict_into(x1, x2, z3, b0, t_from, t, seg_a, seg_b, inputs, rows, True, f[10], f[11])
    n1, n2, bar = np.empty(m), np.empty(m), np.empty(m)
    _depth_td(target, v1, v2, r, h0, h, lo, hi, n1, n2)
    _depth_law(z1, z2, f[10], f[11], lost, n1, n2, alpha, z3, k1, k2, tau, b0, ok, f[3], f[4], f[5], f[6], bar, b[0])
    _depth_state(b[0], n1, n2, v1, v2, alpha, bar, decay, f[0], f[1], f[2])
    _depth_thrust(f[6], run, max_n, k_rpm, f[7], f[8], f[9], b[1], b[2])


def _all_finite_lanes(xs):
    """elementwise.all_finite over a tuple of (N,) arrays."""
    m = xs[0].shape[0]
    ok = np.ones(m, np.bool_)
    for x in xs:
        for lane in range(m):
            if not math.isfinite(x[lane]):
                ok[lane] = False
    return ok


def _leg_check_lanes(x, y, xk, yk, x0, y0, radius, default_radius, complete, switch_passed):
    """WaypointGuidance.step's leg test per lane: (distance to the leg's end, waypoint reached)."""
    m = x.shape[0]
    d, reached = np.empty(m), np.empty(m, np.bool_)
    for lane in range(m):
        rad = radius[lane] if radius[lane] == radius[lane] else default_radius  # NaN -> parameter
        dx, dy = xk[lane] - x[lane], yk[lane] - y[lane]
        dist = math.sqrt(dx * dx + dy * dy)
        near = dist < rad
        if switch_passed:
            near = (
                near
                or (x[lane] - xk[lane]) * (xk[lane] - x0[lane]) + (y[lane] - yk[lane]) * (yk[lane] - y0[lane]) >= 0.0
            )
        d[lane], reached[lane] = dist, near and not complete[lane]
    return d, reached


def _los_angle_parts_lanes(d, beta_i, at, delta):
    """The LOS law's cross-track error and what its asin needs: (eps, eps/Delta clipped, |eps| <= Delta)."""
    m = d.shape[0]
    eps, q, inside = np.empty(m), np.empty(m), np.empty(m, np.bool_)
    for lane in range(m):
        e = d[lane] * math.sin(_wrap_pi(beta_i[lane] - at[lane]))
        eps[lane], q[lane], inside[lane] = e, _clip(e / delta, -1.0, 1.0), abs(e) <= delta
    return eps, q, inside


def _los_tail_lanes(
    eps, inside, asin_q, atan_vu, u, beta_i, beta_f, beta_f1, a, order, u0, u1, speed_leg, cruise, complete
):
    """The rest of the LOS step per lane (eq. 4-5): the LOS angle, the sideslip faded in with speed
    and low-passed (order 0, 1 or 2 stages; a = the stage's 1 - exp(-h/tau)), psi_d, the speed."""
    m = eps.shape[0]
    alpha, beta, f_out, f1_out, psi_d, speed_d = (
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
    )
    span = u1 - u0
    for lane in range(m):
        al = asin_q[lane] if inside[lane] else _HALF_PI * _sign(eps[lane])
        if span > 0.0:
            w = _clip((u[lane] - u0) / span, 0.0, 1.0)
        else:
            w = 1.0 if u[lane] >= u1 else 0.0
        now = w * atan_vu[lane]
        f1 = beta_f1[lane]
        if order == 2:
            f1 = f1 + a[lane] * _wrap_pi(now - f1)
            f = beta_f[lane] + a[lane] * _wrap_pi(f1 - beta_f[lane])
        elif order == 1:
            f = beta_f[lane] + a[lane] * _wrap_pi(now - beta_f[lane])
        else:
            f = now
        speed = speed_leg[lane] if speed_leg[lane] == speed_leg[lane] else cruise
        alpha[lane], beta[lane], f_out[lane], f1_out[lane] = al, f, f, f1
        psi_d[lane] = _wrap_pi(beta_i[lane] - al - f)
        speed_d[lane] = 0.0 if complete[lane] else speed
    return alpha, beta, f_out, f1_out, psi_d, speed_d


def _fhan(x1, x2, r, h):
    """core.control.td.fhan on floats (its array form: both branches' arithmetic as numpy's)."""
    d = r * h
    d0 = h * d
    y = x1 + h * x2
    a0 = math.sqrt(d * d + 8.0 * r * abs(y))
    a = x2 + 0.5 * (a0 - d) * _sign(y) if abs(y) > d0 else x2 + y / h
    return -r * _sign(a) if abs(a) > d else -r * a / d


def _td_lanes(v1, v2, target, r, h0, h, angular, lo, hi):
    """TrackingDifferentiator.step per lane, v2 kept within [lo, hi]."""
    m = v1.shape[0]
    o1, o2 = np.empty(m), np.empty(m)
    for lane in range(m):
        e = v1[lane] - target[lane]
        if angular:
            e = _wrap_pi(e)
        fh = _fhan(e, v2[lane], _at(r, lane), h0)
        w1 = v1[lane] + h * v2[lane]
        o1[lane] = _wrap_pi(w1) if angular else w1
        w2 = v2[lane] + h * fh
        if w2 < lo:
            w2 = lo
        if w2 > hi:
            w2 = hi
        o2[lane] = w2
    return o1, o2


def _mix_lanes(tau_u, tau_r, arm, tmax, k, reverse_max, astern, out, flags):
    """Mixer.mix per lane (astern: THR_ASTERN a lane): out = (rpm port, rpm stbd, thrust port,
    thrust stbd, tau_u, tau_r), flags = (surge_hi, surge_lo, yaw_hi, yaw_lo)."""
    for lane in range(tau_u.shape[0]):
        qu, qr = tau_u[lane], tau_r[lane]
        if not (math.isfinite(qu) and math.isfinite(qr)):
            qu, qr = 0.0, 0.0
        ast = astern[lane]
        tmin = -reverse_max * ast * tmax
        if reverse_max >= 1.0 and ast == 1.0:
            mmax = 2.0 * arm * tmax
            tr = _clip(qr, -mmax, mmax)
            umax = 2.0 * tmax - abs(tr) / arm
            tu = _clip(qu, -umax, umax)
        elif reverse_max >= 1.0:
            mmax = arm * (tmax - tmin)
            tr = _clip(qr, -mmax, mmax)
            d = abs(tr) / arm
            tu = _clip(qu, 2.0 * tmin + d, 2.0 * tmax - d)
        else:
            tu = _clip(qu, 2.0 * tmin, 2.0 * tmax)
            mmax = arm * min(2.0 * tmax - tu, tu - 2.0 * tmin)
            tr = _clip(qr, -mmax, mmax)
        tp = _clip(0.5 * tu + 0.5 * tr / arm, tmin, tmax)
        ts = _clip(0.5 * tu - 0.5 * tr / arm, tmin, tmax)
        if ast == 1.0:
            out[0, lane] = _sign(tp) * math.sqrt(abs(tp) / k)
            out[1, lane] = _sign(ts) * math.sqrt(abs(ts) / k)
        else:  # thruster_law.rpm_for: astern thrust from the weaker curve
            out[0, lane] = _sign(tp) * math.sqrt(abs(tp) / (ast * k if tp < 0.0 else k))
            out[1, lane] = _sign(ts) * math.sqrt(abs(ts) / (ast * k if ts < 0.0 else k))
        out[2, lane], out[3, lane] = tp, ts
        out[4, lane], out[5, lane] = tp + ts, arm * (tp - ts)
        flags[0, lane], flags[1, lane] = qu > tu, qu < tu
        flags[2, lane], flags[3, lane] = qr > tr, qr < tr


def _clip(x, lo, hi):
    """np.clip on floats (a NaN stays NaN)."""
    if x < lo:
        x = lo
    if x > hi:
        x = hi
    return x


def _health_lanes(
    tp, ts, saturated, use_saturated, alive, limit, sat_limit, started, side, reversals, sq, last, sat_steps, steps
):
    """ThrusterHealth.update per lane, in place on its (2, N) (or a lone thruster's (1, N)) and
    (N,) accumulators: a thruster at a time over the lanes, every update a select (so the lane
    loop vectorises: ~5x the loop with branches, lanes outer, at 10 000 lanes)."""
    m = tp.shape[0]
    at_limit = np.zeros(m, np.bool_)
    for i in range(side.shape[0]):
        sd, rv, q, la = side[i], reversals[i], sq[i], last[i]
        for lane in range(m):
            live = _at(alive, lane)
            x = tp[lane] if i == 0 else _at(ts, lane)
            before = sd[lane]
            s = _sign(x) if abs(x) > limit else before
            at_limit[lane] = at_limit[lane] | (abs(x) >= sat_limit)
            rv[lane] += 1 if live and s * before < 0.0 else 0
            sd[lane] = s if live else before
            d = x - la[lane]
            q[lane] += d * d if live and started else 0.0
            la[lane] = x if live else la[lane]
    for lane in range(m):
        live = _at(alive, lane)
        sat_steps[lane] += 1 if live and (_at(saturated, lane) if use_saturated else at_limit[lane]) else 0
        steps[lane] += 1 if live else 0


def _schedule_lanes(
    t1,
    t0,
    y1,
    y0,
    chain,
    n_int,
    n_d,
    interval,
    abs_d,
    y,
    t,
    ok,
    k,
    max_gap,
    angular,
    min_d,
    gauss,
    clip,
    w_cfg,
    w_ref,
    density_ref,
    power,
    full,
    tau,
    tau_samples,
    scale,
    tau_now,
):
    """ChannelStats.update per lane in place (its state arrays), then for the lanes that took a
    sample bandwidth_scale into ``scale`` and tau11's schedule into ``tau_now``; whether any took one."""
    took = False
    for lane in range(t.shape[0]):
        if not (t[lane] > t1[lane] + 1e-9 and ok[lane]):
            continue
        took = True
        dt1 = t[lane] - t1[lane]
        step1, step0 = y[lane] - y1[lane], y1[lane] - y0[lane]
        if angular and not (-_PI < step1 <= _PI):  # (wrapped only when it must be: the same numbers)
            step1 = _wrap_pi(step1)
        if angular and not (-_PI < step0 <= _PI):
            step0 = _wrap_pi(step0)
        linked = chain[lane] >= 1.0 and dt1 <= max_gap
        if linked:
            n = min(n_int[lane] + 1.0, 2.0**30)
            n_int[lane] = n
            interval[lane] = dt1 if n == 1.0 else interval[lane] + max(k, 1.0 / max(n, 1.0)) * (dt1 - interval[lane])
            if chain[lane] >= 2.0:
                q = dt1 / (t1[lane] - t0[lane])
                d = abs(step1 - step0 * q) / math.sqrt(1.0 + (1.0 + q) ** 2 + q * q)
                if n_d[lane] >= min_d:
                    d = min(d, clip * abs_d[lane])
                nd = min(n_d[lane] + 1.0, 2.0**30)
                n_d[lane] = nd
                abs_d[lane] = abs_d[lane] + max(k, 1.0 / max(nd, 1.0)) * (d - abs_d[lane])
            chain[lane] = min(chain[lane] + 1.0, 2.0)
        else:
            chain[lane] = 1.0
        t0[lane], t1[lane], y0[lane], y1[lane] = t1[lane], t[lane], y1[lane], y[lane]
        dt = interval[lane]
        w = w_cfg[lane]
        if w_ref > 0.0 and w > 0.0 and n_d[lane] >= min_d:
            sig = abs_d[lane] * gauss
            dens = sig * sig * dt
            scale[lane] = w_ref * (density_ref / dens) ** power / w if dens > full[lane] else 1.0
        else:
            scale[lane] = 1.0
        tau_now[lane] = max(tau, tau_samples * dt) if dt > 0.0 else tau
    return took


# numpy's error model: a division by zero gives inf or NaN, as the numpy reference's does, where
# Python's raises ZeroDivisionError; its test before every division keeps LLVM from vectorising a
# lane loop (~7x on the heave kernel, bitwise the same). Stated in each kernel module: numba's
# cache checks only the kernel's own source file.
_JIT = {"cache": True, "error_model": "numpy"}

if AVAILABLE:
    _schedule_lanes = numba.njit(**_JIT)(_schedule_lanes)
    _wrap_pi = numba.njit(**_JIT)(_wrap_pi)
    _clip = numba.njit(**_JIT)(_clip)
    _overlap = numba.njit(**_JIT)(_overlap)
    _fal_half_quarter = numba.njit(**_JIT)(_fal_half_quarter)
    _mix_lanes = numba.njit(**_JIT)(_mix_lanes)
    _health_lanes = numba.njit(**_JIT)(_health_lanes)
    _sign = numba.njit(**_JIT)(_sign)
    _fal = numba.njit(**_JIT)(_fal)
    _fhan = numba.njit(**_JIT)(_fhan)
    _piece_lanes = numba.njit(**_JIT)(_piece_lanes)
    _heading_lanes = numba.njit(**_JIT)(_heading_lanes)
    _surge_lanes = numba.njit(**_JIT)(_surge_lanes)
    _td_lanes = numba.njit(**_JIT)(_td_lanes)
    _predict_lanes = numba.njit(**_JIT)(_predict_lanes)
    _heading_law_lanes = numba.njit(**_JIT)(_heading_law_lanes)
    _all_finite_lanes = numba.njit(**_JIT)(_all_finite_lanes)
    _leg_check_lanes = numba.njit(**_JIT)(_leg_check_lanes)
    _los_angle_parts_lanes = numba.njit(**_JIT)(_los_angle_parts_lanes)
    _los_tail_lanes = numba.njit(**_JIT)(_los_tail_lanes)
    _heading_update_lanes = numba.njit(**_JIT)(_heading_update_lanes)
    _surge_update_lanes = numba.njit(**_JIT)(_surge_update_lanes)
    _depth_td = numba.njit(**_JIT)(_depth_td)
    _predict_into = numba.njit(**_JIT)(_predict_into)
    _depth_law = numba.njit(**_JIT)(_depth_law)
    _depth_state = numba.njit(**_JIT)(_depth_state)
    _depth_thrust = numba.njit(**_JIT)(_depth_thrust)
    _depth_lanes = numba.njit(**_JIT)(_depth_lanes)


_ND = np.ndarray


def _count(*vs) -> int:
    """The lane count of a kernel's inputs: max(np.size(v)), without np.size's Python-level cost
    (~30 calls a step: most of a one-lane step's wrapper time; a loop, half a list and max's)."""
    m = 1
    for v in vs:
        if type(v) is _ND and v.size > m:
            m = v.size
    return m


_B1 = np.dtype(np.bool_)
# (a kernel's returned arrays carry dtype objects of numba's making, equal but not this one: "is"
# first, then ==; a broadcast view of an array already right is ~4 us wasted a call)


def _taking(kernel, states: tuple, y0, slope, t0, end, segments: list, gains: tuple, rest: tuple) -> tuple:
    """``kernel(*states, y0, slope, t0, end, seg_a, seg_b, inputs, rows, lanes, *gains, *rest)`` (a
    catch-up, every argument but ``rest`` an (m,) array) on the lanes whose interval is not empty
    only, gathered side by side; the others keep their estimates (in copies), as they would
    through the kernel's pieces. The pieces' inputs are read where the history keeps them
    (:class:`~autopilot.core.control.input_history.Pieces`), else copied into (K, m) first. 10 000
    lanes through 15 pieces, the heading's: ~0.56 ms all of them, ~0.03 ms when 5 % take a sample."""
    m = t0.shape[0]
    taking = end > t0  # (a NaN time takes none)
    k = int(np.count_nonzero(taking))
    if k == 0:
        return tuple(x.copy() for x in states)
    seg_a, seg_b = _bounds(segments)
    inputs, rows = _input_rows(segments, m)
    if k == m:
        return kernel(*states, y0, slope, t0, end, seg_a, seg_b, inputs, rows, _index(m), *gains, *rest)
    idx = np.flatnonzero(taking)
    got = kernel(
        *(x[idx] for x in (*states, y0, slope, t0, end)),
        seg_a,
        seg_b,
        inputs,
        rows,
        idx,
        *(g[idx] if type(g) is np.ndarray else g for g in gains),
        *rest,
    )
    out = tuple(x.copy() for x in states)
    for x, v in zip(out, got):
        x[idx] = v
    return out


def _input_rows(segments: list, m: int) -> tuple[np.ndarray, np.ndarray]:
    """The pieces' inputs as (inputs (R, m), rows (K,) int64): piece k's of every lane in row
    rows[k]; the history's ring itself when it holds them all, else a (K, m) copy."""
    rows = getattr(segments, "rows", None)
    buf = getattr(segments, "buf", None)
    if rows is not None and buf.shape[1] == m:
        return buf, np.array(rows, np.int64)
    return _inputs(segments, m), np.arange(len(segments), dtype=np.int64)


_INDEX: dict[int, np.ndarray] = {}


def _index(m: int) -> np.ndarray:
    """np.arange(m) (int64), kept: every lane of a batch in its place."""
    a = _INDEX.get(m)
    if a is None:
        _INDEX.clear()
        a = _INDEX[m] = np.arange(m, dtype=np.int64)
    return a


def _bounds(segments: list) -> tuple[np.ndarray, np.ndarray]:
    """The pieces' starts and ends (s), (K,) each."""
    return np.array([s[0] for s in segments], float), np.array([s[1] for s in segments], float)


def _inputs(segments: list, m: int) -> np.ndarray:
    """The pieces' inputs (K, m) (one value: on every lane)."""
    seg_u = np.empty((len(segments), m))
    for k, s in enumerate(segments):
        seg_u[k] = s[2]
    return seg_u


def heading_catch_up(z1, z2, z3, y0, slope, t0, end, segments, beta1, beta2, beta3, b0, delta, n):
    """LaneBackend.heading_catch_up (see core.lanes.backend): (z1, z2, z3) arrays."""
    m = _count(z1, z2, z3, y0, slope, t0, end)
    z1, z2, z3, y0, slope, t0, end = [_lanes(v, m) for v in (z1, z2, z3, y0, slope, t0, end)]
    gains = tuple([one_or_lanes(g, m) for g in (beta1, beta2, beta3, b0)])
    rest = (delta, delta ** (0.5 - 1.0), delta ** (0.25 - 1.0), int(n))
    return _taking(_heading_lanes, (z1, z2, z3), y0, slope, t0, end, segments, gains, rest)


def surge_catch_up(z1, z2, y0, slope, t0, end, segments, beta1, beta2, b0, alpha, delta, n):
    """LaneBackend.surge_catch_up (see core.lanes.backend): (z1, z2) arrays."""
    m = _count(z1, z2, y0, slope, t0, end)
    z1, z2, y0, slope, t0, end = [_lanes(v, m) for v in (z1, z2, y0, slope, t0, end)]
    gains = tuple([one_or_lanes(g, m) for g in (beta1, beta2, b0)])
    rest = (float(alpha), delta, delta ** (alpha - 1.0), int(n))
    return _taking(_surge_lanes, (z1, z2), y0, slope, t0, end, segments, gains, rest)


def heading_update(z1, z2, z3, y_prev, psi, u, h, beta1, beta2, beta3, b0, delta, n, angular=True):
    """LaneBackend.heading_update (see core.lanes.backend): (z1, z2, z3) arrays."""
    m = _count(z1, z2, z3, y_prev, psi, u)
    return _heading_update_lanes(
        *[_lanes(v, m) for v in (z1, z2, z3, y_prev, psi, u)],
        float(h),
        *[one_or_lanes(g, m) for g in (beta1, beta2, beta3, b0)],
        delta,
        delta ** (0.5 - 1.0),
        delta ** (0.25 - 1.0),
        int(n),
        bool(angular),
    )


def surge_update(z1, z2, y_prev, speed, u, h, beta1, beta2, b0, alpha, delta, n):
    """LaneBackend.surge_update (see core.lanes.backend): (z1, z2) arrays."""
    m = _count(z1, z2, y_prev, speed, u)
    return _surge_update_lanes(
        *[_lanes(v, m) for v in (z1, z2, y_prev, speed, u)],
        float(h),
        *[one_or_lanes(g, m) for g in (beta1, beta2, b0)],
        float(alpha),
        delta,
        delta ** (alpha - 1.0),
        int(n),
    )


def predict_chain(x1, x2, accel, b0, t_from, t_to, segments):
    """LaneBackend.predict_chain (see core.lanes.backend): (x1, x2) arrays, x2 None if given None."""
    second = x2 is not None
    m = _count(x1, x2 if second else 0.0, accel, t_from)
    o1, o2 = _predict_lanes(
        _lanes(x1, m),
        _lanes(x2 if second else 0.0, m),
        _lanes(accel, m),
        _lanes(b0, m),
        _lanes(t_from, m),
        float(t_to),
        *_bounds(segments),
        *_input_rows(segments, m),
        second,
    )
    return o1, (o2 if second else None)


def heading_law(psi, r, v1, v2, alpha, z3, ok, k1, k2, tau, b0, decay, angular=True):
    """LaneBackend.heading_law (see core.lanes.backend)."""
    m = _count(psi, r, v1, v2, alpha, z3, ok)
    good = _bools(ok, m)
    return _heading_law_lanes(
        *[_lanes(v, m) for v in (psi, r, v1, v2, alpha, z3)],
        good,
        *[one_or_lanes(g, m) for g in (k1, k2, tau, b0, decay)],
        bool(angular),
    )


def all_finite(xs):
    """LaneBackend.all_finite (see core.lanes.backend): a bool array."""
    m = _count(*xs)
    # one array type for the tuple (numba compiles a kernel per tuple type): the usual tuple, of
    # (m,) float64 arrays, as it is (the checks contiguous_lanes makes, without a call per array)
    for x in xs:
        if not (type(x) is _ND and x.shape == (m,) and (x.dtype is _F8 or x.dtype == _F8) and x.flags.c_contiguous):
            return _all_finite_lanes(tuple(contiguous_lanes(v, m) for v in xs))
    return _all_finite_lanes(xs if type(xs) is tuple else tuple(xs))


_ALL: dict = {}  # (flag, m) -> the (m,) bool array of it (kept writable: numba compiles a kernel
# again for a read-only argument; the kernels only read their inputs)


def _bools(x, m: int) -> np.ndarray:
    """``x`` as the (m,) bool array a kernel takes; one flag for all lanes kept as its array."""
    if type(x) is np.ndarray and x.ndim == 1 and x.shape[0] == m and (x.dtype is _B1 or x.dtype == _B1):
        return x
    if type(x) is bool or type(x) is np.bool_:
        key = (bool(x), m)
        a = _ALL.get(key)
        if a is None:
            if len(_ALL) >= FILLED_MAX:
                _ALL.clear()
            a = _ALL[key] = np.full(m, bool(x))
        return a
    return np.broadcast_to(np.asarray(x, bool), (m,))


def leg_check(x, y, xk, yk, x0, y0, radius, default_radius, complete, switch_passed):
    """LaneBackend.leg_check (see core.lanes.backend)."""
    m = _count(x, y, xk, yk, x0, y0, radius, complete)
    return _leg_check_lanes(
        *[_lanes(v, m) for v in (x, y, xk, yk, x0, y0, radius)],
        float(default_radius),
        _bools(complete, m),
        bool(switch_passed),
    )


def los_angle_parts(d, beta_i, at, delta):
    """LaneBackend.los_angle_parts (see core.lanes.backend)."""
    m = _count(d, beta_i, at)
    return _los_angle_parts_lanes(_lanes(d, m), _lanes(beta_i, m), _lanes(at, m), float(delta))


def los_tail(eps, inside, asin_q, atan_vu, u, beta_i, beta_f, beta_f1, a, order, u0, u1, speed_leg, cruise, complete):
    """LaneBackend.los_tail (see core.lanes.backend)."""
    m = _count(eps, asin_q, atan_vu, u, beta_i, beta_f, beta_f1, speed_leg)
    return _los_tail_lanes(
        _lanes(eps, m),
        _bools(inside, m),
        *[_lanes(v, m) for v in (asin_q, atan_vu, u, beta_i, beta_f, beta_f1, a)],
        int(order),
        float(u0),
        float(u1),
        _lanes(speed_leg, m),
        float(cruise),
        _bools(complete, m),
    )


def td_step(v1, v2, target, r, h0, h, angular, rate_max, rate_min=None):
    """LaneBackend.td_step (see core.lanes.backend): (v1, v2) arrays."""
    m = _count(v1, v2, target)
    if rate_min is not None:
        lo, hi = float(rate_min), float(rate_max)
    else:
        lo, hi = (-float(rate_max), float(rate_max)) if rate_max > 0.0 else (-math.inf, math.inf)
    return _td_lanes(
        _lanes(v1, m), _lanes(v2, m), _lanes(target, m), one_or_lanes(r, m), float(h0), float(h), bool(angular), lo, hi
    )


def mix(tau_u, tau_r, arm, max_thrust, k, reverse_max, astern=1.0):
    """LaneBackend.mix (see core.lanes.backend): (rpm_port, rpm_stbd, thrust_port, thrust_stbd, tau_u, tau_r,
    surge_hi, surge_lo, yaw_hi, yaw_lo) arrays."""
    m = _count(tau_u, tau_r)
    out, flags = np.empty((6, m)), np.empty((4, m), bool)
    _mix_lanes(
        _lanes(tau_u, m),
        _lanes(tau_r, m),
        float(arm),
        float(max_thrust),
        float(k),
        float(reverse_max),
        _lanes(astern, m),
        out,
        flags,
    )
    return (*out, *flags)


def health_update(tp, ts, saturated, alive, limit, sat_limit, started, side, reversals, sq, last, sat_steps, steps):
    """LaneBackend.health_update (see core.lanes.backend): the accumulators updated in place."""
    m = steps.shape[0]
    use = saturated is not None
    sat = _one_or_bools(saturated if use else False, m)
    live = _one_or_bools(alive, m)
    _health_lanes(
        _lanes(tp, m),
        one_or_lanes(ts, m),
        sat,
        use,
        live,
        float(limit),
        float(sat_limit),
        bool(started),
        side,
        reversals,
        sq,
        last,
        sat_steps,
        steps,
    )


def _full_one(w_cfg: float, w_ref: float, density_ref: float, order: int) -> float:
    return full_bandwidth_density(w_cfg, w_ref, density_ref, order) if w_ref > 0.0 and w_cfg > 0.0 else 0.0


_FULL_OF: dict = {}  # (id of a bandwidth a lane, w_ref, density_ref, order) -> (that array, its densities)


def _full(w_cfg, w_ref, density_ref, order, m: int) -> np.ndarray:
    """The density each lane's bandwidth is kept to (nav_stats.full_bandwidth_density), computed
    on floats lane by lane as one vehicle's; an observer's per-lane bandwidth is one array for its
    life, so its densities are computed once."""
    if type(w_cfg) is not np.ndarray:
        return _lanes(_full_one(float(w_cfg), w_ref, density_ref, order), m)
    key = (id(w_cfg), w_ref, density_ref, order)
    held = _FULL_OF.get(key)
    if held is None or held[0] is not w_cfg:
        if len(_FULL_OF) > 64:
            _FULL_OF.clear()
        held = _FULL_OF[key] = (w_cfg, per_lane(lambda w: _full_one(w, w_ref, density_ref, order), w_cfg))
    return held[1]


def channel_schedule(stats, y, t, ok, w_cfg, w_ref, density_ref, order, tau, tau_samples, scale, tau_now):
    """core.navigation.nav_stats.ChannelStats.update on lanes plus the schedule it feeds (bandwidth_scale, and
    tau11's floor: ``tau`` / ``tau_samples`` x interval), the scale and tau arrays updated in place
    in the lanes that took a sample; whether any did."""
    m = _count(y, t)
    stats.materialise(m)
    return _schedule_lanes(
        stats.t1,
        stats.t0,
        stats.y1,
        stats.y0,
        stats.chain,
        stats.n_int,
        stats.n_d,
        stats.interval_s,
        stats.abs_d,
        _lanes(y, m),
        _lanes(t, m),
        _bools(ok, m),
        stats.k,
        float(stats.max_gap_s),
        bool(stats.angular),
        float(stats.min_differences),
        math.sqrt(math.pi / 2.0),
        CLIP,
        _lanes(w_cfg, m),
        float(w_ref),
        float(density_ref),
        1.0 / (2 * order - 1),
        _full(w_cfg, float(w_ref), float(density_ref), order, m),
        float(tau),
        float(tau_samples),
        scale,
        tau_now,
    )


def depth_step(
    target, v1, v2, r, h0, h, rate_min, rate_max, z1, z2, z3, x1, x2, b0, t_from, t, segments, lost, alpha, k1, k2,
    tau, decay, ok, run, max_n, k_rpm,
):  # fmt: skip
    """LaneBackend.depth_step (see core.lanes.backend): f (12, m), b (3, m) arrays."""
    m = _count(target, v1, v2, z1, z2, z3, alpha, t_from)
    f, b = np.empty((12, m)), np.empty((3, m), bool)
    _depth_lanes(
        *[_lanes(x, m) for x in (target, v1, v2)],
        one_or_lanes(r, m),
        float(h0),
        float(h),
        float(rate_min),
        float(rate_max),
        *[_lanes(x, m) for x in (z1, z2, z3, x1, x2)],
        one_or_lanes(b0, m),
        one_or_lanes(t_from, m),
        float(t),
        *_bounds(segments),
        *_input_rows(segments, m),
        _one_or_bools(lost, m),
        _lanes(alpha, m),
        *[one_or_lanes(x, m) for x in (k1, k2, tau, decay)],
        _one_or_bools(ok, m),
        _one_or_bools(run, m),
        float(max_n),
        float(k_rpm),
        f,
        b,
    )
    return f, b


def _one_or_bools(x, m: int):
    """A flag as a kernel with _at takes it: one bool for all lanes, else its (m,) array."""
    return bool(x) if type(x) is bool or np.ndim(x) == 0 else _bools(x, m)


KERNELS = {
    "cos_sin": cos_sin,
    "depth_step": depth_step,
    "heading_catch_up": heading_catch_up,
    "surge_catch_up": surge_catch_up,
    "heading_update": heading_update,
    "surge_update": surge_update,
    "predict_chain": predict_chain,
    "td_step": td_step,
    "mix": mix,
    "health_update": health_update,
    "heading_law": heading_law,
    "all_finite": all_finite,
    "leg_check": leg_check,
    "los_angle_parts": los_angle_parts,
    "los_tail": los_tail,
    "channel_schedule": channel_schedule,
}


def lane_backend() -> LaneBackend:
    """This module's kernels as a lane backend if numba is here, else the numpy reference."""
    return LaneBackend(**KERNELS) if AVAILABLE else REFERENCE
