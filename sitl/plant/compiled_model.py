"""The plant's RK4 step compiled by numba, for N lanes or one vehicle: optional, same numbers.

:func:`sitl.plant.model.rk4_components` is the reference: the hull's eq. 1-2 written once over floats
or numpy arrays. On N lanes numpy evaluates it as ~250 whole-array operations a step (each lane's
state is read and written ~250 times); one compiled loop over the lanes does each lane's step in
registers. With numba installed (``pip install '.[jit]'``) :func:`sitl.plant.model.rk4_step` uses this
module; without it, or with ``UUV_NUMBA=0`` in the environment, the reference runs. Written out
in the reference's operation order (no fast-math, no fused multiply-add), so the two agree to
rounding of the trigonometric functions (~1e-16 relative per step; tests/unit/test_model.py
holds them to 1e-12).

The coefficients are the hull's fields (floats, or (N,) arrays for a perturbed hull per lane),
packed once per hull into an (N, 15) array in the order of ``_COEFFICIENTS``: a lane's 15 side by
side (two cache lines a lane, not 15 rows read at a stride). numba caches the
compiled kernels on disk, read or written at the first call in a process: the only I/O here. The
cache lives outside the checkout, in ``$XDG_CACHE_HOME/uuv-autopilot/numba`` (``~/.cache/...``),
unless ``NUMBA_CACHE_DIR`` says otherwise: a checkout stays as git left it.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

# read by numba when it is imported: the compiled kernels go to the user's cache, not the source tree
os.environ.setdefault(
    "NUMBA_CACHE_DIR", str(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "uuv-autopilot" / "numba")
)

try:
    if os.environ.get("UUV_NUMBA", "1") == "0":
        raise ImportError("UUV_NUMBA=0")
    import numba
except ImportError:  # the numpy reference runs instead
    numba = None

AVAILABLE = numba is not None

_COEFFICIENTS = ("X_u", "X_uu", "Y_v", "Y_vv", "N_r", "N_rr", "Y_r", "N_v", "_c26", "_c62", "m")


def _derivative(u_r, v_r, r, psi, tau_u, tau_r, cur_n, cur_e, k, paper):
    """sitl.plant.model._derivative on floats; k: the packed coefficients of one lane."""
    return _derivative_cs(u_r, v_r, r, math.cos(psi), math.sin(psi), tau_u, tau_r, cur_n, cur_e, k, paper)


def _derivative_cs(u_r, v_r, r, c, s, tau_u, tau_r, cur_n, cur_e, k, paper):
    """:func:`_derivative` with the heading's cos c and sin s given."""
    u_c = cur_n * c + cur_e * s
    v_c = -cur_n * s + cur_e * c
    d11 = k[0] + k[1] * abs(u_r)
    d22 = k[2] + k[3] * abs(v_r)
    d66 = k[4] + k[5] * abs(r)
    a_coef = k[6] - u_r * k[8]
    if paper:
        a_coef = a_coef - k[10] * u_c
    a = a_coef * r - d22 * v_r
    b = (k[7] - u_r * k[9]) * v_r - d66 * r + tau_r
    du = (tau_u - d11 * u_r) * k[11]
    dv = a * k[12] - b * k[13]
    dr = b * k[14] - a * k[13]
    u = u_r + u_c
    v = v_r + v_c
    return du, dv, dr, u * c - v * s, u * s + v * c, r


def _rk4_lane(u_r, v_r, r, x, y, psi, tau_u, tau_r, cur_n, cur_e, h, k, paper):
    """sitl.plant.model.rk4_components for one lane on floats."""
    a1, b1, c1, d1, e1, f1 = _derivative(u_r, v_r, r, psi, tau_u, tau_r, cur_n, cur_e, k, paper)
    hh = 0.5 * h
    a2, b2, c2, d2, e2, f2 = _derivative(
        u_r + hh * a1, v_r + hh * b1, r + hh * c1, psi + hh * f1, tau_u, tau_r, cur_n, cur_e, k, paper
    )
    a3, b3, c3, d3, e3, f3 = _derivative(
        u_r + hh * a2, v_r + hh * b2, r + hh * c2, psi + hh * f2, tau_u, tau_r, cur_n, cur_e, k, paper
    )
    a4, b4, c4, d4, e4, f4 = _derivative(
        u_r + h * a3, v_r + h * b3, r + h * c3, psi + h * f3, tau_u, tau_r, cur_n, cur_e, k, paper
    )
    h6 = h / 6.0
    return (
        u_r + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        v_r + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
        r + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4),
        x + h6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4),
        y + h6 * (e1 + 2.0 * e2 + 2.0 * e3 + e4),
        psi + h6 * (f1 + 2.0 * f2 + 2.0 * f3 + f4),
    )


_RK4_BLOCK = 256  # lanes a pass: the stages' buffers stay in L1


def _rk4_lanes(u_r, v_r, r, x, y, psi, c, s, tau_u, tau_r, cur_n, cur_e, h, k, paper, out):
    """_rk4_lane per lane (cos c and sin s of psi given: the simulator's step has them), a block
    of lanes at a time and stage by stage: a stage's cos and sin in one loop (libm's sincos, a
    call a lane), its arithmetic in another, which vectorises (with the calls in it, it cannot).
    Each lane's operations are _rk4_lane's, in its order: the same numbers."""
    n = out.shape[1]
    hh, h6 = 0.5 * h, h / 6.0
    d = np.empty((4, 6, _RK4_BLOCK))  # the stages' derivatives (du, dv, dr, dx, dy, dpsi)
    cc, ss = np.empty(_RK4_BLOCK), np.empty(_RK4_BLOCK)
    for j0 in range(0, n, _RK4_BLOCK):
        m = min(_RK4_BLOCK, n - j0)
        for i in range(m):  # stage 1, at the heading's given cos and sin
            j = j0 + i
            _stage_into(d, 0, i, u_r[j], v_r[j], r[j], c[j], s[j], tau_u[j], tau_r[j], cur_n[j], cur_e[j], k[j], paper)
        for st in range(1, 4):
            w = hh if st < 3 else h
            for i in range(m):
                p = psi[j0 + i] + w * d[st - 1, 5, i]
                cc[i], ss[i] = math.cos(p), math.sin(p)
            for i in range(m):
                j = j0 + i
                ur, vr, rr = u_r[j] + w * d[st - 1, 0, i], v_r[j] + w * d[st - 1, 1, i], r[j] + w * d[st - 1, 2, i]
                _stage_into(d, st, i, ur, vr, rr, cc[i], ss[i], tau_u[j], tau_r[j], cur_n[j], cur_e[j], k[j], paper)
        for i in range(m):
            j = j0 + i
            out[0, j] = u_r[j] + h6 * (d[0, 0, i] + 2.0 * d[1, 0, i] + 2.0 * d[2, 0, i] + d[3, 0, i])
            out[1, j] = v_r[j] + h6 * (d[0, 1, i] + 2.0 * d[1, 1, i] + 2.0 * d[2, 1, i] + d[3, 1, i])
            out[2, j] = r[j] + h6 * (d[0, 2, i] + 2.0 * d[1, 2, i] + 2.0 * d[2, 2, i] + d[3, 2, i])
            out[3, j] = x[j] + h6 * (d[0, 3, i] + 2.0 * d[1, 3, i] + 2.0 * d[2, 3, i] + d[3, 3, i])
            out[4, j] = y[j] + h6 * (d[0, 4, i] + 2.0 * d[1, 4, i] + 2.0 * d[2, 4, i] + d[3, 4, i])
            out[5, j] = psi[j] + h6 * (d[0, 5, i] + 2.0 * d[1, 5, i] + 2.0 * d[2, 5, i] + d[3, 5, i])


def _stage_into(d, st, i, u_r, v_r, r, c, s, tau_u, tau_r, cur_n, cur_e, k, paper):
    """_derivative_cs of one lane into d[st, :, i]."""
    a, b, e, f, g, o = _derivative_cs(u_r, v_r, r, c, s, tau_u, tau_r, cur_n, cur_e, k, paper)
    d[st, 0, i], d[st, 1, i], d[st, 2, i], d[st, 3, i], d[st, 4, i], d[st, 5, i] = a, b, e, f, g, o


def _cos_sin_lanes(x):
    """(cos x, sin x) per lane: libm's both, as numpy's float64 cos and sin (LLVM pairs the two
    calls into one sincos)."""
    c, s = np.empty(x.shape[0]), np.empty(x.shape[0])
    for j in range(x.shape[0]):
        c[j], s[j] = math.cos(x[j]), math.sin(x[j])
    return c, s


def _thrusters_lanes(cmd_p, cmd_s, rpm_p, rpm_s, lim, decay, mean_w, k, out):
    """sitl.plant.thrusters.ThrusterBank.step per lane: out = (rpm port, rpm stbd, thrust port, thrust stbd)."""
    for j in range(out.shape[1]):
        for i in range(2):
            c = cmd_p[j] if i == 0 else cmd_s[j]
            if c < -lim:  # np.clip (a NaN stays NaN)
                c = -lim
            if c > lim:
                c = lim
            rpm = rpm_p[j] if i == 0 else rpm_s[j]
            mean = c + (rpm - c) * mean_w
            out[i, j] = c + (rpm - c) * decay
            out[2 + i, j] = k * mean * abs(mean)


_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


def _take_samples(hist, steps, h, got, tg, rows, z, sigma, held, bias, walk, lock):
    """NavSensor's sample taking for the lanes ``got`` measured at tg (s): each true row of
    ``rows`` interpolated between the steps in ``hist`` (its _truth_at: clipped to the steps kept,
    the heading the short way round), plus sigma z, into ``held``; the heading (row 2) with bias
    and the lane's walk added and wrapped (wrap_pi's array form); where ``lock`` is False the
    velocity rows (3, 4) are kept. The numpy code's operations in its order: the same numbers.
    Each lane's place between the kept steps first, then a row at a time over the lanes (their
    reads of a row in order, the row's kind decided once: ~2x lane by lane, rows inner)."""
    depth = hist.shape[0]
    lo, hi = steps - depth + 1, steps - 1
    k = got.shape[0]
    ja, jb, w = np.empty(k, np.int64), np.empty(k, np.int64), np.empty(k)
    for i in range(k):
        pos = tg[i] / h
        pos = lo if pos < lo else pos  # np.clip
        pos = hi if pos > hi else pos
        j = math.floor(pos)
        w[i] = pos - j
        ja[i], jb[i] = j % depth, (j + 1) % depth
    for q in range(rows.shape[0]):
        r = rows[q]
        out, sd, zq = held[r], sigma[r], z[q]
        if r == 2:
            for i in range(k):
                lane = got[i]
                a, b = hist[ja[i], r, lane], hist[jb[i], r, lane]
                d = b - a
                m = a + w[i] * (d - _TWO_PI * np.ceil(d * _INV_TWO_PI - 0.5))
                x = m + bias + walk[lane] + sd[lane] * zq[i]
                out[lane] = x - _TWO_PI * np.ceil(x * _INV_TWO_PI - 0.5)
        else:
            every = not (r == 3 or r == 4)  # (the velocity rows are kept where lock is False)
            for i in range(k):
                lane = got[i]
                a, b = hist[ja[i], r, lane], hist[jb[i], r, lane]
                out[lane] = a + w[i] * (b - a) + sd[lane] * zq[i] if every or lock[i] else out[lane]


def _at(x, j):
    """x[j] of a lane array, x itself of one value for all lanes (a numba overload below: a kernel
    typed for either, so a coefficient the same on every lane is not read from memory). This
    module's own, as numba's cache checks only a kernel's file."""
    return x[j] if type(x) is np.ndarray else x


def _vertical_lanes(cmd, rpm, w, z, lim, decay, mean_w, k, nb, z_w, z_ww, m33, h, floor, out):
    """The vertical thruster (sitl.plant.thrusters.VerticalThruster, a symmetric spec) and the
    heave it drives (sitl.plant.heave.heave_step) per lane: out = (rpm, thrust, w, z)."""
    hh, h6 = 0.5 * h, h / 6.0
    for j in range(out.shape[1]):  # selects, not branches: the lanes vectorise (4 divisions a lane)
        c = cmd[j]
        c = -lim if c < -lim else c  # np.clip (a NaN stays NaN)
        c = lim if c > lim else c
        n = rpm[j]
        mean = c + (n - c) * _at(mean_w, j)
        f = k * mean * abs(mean)
        a, b, cz, m = _at(nb, j), _at(z_w, j), _at(z_ww, j), _at(m33, j)
        w0 = w[j]
        k1 = (f - a - (b + cz * abs(w0)) * w0) / m
        w1 = w0 + hh * k1
        k2 = (f - a - (b + cz * abs(w1)) * w1) / m
        w2 = w0 + hh * k2
        k3 = (f - a - (b + cz * abs(w2)) * w2) / m
        w3 = w0 + h * k3
        k4 = (f - a - (b + cz * abs(w3)) * w3) / m
        w_new = w0 + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        z_new = z[j] + h6 * (w0 + 2.0 * w1 + 2.0 * w2 + w3)
        w_new = 0.0 if (z_new <= 0.0) & (w_new < 0.0) else w_new  # at the surface or the seabed it stays
        w_new = 0.0 if (z_new >= floor) & (w_new > 0.0) else w_new
        z_new = 0.0 if z_new < 0.0 else z_new
        z_new = floor if z_new > floor else z_new
        out[0, j], out[1, j], out[2, j], out[3, j] = c + (n - c) * _at(decay, j), f, w_new, z_new


# numpy's error model: a division by zero gives inf or NaN, as the numpy reference's does, where
# Python's raises ZeroDivisionError; its test before every division keeps LLVM from vectorising a
# lane loop (~7x on the heave kernel, bitwise the same). Stated in each kernel module: numba's
# cache checks only the kernel's own source file.
_JIT = {"cache": True, "error_model": "numpy"}


def _normals_kept(rng, n, lanes, out):
    """rng.standard_normal((rows, n))[:, lanes] into ``out`` (rows, len(lanes)), ``lanes``
    ascending: every normal of the (rows, n) draw taken in its order (numba's Generator is a port
    of numpy's ziggurat on the same bit generator: the same values, the state left the same), only
    those of ``lanes`` kept."""
    rows, k = out.shape
    for s in range(rows):
        p = 0
        for j in range(n):
            z = rng.standard_normal()
            if p < k:  # (written, and kept once lane j is the next wanted: no branch on the lanes)
                out[s, p] = z
                p += lanes[p] == j


if AVAILABLE:
    import numba.extending

    @numba.extending.overload(_at, inline="always")
    def _at_typed(x, j):
        if isinstance(x, numba.types.Array):
            return lambda x, j: x[j]
        return lambda x, j: x

    _vertical_lanes = numba.njit(**_JIT)(_vertical_lanes)
    _take_samples = numba.njit(**_JIT)(_take_samples)
    _normals_kept = numba.njit(**_JIT)(_normals_kept)
    _thrusters_lanes = numba.njit(**_JIT)(_thrusters_lanes)
    _derivative_cs = numba.njit(**_JIT)(_derivative_cs)
    _stage_into = numba.njit(**_JIT)(_stage_into)
    _derivative = numba.njit(**_JIT)(_derivative)
    _rk4_lane = numba.njit(**_JIT)(_rk4_lane)
    _cos_sin_lanes = numba.njit(**_JIT)(_cos_sin_lanes)
    _rk4_lanes = numba.njit(**_JIT)(_rk4_lanes)


_F8 = np.dtype(np.float64)
_FILLED: dict = {}  # (a scalar, m) -> the (m,) array of it: the kernels only read their inputs
FILLED_MAX = 64  # arrays kept (the gains of a step are ~30; a value new every step churns them)


def lane_array(x, m: int) -> np.ndarray:
    """``x`` as the (m,) float64 array a lane kernel takes. A scalar is filled into an array, not
    broadcast to a view: np.broadcast_to is ~4 us of Python a call, and a kernel handed a stride-0
    view compiles for any layout and no longer vectorises its lane loop. A gain or a coefficient
    is the same scalar every step: its array is filled once and kept (zero is not kept, as -0.0
    and 0.0 are one key). (A kernel's own returned arrays carry dtype objects of numba's making,
    equal to numpy's but not the same object: "is" first, then ==.)"""
    if type(x) is np.ndarray and x.ndim == 1 and x.shape[0] == m and (x.dtype is _F8 or x.dtype == _F8):
        return x
    if type(x) is float or type(x) is np.float64 or type(x) is bool or type(x) is int:
        key = (x, m)
        a = _FILLED.get(key) if x != 0.0 else None
        if a is None:
            a = np.empty(m)
            a.fill(x)  # (the same float64 values the broadcast gives)
            if x != 0.0:
                if len(_FILLED) >= FILLED_MAX:
                    _FILLED.clear()
                _FILLED[key] = a
        return a
    return np.broadcast_to(np.asarray(x, float), (m,))


def contiguous_lanes(v, n: int) -> np.ndarray:
    """``v`` as a C-contiguous (n,) float64 array, the one layout the lane kernels compile for
    (numba compiles a kernel again for another): a scalar's kept array (lane_array), an array as
    it is or copied."""
    if type(v) is np.ndarray and v.shape == (n,) and (v.dtype is _F8 or v.dtype == _F8) and v.flags.c_contiguous:
        return v
    if type(v) is float or type(v) is np.float64 or type(v) is bool or type(v) is int:
        return lane_array(v, n)
    return np.ascontiguousarray(np.broadcast_to(np.asarray(v, float), (n,)))


def one_or_lanes(v, n: int):
    """A gain or coefficient as a kernel reading it through _at takes it: one float where it is
    one value for all lanes, else its (n,) array (contiguous_lanes)."""
    return float(v) if type(v) is float or type(v) is int or np.ndim(v) == 0 else contiguous_lanes(v, n)


def pack(hull, n: int) -> np.ndarray:
    """The hull's coefficients for n lanes, (n, 15): the fields of _COEFFICIENTS, then 1/m11 and
    the three ratios of eq. 2's determinant (Hull._k)."""
    inv_m11, m66_det, m26_det, m22_det = hull._k
    rows = [getattr(hull, name) for name in _COEFFICIENTS] + [inv_m11, m66_det, m26_det, m22_det]
    return np.ascontiguousarray(np.array([np.broadcast_to(np.asarray(v, float), (n,)) for v in rows]).T)


def cos_sin(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos x, sin x) of an (N,) array in one compiled loop: np.cos's and np.sin's bits at ~0.6 of
    their two passes (core.lanes.backend's ``cos_sin``)."""
    return _cos_sin_lanes(contiguous_lanes(x, x.shape[0]))


def rk4_lanes(coefficients: np.ndarray, paper: bool, s: tuple, tau_u, tau_r, cur_n, cur_e, h: float, cs=None) -> tuple:
    """One RK4 step of N lanes (``s``: 6 arrays (N,), inputs arrays or floats); the new state.
    ``cs``: (cos, sin) of s's heading, when the caller has them (one sincos a lane fewer)."""
    n = coefficients.shape[0]
    psi = contiguous_lanes(s[5], n)
    c, sn = _cos_sin_lanes(psi) if cs is None else (contiguous_lanes(cs[0], n), contiguous_lanes(cs[1], n))
    lanes = [contiguous_lanes(v, n) for v in s[:5]]
    inputs = [contiguous_lanes(v, n) for v in (tau_u, tau_r, cur_n, cur_e)]
    out = np.empty((6, n))
    _rk4_lanes(*lanes, psi, c, sn, *inputs, float(h), coefficients, bool(paper), out)
    return tuple(out)


def thrusters_lanes(cmd_port, cmd_stbd, rpm_port, rpm_stbd, lim: float, decay: float, mean_w: float, k: float):
    """One step of N lanes' thrusters (sitl.plant.thrusters): (rpm port, rpm stbd, thrust port, thrust stbd)."""
    n = len(rpm_port)
    lanes = [contiguous_lanes(v, n) for v in (cmd_port, cmd_stbd, rpm_port, rpm_stbd)]
    out = np.empty((4, n))
    _thrusters_lanes(*lanes, float(lim), float(decay), float(mean_w), float(k), out)
    return tuple(out)


def vertical_lanes(cmd, rpm, w, z, lim: float, decay, mean_w, k: float, heave, h: float, floor: float) -> tuple:
    """One step of N lanes' vertical thruster and heave: (rpm, thrust N, w, z). ``decay``,
    ``mean_w``: the lag's weights per lane, as sitl.plant.thrusters.motor_step forms them;
    ``heave``: a core.model.heave.Heave, floats or (N,) arrays."""
    n = len(rpm)
    lanes = [contiguous_lanes(v, n) for v in (cmd, rpm, w, z)]
    coefficients = [one_or_lanes(v, n) for v in (decay, mean_w, heave.net_buoyancy_n, heave.Z_w, heave.Z_ww, heave.m33)]
    out = np.empty((4, n))
    _vertical_lanes(*lanes, float(lim), *coefficients[:2], float(k), *coefficients[2:], float(h), float(floor), out)
    return tuple(out)


def rk4_one(
    coefficients: np.ndarray, paper: bool, s: tuple, tau_u: float, tau_r: float, cur_n: float, cur_e: float, h: float
) -> tuple:
    """One RK4 step of one vehicle on floats (``coefficients``: pack(hull, 1)[0])."""
    return _rk4_lane(*s, tau_u, tau_r, cur_n, cur_e, h, coefficients, paper)


def normals_kept(rng: np.random.Generator, rows: int, n: int, lanes: np.ndarray) -> np.ndarray:
    """``rng.standard_normal((rows, n))[:, lanes]`` (``lanes`` ascending, as np.flatnonzero
    gives them), the generator advanced as by that draw: the same values at ~1/3 the cost (numpy
    draws each normal through a call of its bit generator; here the loop is compiled), and only
    the lanes' written."""
    out = np.empty((rows, len(lanes)))
    _normals_kept(rng, int(n), np.ascontiguousarray(lanes, np.int64), out)
    return out


def take_samples(hist, steps, h, got, tg, rows, z, sigma, held, bias, walk, lock) -> None:
    """_take_samples (see there): ``held`` (6, N) updated in place; lock None: every lane's."""
    _take_samples(
        hist, int(steps), float(h), got, np.ascontiguousarray(tg, float), rows, np.ascontiguousarray(z, float),
        sigma, held, float(bias), walk, np.ones(len(got), bool) if lock is None else lock,
    )  # fmt: skip
