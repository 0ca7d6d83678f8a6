"""Extended state observers with Han's fal (paper eq. 14-15).

The observers estimate the plant's states and its *total disturbance* (everything in the
derivative of the last state that is not b0*u). The paper integrates eq. 14 by forward Euler
at h = 0.02 s. Linearised in fal's linear band, the heading ESO's poles are about
-90 and -4.9 +/- 6.2j (1/s); forward Euler maps -90 to 1 - 90 h, which at h = 0.02 is -0.80
where any extra loop gain (b0 below the true input gain, as with the paper's printed b10) or
the sublinear fal outside its band pushes it to the unit circle and beyond. So each 50 Hz tick runs ``substeps`` Euler
steps of h/substeps (default 4: the fast pole maps
to 0.55) over the interval the input was applied, from the previous sample to this one, with the
measurement interpolated linearly between the two samples: every substep compares z1 with the
measurement at the *same* instant. (Holding the new sample over all substeps would compare
z1(t + j h/n) with y(t) and bias z3 in proportion to the rate.) The estimates thus belong to the
latest sample's time; with one substep this is exactly the paper's eq. 14, one tick later.
``discrete_matrix`` gives the linearised update for a direct stability test.

Timed use (``NAV_PRED`` = 1, real navigation): ``correct(y, t_meas, inputs)`` assimilates a
sample at its *measurement* instant. The observer lives at the time of the last sample it took:
it integrates from there to t_meas with the inputs really applied in between (an
:class:`~.input_history.InputHistory`), ``substeps`` Euler steps per tick's piece, against the
measurement interpolated between the two samples -- the same scheme as above over the true
sample interval, so a late sample is compared with the estimate *of its own instant* and the
latency never enters the observer's loop. A held sample (no newer time) is not assimilated
again. ``predict_chain`` then carries a measured state forward to the control instant with the
estimated disturbance and the inputs applied since (the ESO's own model).
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core.control.input_history import InputHistory
from autopilot.core.geometry.angles import wrap_pi
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import (
    Value,
    clip,
    maximum,
    minimum,
    on_lanes,
    per_lane,
    sign,
    sqrt,
    where,
)

_NEW_S = 1e-9  # a sample must be this much newer than the last one taken to count as new


def _span(t_from: Value, t_to: Value) -> tuple[float, float]:
    lo = t_from if type(t_from) is float else float(np.min(t_from))
    return lo, (t_to if type(t_to) is float else float(np.max(t_to)))


def any_true(x) -> bool:
    return x if type(x) is bool else np.count_nonzero(x) > 0  # (a third of np.any's Python)


def _slope_and_end(new: Value, dy: Value, t_meas: Value, t0: Value) -> tuple[Value, Value]:
    """Rate of the measurement between the previous sample (t0) and this one, and the new
    observer time (lanes without a new sample: rate 0, time unchanged)."""
    if new is True:  # one vehicle (floats)
        return dy / (t_meas - t0), t_meas
    return where(new, dy, 0.0) / where(new, t_meas - t0, 1.0), where(new, t_meas, t0)


def _pieces(t0: Value, end: Value, scalar: bool, inputs: InputHistory, n: int):
    """(lanes, time since t0, substep length, input) of each piece of constant input from t0 to
    end (s), to be integrated in n substeps, so every substep sees the input that really acted.
    One vehicle: lanes is None. Lanes: only the lanes the piece overlaps (indices; a lane outside
    it would take substeps of zero length, which leave its estimates exactly as they are)."""
    lo, hi = _span(t0, end)
    for a, b, u in inputs.segments(lo, hi):
        if scalar:
            start = max(a, t0)
            yield None, start - t0, (min(b, end) - start) / n, u
            continue
        start = np.maximum(a, t0)
        length = np.minimum(b, end) - start
        start, length = np.broadcast_arrays(start, length)
        lanes = np.flatnonzero(length > 0.0)
        if lanes.size:
            since = start[lanes] - (t0[lanes] if np.ndim(t0) else t0)
            yield lanes, since, length[lanes] / n, u[lanes] if np.ndim(u) else u


def _catch_up(
    piece,
    z: tuple,
    y0: Value,
    slope: Value,
    new: Value,
    t0: Value,
    end: Value,
    inputs: InputHistory,
    n: int,
    compiled=None,
    gains: tuple = (),
) -> tuple:
    """The estimates ``z`` integrated from t0 to end by ``piece(z, y0, slope, since, hs, u)`` over
    each piece of constant input; lanes: each piece on the lanes it overlaps only, written into
    private copies (the old arrays may still be held, e.g. for keep_good), or all of it by
    ``compiled(*z, y0, slope, t0, end, segments, *gains, n)`` (a core.lanes.backend slot) if given,
    gains one value or one a lane (the kernel takes each lane through the pieces it overlaps)."""
    if type(z[0]) is float or np.ndim(z[0]) == 0:  # (np.ndim of a float: ~1.5 us, a dozen a step)
        compiled = None
    if compiled is None and (type(new) is bool or np.ndim(new) == 0):  # one vehicle (its flag may be a
        for _, since, hs, u in _pieces(t0, end, True, inputs, n):  # numpy bool), or lanes of one sample
            z = piece(z, y0, slope, since, hs, u, gains)  # time on numpy's code
        return z
    lanewise = any(np.ndim(g) for g in gains)  # gains scheduled or configured lane by lane
    if compiled is not None:
        return compiled(*z, y0, slope, t0, end, inputs.segments(*_span(t0, end)), *gains, n)
    m = len(new)
    z = tuple(np.array(np.broadcast_to(a, (m,)), float) for a in z)
    y0, slope = np.broadcast_to(y0, (m,)), np.broadcast_to(slope, (m,))
    for lanes, since, hs, u in _pieces(t0, end, False, inputs, n):
        g = tuple(x[lanes] if np.ndim(x) else x for x in gains) if lanewise else gains
        for a, v in zip(z, piece(tuple(a[lanes] for a in z), y0[lanes], slope[lanes], since, hs, u, g)):
            a[lanes] = v
    return z


def predict_chain(
    x1: Value,
    x2: Value | None,
    accel: Value,
    b0: float,
    t_from: Value,
    t_to: float,
    inputs: InputHistory,
    lanes: LaneBackend = REFERENCE,
) -> tuple[Value, Value | None]:
    """Carry x1 (and its rate x2, for a second-order chain) from t_from to t_to (s): the highest
    derivative is ``accel + b0 u`` with u the inputs applied over the interval (piecewise constant)."""
    scalar = type(t_from) is float
    if scalar and t_from >= t_to:  # nothing to carry (a sample of this very instant)
        return x1, x2
    lo, hi = _span(t_from, t_to)
    if lanes.predict_chain is not None and (on_lanes(t_from) or on_lanes(x1)):  # lanes, compiled
        return lanes.predict_chain(x1, x2, accel, b0, t_from, t_to, inputs.segments(lo, hi))
    for a, b, u in inputs.segments(lo, hi):
        dt = (min(b, t_to) - max(a, t_from)) if scalar else clip(minimum(b, t_to) - maximum(a, t_from), 0.0, np.inf)
        acc = accel + b0 * u
        if x2 is None:
            x1 = x1 + acc * dt
        else:
            x1 = x1 + dt * (x2 + 0.5 * acc * dt)
            x2 = x2 + acc * dt
    return x1, x2


def heading_gains(w: float, delta: float) -> tuple[float, float, float]:
    """(beta11, beta12, beta13) of the heading ESO placed at bandwidth ``w`` (rad/s) in fal's
    linear band |e| <= ``delta``: 3w, 3w^2 delta^0.5, w^3 delta^0.75 (docs/method.md)."""
    return 3.0 * w, 3.0 * w * w * delta**0.5, w**3 * delta**0.75


def surge_gains(w: float, delta: float) -> tuple[float, float]:
    """(beta21, beta22) of the surge ESO at bandwidth ``w`` (rad/s): 2w, w^2 delta^0.5."""
    return 2.0 * w, w * w * delta**0.5


def fal_half_quarter(e: float, delta: float, lin5: float, lin25: float) -> tuple[float, float]:
    """(fal(e, 0.5, delta), fal(e, 0.25, delta)) on one float, the heading observer's pair: the
    fourth root taken from the square root (the same numbers); lin5, lin25 = delta ** -0.5,
    delta ** -0.75 (fal's linear slopes, computed once a tick)."""
    a = abs(e)
    if a <= delta:
        return e * lin5, e * lin25
    p = math.sqrt(a)
    q = math.sqrt(p)
    return (p, q) if e > 0.0 else (-p, -q)


def fal(e: Value, alpha: float, delta: float, linear: float | None = None) -> Value:
    """Han's fal (eq. 15): |e|^alpha sign(e), linear e/delta^(1-alpha) inside |e| <= delta
    (``linear``: delta ** (alpha - 1), if the caller keeps it)."""
    if linear is None:
        linear = delta ** (alpha - 1.0)
    if type(e) is float:  # one vehicle: the observers' inner loop, kept free of numpy calls
        a = abs(e)
        if a <= delta:
            return e * linear
        p = math.sqrt(a) if alpha == 0.5 else math.sqrt(math.sqrt(a)) if alpha == 0.25 else a**alpha
        return p if e > 0.0 else -p
    a = abs(e)
    if alpha == 0.5:
        p = sqrt(a)
    elif alpha == 0.25:
        p = sqrt(sqrt(a))
    else:
        p = a**alpha
    return where(a <= delta, e * linear, p * sign(e))


def _same(x: Value) -> Value:
    return x


class HeadingESO:
    """Third-order ESO (eq. 14): z1 ~ psi (rad), z2 ~ r (rad/s), z3 ~ total disturbance (rad/s^2).

    ``angular=False`` makes it the same observer of a quantity that is not an angle (depth, m):
    nothing is wrapped (the depth loop, core.control.depth)."""

    __slots__ = (
        "beta1",
        "beta2",
        "beta3",
        "b0",
        "delta",
        "substeps",
        "z1",
        "z2",
        "z3",
        "y_prev",
        "t_obs",
        "scale",
        "lanes",
        "wrap",
        "angular",
        "bandwidth",
        "lin5",
        "lin25",
    )

    def __init__(
        self,
        beta1: float,
        beta2: float,
        beta3: float,
        b0: float,
        delta: float,
        substeps: int = 4,
        lanes: LaneBackend = REFERENCE,
        angular: bool = True,
    ):
        self.lanes = lanes
        self.wrap = wrap_pi if angular else _same
        self.angular = angular
        self.beta1, self.beta2, self.beta3 = beta1, beta2, beta3
        self.b0, self.delta, self.substeps = b0, delta, int(substeps)
        self.lin5, self.lin25 = delta ** (0.5 - 1.0), delta ** (0.25 - 1.0)  # fal's linear slopes (one vehicle's)
        # the configured gains' bandwidth (rad/s): the cube root of the linearised beta3 (the poles' product)
        self.bandwidth: Value = per_lane(lambda b3: (b3 / delta**0.75) ** (1.0 / 3.0), beta3)
        self.scale: Value = 1.0  # on the bandwidth: the gains used are beta1 s, beta2 s^2, beta3 s^3
        self.z1: Value = 0.0
        self.z2: Value = 0.0
        self.z3: Value = 0.0
        self.y_prev: Value = 0.0  # previous heading sample (rad)
        self.t_obs: Value = 0.0  # its measurement time (s; timed use)

    def reset(self, psi: Value, r: Value = 0.0, disturbance: Value = 0.0, t: Value = 0.0) -> None:
        self.z1, self.z2, self.z3 = psi, r, disturbance
        self.y_prev = psi
        self.t_obs = t

    def gains(self) -> tuple:
        """(beta1, beta2, beta3) at the current bandwidth scale."""
        s = self.scale
        if type(s) is float and s == 1.0:
            return self.beta1, self.beta2, self.beta3
        return self.beta1 * s, self.beta2 * (s * s), self.beta3 * (s * s * s)

    def correct(self, psi: Value, t_meas: Value, inputs: InputHistory, ok: Value = True) -> None:
        """Assimilate heading ``psi`` (rad) measured at ``t_meas`` (s), if newer than the last sample and ``ok``."""
        t0 = self.t_obs
        new = (t_meas > t0 + _NEW_S) & ok
        if not any_true(new):
            return
        y0 = self.y_prev
        wrap = self.wrap
        slope, end = _slope_and_end(new, wrap(psi - y0), t_meas, t0)  # rad/s between the two samples
        z1, z2, z3 = _catch_up(
            self._piece,
            (y0 + wrap(self.z1 - y0), self.z2, self.z3),
            y0,
            slope,
            new,
            t0,
            end,
            inputs,
            self.substeps,
            self.lanes.heading_catch_up,
            (*self.gains(), self.b0, self.delta),
        )
        self.z1, self.z2, self.z3 = wrap(z1), z2, z3
        self.y_prev = psi if new is True else where(new, psi, y0)
        self.t_obs = end

    def _piece(self, z, y0, slope, since, hs, u, gains):
        """The Euler substeps of (z1, z2, z3) over one piece of constant input u (N m), the
        measurement y0 + slope * (time since the previous sample); ``gains`` (beta1, beta2, beta3, b0, delta)."""
        z1, z2, z3 = z
        b1, b2, b3, b0, delta = gains
        bu, hb3 = b0 * u, hs * b3  # the same every substep (lanes: one array each, not four)
        one = type(z1) is float and type(y0) is float and type(slope) is float
        lin5, lin25 = self.lin5, self.lin25
        for j in range(self.substeps):
            e = z1 - (y0 + slope * (since + j * hs))
            fe, fe1 = fal_half_quarter(e, delta, lin5, lin25) if one else (fal(e, 0.5, delta), fal(e, 0.25, delta))
            z1, z2, z3 = (z1 + hs * (z2 - b1 * e), z2 + hs * (z3 - b2 * fe + bu), z3 - hb3 * fe1)
        return z1, z2, z3

    def coast(self, t: float, inputs: InputHistory, lanes: Value = True) -> None:
        """Without samples: carry the estimate open-loop to t (s) in ``lanes``; the next sample is
        then compared with this estimate rather than with a sample from before the gap."""
        z1, z2 = predict_chain(self.z1, self.z2, self.z3, self.b0, self.t_obs, t, inputs, self.lanes)
        self.z1, self.z2 = where(lanes, self.wrap(z1), self.z1), where(lanes, z2, self.z2)
        self.y_prev, self.t_obs = where(lanes, self.z1, self.y_prev), where(lanes, t, self.t_obs)

    def update(self, psi: Value, u: Value, h: float) -> None:
        """Assimilate heading ``psi`` (rad); ``u`` (N m) was applied since the previous sample."""
        b1, b2, b3 = self.gains()
        if self.lanes.heading_update is not None and on_lanes(self.z1):  # lanes, compiled
            z, y, delta, n = (self.z1, self.z2, self.z3), self.y_prev, self.delta, self.substeps
            self.z1, self.z2, self.z3 = self.lanes.heading_update(
                *z, y, psi, u, h, b1, b2, b3, self.b0, delta, n, self.angular
            )
            self.y_prev = psi
            return
        n = self.substeps
        hs = h / n
        y0 = self.y_prev
        wrap = self.wrap
        dy = wrap(psi - y0) / n  # per substep; within one tick psi moves far less than pi
        z1 = y0 + wrap(self.z1 - y0)  # unwrapped next to the samples
        z2, z3 = self.z2, self.z3
        bu = self.b0 * u
        delta, lin5, lin25 = self.delta, self.lin5, self.lin25
        one = type(z1) is float and type(dy) is float and type(bu) is float  # one vehicle: no numpy
        for j in range(n):
            e = z1 - (y0 + j * dy)
            fe, fe1 = fal_half_quarter(e, delta, lin5, lin25) if one else (fal(e, 0.5, delta), fal(e, 0.25, delta))
            z1, z2, z3 = (z1 + hs * (z2 - b1 * e), z2 + hs * (z3 - b2 * fe + bu), z3 - hs * b3 * fe1)
        self.z1, self.z2, self.z3 = wrap(z1), z2, z3
        self.y_prev = psi

    def discrete_matrix(self, h: float) -> np.ndarray:
        """Linearised (|e| <= delta) observer-error update e(k+1) = M e(k) over one control step (the
        gains at the current scale, one vehicle)."""
        b1, b2, b3 = self.gains()
        g2 = b2 / self.delta**0.5
        g3 = b3 / self.delta**0.75
        hs = h / self.substeps
        a = np.array([[-b1, 1.0, 0.0], [-g2, 0.0, 1.0], [-g3, 0.0, 0.0]])
        return np.linalg.matrix_power(np.eye(3) + hs * a, self.substeps)


class SurgeESO:
    """Second-order ESO for eq. 33: z1 ~ surge speed (m/s), z2 ~ total disturbance (m/s^2)."""

    __slots__ = (
        "beta1",
        "beta2",
        "b0",
        "alpha",
        "delta",
        "substeps",
        "z1",
        "z2",
        "y_prev",
        "t_obs",
        "scale",
        "lanes",
        "bandwidth",
        "lin",
    )

    def __init__(
        self,
        beta1: float,
        beta2: float,
        b0: float,
        alpha: float,
        delta: float,
        substeps: int = 4,
        lanes: LaneBackend = REFERENCE,
    ):
        self.lanes = lanes
        self.beta1, self.beta2, self.b0 = beta1, beta2, b0
        self.alpha, self.delta, self.substeps = alpha, delta, int(substeps)
        self.lin = delta ** (alpha - 1.0)  # fal's linear slope (one vehicle's)
        # the configured gains' bandwidth (rad/s): the square root of the linearised beta2
        self.bandwidth: Value = per_lane(lambda b2: math.sqrt(b2 / delta ** (1.0 - alpha)), beta2)
        self.scale: Value = 1.0  # on the bandwidth: the gains used are beta1 s, beta2 s^2
        self.z1: Value = 0.0
        self.z2: Value = 0.0
        self.y_prev: Value = 0.0  # previous speed sample (m/s)
        self.t_obs: Value = 0.0  # its measurement time (s; timed use)

    def reset(self, u: Value, disturbance: Value = 0.0, t: Value = 0.0) -> None:
        self.z1, self.z2 = u, disturbance
        self.y_prev = u
        self.t_obs = t

    def gains(self) -> tuple:
        """(beta1, beta2) at the current bandwidth scale."""
        s = self.scale
        if type(s) is float and s == 1.0:
            return self.beta1, self.beta2
        return self.beta1 * s, self.beta2 * (s * s)

    def correct(self, speed: Value, t_meas: Value, inputs: InputHistory, ok: Value = True) -> None:
        """Assimilate ``speed`` (m/s) measured at ``t_meas`` (s), if newer and ``ok`` (bottom lock)."""
        t0 = self.t_obs
        new = (t_meas > t0 + _NEW_S) & ok
        if not any_true(new):
            return
        y0 = self.y_prev
        slope, end = _slope_and_end(new, speed - y0, t_meas, t0)
        gains = (*self.gains(), self.b0, self.alpha, self.delta)
        self.z1, self.z2 = _catch_up(
            self._piece,
            (self.z1, self.z2),
            y0,
            slope,
            new,
            t0,
            end,
            inputs,
            self.substeps,
            self.lanes.surge_catch_up,
            gains,
        )
        self.y_prev = speed if new is True else where(new, speed, y0)
        self.t_obs = end

    def _piece(self, z, y0, slope, since, hs, u, gains):
        """The Euler substeps of (z1, z2) over one piece of constant force u (N); ``gains``
        (beta1, beta2, b0, alpha, delta)."""
        z1, z2 = z
        b1, b2, b0, alpha, delta = gains
        bu, hb2 = b0 * u, hs * b2  # the same every substep
        for j in range(self.substeps):
            e = z1 - (y0 + slope * (since + j * hs))
            z1, z2 = (z1 + hs * (z2 - b1 * e + bu), z2 - hb2 * fal(e, alpha, delta))
        return z1, z2

    def coast(self, t: float, inputs: InputHistory, lanes: Value = True) -> None:
        """As :meth:`HeadingESO.coast`: the estimate carried open-loop to t (s) in ``lanes``."""
        z1, _ = predict_chain(self.z1, None, self.z2, self.b0, self.t_obs, t, inputs, self.lanes)
        self.z1 = where(lanes, z1, self.z1)
        self.y_prev, self.t_obs = where(lanes, self.z1, self.y_prev), where(lanes, t, self.t_obs)

    def update(self, speed: Value, u: Value, h: float) -> None:
        """Assimilate measured ``speed`` (m/s); force ``u`` (N) was applied since the previous sample."""
        b1, b2 = self.gains()
        if self.lanes.surge_update is not None and on_lanes(self.z1):  # lanes, compiled
            self.z1, self.z2 = self.lanes.surge_update(
                self.z1, self.z2, self.y_prev, speed, u, h, b1, b2, self.b0, self.alpha, self.delta, self.substeps
            )
            self.y_prev = speed
            return
        n = self.substeps
        hs = h / n
        y0 = self.y_prev
        dy = (speed - y0) / n
        z1, z2 = self.z1, self.z2
        bu = self.b0 * u
        alpha, delta = self.alpha, self.delta
        for j in range(n):
            e = z1 - (y0 + j * dy)
            z1, z2 = z1 + hs * (z2 - b1 * e + bu), z2 - hs * b2 * fal(e, alpha, delta, self.lin)
        self.z1, self.z2 = z1, z2
        self.y_prev = speed
