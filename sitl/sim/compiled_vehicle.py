"""The fast simulator's one vehicle: its DS-ADRC controllers' usual tick compiled, the same numbers.

One vehicle's control step is the core's Python on floats (the vehicle flies it). Half of it is
the two DS-ADRC controllers: per tick the TD, the channel's sample statistics and the observer's
bandwidth schedule, the ESO's substeps, the prediction to the control instant and the law --
some fifty Python-level calls a controller. Here each controller's usual tick is one compiled
call: a sample one tick after the last one taken, every input finite, not late, at most one
piece of input to predict over. It is written out in the core's *float* operation order (the
fmod form of wrap_pi, fal's branches, the statistics' integer counts; no fast-math; every power
to a runtime float exponent, so the process's libm ``pow`` computes it as it does for CPython),
so a run's numbers are the core's to the bit (tests/unit/test_compiled_vehicle.py flies whole
runs both ways). Every other tick -- a late, held or missing sample, a catch-up over several
pieces, coasting, bad input, lanes -- runs the core's own code, which decides
(core.control.ds_adrc: DsAdrcHeading._tick, DsAdrcSurge._tick).

:func:`vehicle_backend` hands these to a one-vehicle pilot as the ``heading_tick`` and
``surge_tick`` fields of a core.lanes.backend.LaneBackend; sitl.sim.closed_loop.simulate (uuv-sim's
one vehicle) uses it. The vehicle and SITL's autopilot fly the reference. Without numba (or with
``UUV_NUMBA=0``) the backend is the reference.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from sitl.plant.compiled_model import AVAILABLE, numba

_PI = math.pi
_TWO_PI = 2.0 * math.pi
# The kernels call only functions of this file and take the core's constants as data: numba's
# disk cache checks a kernel's own source file, not those of what it inlines or freezes, so a
# helper imported from compiled_pilot (its _fhan, _fal) or a constant from nav_stats (CLIP) could
# change there and leave these cached with the old code. Hence the float forms here.


def _wrap(a):
    """core.geometry.angles.wrap_pi on a float (its fmod form, not the arrays' ceil form; numba has
    np.fmod, not math.fmod: fmod is exact, the same remainder)."""
    if -_PI < a <= _PI:
        return a
    w = np.fmod(a + _PI, _TWO_PI)
    if w <= 0.0:
        w += _TWO_PI
    return w - _PI


def _fhan(x1, x2, r, h):
    """core.control.td.fhan on floats."""
    d = r * h
    d0 = h * d
    y = x1 + h * x2
    ay = abs(y)
    a0 = math.sqrt(d * d + 8.0 * r * ay)
    a = x2 + 0.5 * (a0 - d) * ((y > 0.0) - (y < 0.0) + 0.0) if ay > d0 else x2 + y / h
    return -r * ((a > 0.0) - (a < 0.0) + 0.0) if abs(a) > d else -r * a / d


def _td(v1, v2, target, r, h0, h, angular, rate_max):
    """TrackingDifferentiator.step on floats (rate_min None: |v2| <= rate_max if rate_max > 0)."""
    e = v1 - target
    if angular:
        e = _wrap(e)
    fh = _fhan(e, v2, r, h0)
    w1 = v1 + h * v2
    if angular:
        w1 = _wrap(w1)
    w2 = v2 + h * fh
    if rate_max > 0.0:
        lo = -rate_max
        w2 = lo if w2 < lo else rate_max if w2 > rate_max else w2
    return w1, w2


def _stats(y, t, st, angular, k, max_gap, min_d, new_s, clip, cap, two):
    """ChannelStats._update_one (ok) on ``st`` = (t1, t0, y1, y0, chain, n_int, n_d, interval_s,
    abs_d), with ChannelStats.constants(): (took, the new nine); ``two`` is 2.0 (a runtime
    exponent: CPython's (1 + q) ** 2 is libm's pow, not a product)."""
    t1, t0, y1, y0, chain, n_int, n_d, interval, abs_d = st
    if not t > t1 + new_s:
        return False, st
    dt1 = t - t1
    if chain >= 1 and dt1 <= max_gap:
        n = n_int + 1
        if n > cap:
            n = cap
        n_int = n
        if n == 1:
            interval = dt1
        else:
            g = 1.0 / n
            if g < k:
                g = k
            interval += g * (dt1 - interval)
        if chain >= 2:
            step1, step0 = y - y1, y1 - y0
            if angular:
                if not -_PI < step1 <= _PI:
                    step1 = _wrap(step1)
                if not -_PI < step0 <= _PI:
                    step0 = _wrap(step0)
            q = dt1 / (t1 - t0)
            d = abs(step1 - step0 * q) / math.sqrt(1.0 + (1.0 + q) ** two + q * q)
            if n_d >= min_d and d > clip * abs_d:
                d = clip * abs_d
            n = n_d + 1
            if n > cap:
                n = cap
            n_d = n
            g = 1.0 / n
            if g < k:
                g = k
            abs_d = abs_d + g * (d - abs_d)
        chain = 2
    else:
        chain = 1
    return True, (t, t1, y, y1, chain, n_int, n_d, interval, abs_d)


def _scale(n_d, min_d, abs_d, interval, w_cfg, w_ref, density_ref, order, gauss, dead_band):
    """bandwidth_scale(ChannelStats.density, ...) on floats; ``order`` a float from the caller (a
    constant exponent would let the compiler turn a power into products)."""
    sigma = abs_d * gauss if n_d >= min_d else math.nan
    density = sigma * sigma * interval
    if w_ref <= 0.0 or w_cfg <= 0.0:
        return 1.0
    if not density > 0.0:
        return 1.0
    full = density_ref * (w_ref / (dead_band * w_cfg)) ** (2.0 * order - 1.0)
    if not density > full:
        return 1.0
    return w_ref * (density_ref / density) ** (1.0 / (2.0 * order - 1.0)) / w_cfg


def _schedule(y, t_meas, st, angular, c, tau, tau_samples, scale, tau_now):
    """core.control.ds_adrc._schedule on floats (NAV_SCHED; the sample ok): the statistics ``st``
    updated and, on a new sample, the bandwidth scale and tau11's floor tau_samples x interval
    (the surge's tau and tau_samples 0); (st, scale, tau_now). ``c``: a tick's constants, whose
    first seventeen both controllers share (core.control.ds_adrc._tick_common)."""
    if c[3] == 0.0:
        return st, scale, tau_now
    took, st = _stats(y, t_meas, st, angular, c[9], c[10], c[11], c[12], c[13], int(c[14]), c[8])
    if took:
        if c[4] > 0.0:
            scale = _scale(st[6], c[11], st[8], st[7], c[5], c[4], c[6], c[7], c[15], c[16])
        dt = st[7]
        if dt > 0.0:
            x = tau_samples * dt
            tau_now = x if x > tau else tau
        else:
            tau_now = tau
    return st, scale, tau_now


def _fal(e, alpha, delta, lin):
    """core.control.eso.fal on a float (lin = delta ** (alpha - 1))."""
    a = abs(e)
    if a <= delta:
        return e * lin
    p = math.sqrt(a) if alpha == 0.5 else math.sqrt(math.sqrt(a)) if alpha == 0.25 else a**alpha
    return p if e > 0.0 else -p


def _heading_tick(
    psi_ref, psi, r, applied, t, t_meas, h, v1, v2, st, scale, tau_now, z1, z2, z3, y_prev, t_obs, alpha, c
):
    """DsAdrcHeading.step's usual tick (see the module; ``st``: the statistics' nine, as _stats;
    ``c``: its constants, in the order of core.control.ds_adrc.DsAdrcHeading._tick_constants):
    (v1, v2), st, (scale, tau_now, z1, z2, z3, y_prev, t_obs, alpha), (out, s1, s2, u0, ok), new."""
    tau, tau_samples = c[17], c[18]
    beta1, beta2, beta3, b0, delta, lin5, lin25, n = c[19], c[20], c[21], c[22], c[23], c[24], c[25], int(c[26])
    fb_est, k1, k2 = c[27] != 0.0, c[28], c[29]
    nv1, nv2 = _td(v1, v2, psi_ref, c[0], c[1], h, True, c[2])
    st, scale, tau_now = _schedule(psi, t_meas, st, True, c, tau, tau_samples, scale, tau_now)
    # HeadingESO.update at the scheduled gains: the sample one tick after the last
    b1, b2, b3 = beta1 * scale, beta2 * (scale * scale), beta3 * (scale * scale * scale)
    hs = h / n
    dy = _wrap(psi - y_prev) / n
    e1 = y_prev + _wrap(z1 - y_prev)
    e2, e3 = z2, z3
    bu = b0 * applied
    for j in range(n):
        e = e1 - (y_prev + j * dy)
        a = abs(e)
        if a <= delta:
            fe, fe1 = e * lin5, e * lin25
        else:
            p = math.sqrt(a)
            q = math.sqrt(p)
            fe, fe1 = (p, q) if e > 0.0 else (-p, -q)
        e1, e2, e3 = (e1 + hs * (e2 - b1 * e), e2 + hs * (e3 - b2 * fe + bu), e3 - hs * b3 * fe1)
    nz1, nz2, nz3 = _wrap(e1), e2, e3
    # predict_chain to t over the one piece of input (the one just recorded)
    x1, x2 = (nz1, nz2) if fb_est else (psi, r)
    if t_meas < t:
        dt = t - t_meas
        acc = nz3 + b0 * applied
        x1, x2 = x1 + dt * (x2 + 0.5 * acc * dt), x2 + acc * dt
    if fb_est:
        x1 = _wrap(x1)
    decay = math.exp(-h / tau_now)
    s1 = _wrap(x1 - nv1)
    alpha_bar = nv2 - k1 * s1
    alpha_dot = (alpha_bar - alpha) / tau_now
    s2 = x2 - alpha
    u0 = alpha_dot - k2 * s2
    out = (u0 - nz3) / b0
    alpha_new = alpha_bar + (alpha - alpha_bar) * decay
    if not math.isfinite(out):  # keep_good: the controller's state as it was, 0 out
        return (v1, v2), st, (scale, tau_now, z1, z2, z3, y_prev, t_obs, alpha), (0.0, s1, s2, u0, False)
    return (nv1, nv2), st, (scale, tau_now, nz1, nz2, nz3, psi, t_meas, alpha_new), (out, s1, s2, u0, True)


def _surge_tick(
    speed_ref, u, applied, t, t_meas, h, v1, v2, st, scale, tau_now, z1, z2, y_prev, t_obs, has_avg, z2_avg, hold, c
):
    """DsAdrcSurge.step's usual tick (see the module; ``has_avg`` False: no z2_avg yet; ``c``: its
    constants, DsAdrcSurge._tick_constants): (v1, v2), st, (scale, tau_now, z1, z2, y_prev, t_obs,
    z2_avg), (out, s1, u0, ok), new."""
    beta1, beta2, b0, fal_alpha, delta, lin, n = c[17], c[18], c[19], c[20], c[21], c[22], int(c[23])
    fb_est, k1 = c[24] != 0.0, c[25]
    nv1, nv2 = _td(v1, v2, speed_ref, c[0], c[1], h, False, c[2])
    st, scale, tau_now = _schedule(u, t_meas, st, False, c, 0.0, 0.0, scale, tau_now)
    # SurgeESO.update at the scheduled gains
    b1, b2 = beta1 * scale, beta2 * (scale * scale)
    hs = h / n
    dy = (u - y_prev) / n
    e1, e2 = z1, z2
    bu = b0 * applied
    for j in range(n):
        e = e1 - (y_prev + j * dy)
        e1, e2 = e1 + hs * (e2 - b1 * e + bu), e2 - hs * b2 * _fal(e, fal_alpha, delta, lin)
    avg = z2_avg if has_avg else e2
    z2_avg = avg + hold * (e2 - avg)  # the disturbance low-passed, for coasting (DsAdrcSurge.step)
    x1 = e1 if fb_est else u
    if t_meas < t:
        x1 = x1 + (e2 + b0 * applied) * (t - t_meas)
    s1 = x1 - nv1
    u0 = nv2 - k1 * s1
    out = (u0 - e2) / b0
    if not math.isfinite(out):
        return (v1, v2), st, (scale, tau_now, z1, z2, y_prev, t_obs, z2_avg), (0.0, s1, u0, False)
    return (nv1, nv2), st, (scale, tau_now, e1, e2, u, t_meas, z2_avg), (out, s1, u0, True)


def _guidance_tick(x, y, u, v, h, tau, xk, yk, x0, y0, beta_i, radius, speed, complete, beta_f, beta_f1, c):
    """WaypointGuidance.step's usual tick (LOS, no corner paths, the crab measured, the leg kept;
    ``c``: its constants, in the order of core.guidance.los.WaypointGuidance._tick_constants;
    ``radius``, ``speed``: the leg's, NaN for the parameter's): (reached, d, eps, alpha, beta_f,
    beta_f1, psi_d, speed_d). Reached: a new leg, which the caller's own code takes instead."""
    default_radius, switch_passed, delta, u0, u1, filtered, order, cruise, two = (
        c[0],
        c[1] != 0.0,
        c[2],
        c[3],
        c[4],
        c[5] != 0.0,
        c[6],
        c[7],
        c[8],
    )
    radius = radius if radius == radius else default_radius
    d = math.sqrt((xk - x) ** two + (yk - y) ** two)
    near = d < radius
    if switch_passed:
        near = near or (x - xk) * (xk - x0) + (y - yk) * (yk - y0) >= 0.0
    reached = near and not complete
    eps = d * math.sin(_wrap(beta_i - math.atan2(yk - y, xk - x)))
    if abs(eps) <= delta:  # los_angle (eq. 4)
        q = eps / delta
        alpha = math.asin(-1.0 if q < -1.0 else 1.0 if q > 1.0 else q)
    else:
        alpha = 0.5 * math.pi * ((eps > 0.0) - (eps < 0.0) + 0.0)
    w = (u - u0) / (u1 - u0)  # sideslip: atan2(v, u) faded in with u
    beta_now = (0.0 if w < 0.0 else 1.0 if w > 1.0 else w) * math.atan2(v, u if u > 0.0 else 1.0)
    if filtered and order == 2.0:
        a = 1.0 - math.exp(-2.0 * h / tau)
        beta_f1 = beta_f1 + a * _wrap(beta_now - beta_f1)
        beta_f = beta_f + a * _wrap(beta_f1 - beta_f)
    elif filtered:
        beta_f = beta_f + (1.0 - math.exp(-h / tau)) * _wrap(beta_now - beta_f)
    else:
        beta_f = beta_now
    speed = speed if speed == speed else cruise
    psi_d = _wrap(beta_i - alpha - beta_f)
    return reached, d, eps, alpha, beta_f, beta_f1, psi_d, 0.0 if complete else speed


if AVAILABLE:
    _wrap = numba.njit(cache=True)(_wrap)
    _fhan = numba.njit(cache=True)(_fhan)
    _td = numba.njit(cache=True)(_td)
    _stats = numba.njit(cache=True)(_stats)
    _scale = numba.njit(cache=True)(_scale)
    _schedule = numba.njit(cache=True)(_schedule)
    _fal = numba.njit(cache=True)(_fal)
    _heading_tick = numba.njit(cache=True)(_heading_tick)
    _surge_tick = numba.njit(cache=True)(_surge_tick)
    _guidance_tick = numba.njit(cache=True)(_guidance_tick)


def vehicle_backend() -> LaneBackend:
    """The ticks as a backend for one vehicle's pilot if numba is here, else the reference."""
    if not AVAILABLE:
        return REFERENCE
    return LaneBackend(heading_tick=_heading_tick, surge_tick=_surge_tick, guidance_tick=_guidance_tick)
