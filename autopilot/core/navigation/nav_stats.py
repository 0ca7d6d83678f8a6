"""What one nav channel's samples are like, measured from the samples themselves: interval and noise. Pure.

An observer is only as fast as its samples can support: faster, it passes their noise to the
thrusters. :class:`ChannelStats` measures, per channel (heading; surge speed), the interval
between new samples and their noise, so the observers can be scheduled by them
(:func:`bandwidth_scale`).

Noise from the second divided difference of three successive samples, y0, y1, y2 at t0 < t1 <
t2: d = (y2 - y1) - (y1 - y0) (t2 - t1) / (t1 - t0). For a signal smooth over two intervals the
signal's part is its second derivative x interval^2 (a heading turning at 0.1 rad/s^2 sampled at
5 Hz: 0.004 rad), while white noise of sigma gives d a variance sigma^2 (1 + (1 + q)^2 + q^2),
q = (t2 - t1) / (t1 - t0) (6 sigma^2 at equal intervals). The mean of |d| is followed with a
time constant of ``window`` samples and turned into sigma as for a Gaussian (E|d| = sigma_d
sqrt(2/pi)), each |d| counting at most CLIP times the mean so far (a start from rest or a
turn's onset is the signal stepping, not noise). The interval is followed the same way. Angles
are differenced wrapped.

Floats (one vehicle) or (N,) arrays (lanes); a lane without a new sample keeps its figures.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core.geometry.angles import wrap_pi
from autopilot.core.lanes.elementwise import Value, per_lane, where

_NEW_S = 1e-9
CLIP = 4.0  # a second difference counts at most this many times the mean so far (3.2 sigma of Gaussian noise):
# a start from rest or a turn's onset is a step of the signal, not noise
_CAP = 1 << 30  # the counts stop here
_PI = math.pi
_NEVER = -1e300  # the time of a sample not yet seen (finite: differences of two stay 0, not nan)
_GAUSS = math.sqrt(math.pi / 2.0)  # sigma / E|x| of a Gaussian


class ChannelStats:
    """Sample interval (s) and noise sigma (the channel's unit) of one channel, from its samples.

    A gap longer than ``max_gap_s`` (no samples: a dropout, the controller idle while loitering)
    is no sample interval: the chain of samples starts again after it, the figures are kept.
    Sigma is known after ``min_differences`` second differences (nan before)."""

    def __init__(self, angular: bool = False, window: float = 50.0, max_gap_s: float = 1.0, min_differences: int = 25):
        self.angular, self.window, self.max_gap_s, self.min_differences = angular, window, max_gap_s, min_differences
        self.k = 1.0 / window  # the followers' gain per new sample
        self.t1: Value = _NEVER  # the last two samples' times (s) and values
        self.t0: Value = _NEVER
        self.y1: Value = 0.0
        self.y0: Value = 0.0
        self.chain: Value = 0  # how many of (t1, t0) belong to the current chain of samples
        self.n_int: Value = 0  # intervals taken (capped)
        self.n_d: Value = 0  # second differences taken (capped)
        self.interval_s: Value = math.nan
        self.abs_d: Value = 0.0  # mean |second divided difference|, normalised to unit noise gain

    def reset(self) -> None:
        self.__init__(self.angular, self.window, self.max_gap_s, self.min_differences)

    def state(self) -> tuple:
        """(t1, t0, y1, y0, chain, n_int, n_d, interval_s, abs_d): what :meth:`update` changes."""
        return self.t1, self.t0, self.y1, self.y0, self.chain, self.n_int, self.n_d, self.interval_s, self.abs_d

    def set_state(self, st: tuple) -> None:
        """The figures :meth:`state` gave, as a compiled update left them."""
        self.t1, self.t0, self.y1, self.y0, self.chain, self.n_int, self.n_d, self.interval_s, self.abs_d = st

    def constants(self) -> tuple:
        """What an update uses besides :meth:`state` (a compiled copy takes them as data, not as
        its own globals): (k, max_gap_s, min_differences, the newness margin, CLIP, the counts'
        cap, sigma / E|x|, DEAD_BAND)."""
        return self.k, self.max_gap_s, self.min_differences, _NEW_S, CLIP, _CAP, _GAUSS, DEAD_BAND

    def materialise(self, m: int) -> None:
        """Hold the state as (m,) float arrays, written in place (a compiled lane kernel's form)."""
        held = self.__dict__.get("_materialised")  # (m, the arrays it made or kept, in state() order)
        if held is not None and held[0] == m:
            t1, t0, y1, y0, chain, n_int, n_d, interval_s, abs_d = self.state()
            if (
                held[1] is t1 and held[2] is t0 and held[3] is y1 and held[4] is y0 and held[5] is chain
                and held[6] is n_int and held[7] is n_d and held[8] is interval_s and held[9] is abs_d
            ):  # fmt: skip
                return  # (every step of a batch: the arrays made last time, still the state)
        for name in ("t1", "t0", "y1", "y0", "chain", "n_int", "n_d", "interval_s", "abs_d"):
            v = getattr(self, name)
            if not (type(v) is np.ndarray and v.dtype == np.float64 and v.shape == (m,) and v.flags.writeable):
                setattr(self, name, np.array(np.broadcast_to(np.asarray(v, float), (m,))))
        self._materialised = (m, *self.state())

    @property
    def sigma(self) -> Value:
        """Noise of one sample (nan until ``min_differences`` second differences were taken)."""
        if type(self.n_d) is int:
            return self.abs_d * _GAUSS if self.n_d >= self.min_differences else math.nan
        return where(self.n_d >= self.min_differences, self.abs_d * _GAUSS, math.nan)

    @property
    def density(self) -> Value:
        """Noise density sigma^2 x interval (unit^2 s): what an observer of a given bandwidth sees."""
        s = self.sigma
        return s * s * self.interval_s

    def update(self, y: Value, t: Value, ok: Value = True) -> bool:
        """Take the sample ``y`` measured at ``t`` (s) if it is newer than the last one and ``ok``;
        whether any lane took one."""
        if type(t) is float and type(ok) is bool:  # one vehicle (its y a float)
            return self._update_one(y, t, ok)
        new = (t > self.t1 + _NEW_S) & ok
        if np.ndim(new) == 0:
            return self._update_one(y, t, new)
        if not new.any():
            return False
        dt1 = t - self.t1
        step1 = wrap_pi(y - self.y1) if self.angular else y - self.y1
        step0 = wrap_pi(self.y1 - self.y0) if self.angular else self.y1 - self.y0
        shape = np.shape(new)
        chain, n_int, n_d = (np.broadcast_to(np.asarray(a, float), shape) for a in (self.chain, self.n_int, self.n_d))
        linked = new & (chain >= 1.0) & (dt1 <= self.max_gap_s)
        two = linked & (chain >= 2.0)
        n_int = np.where(linked, np.minimum(n_int + 1.0, 2.0**30), n_int)
        n_d2 = np.where(two, np.minimum(n_d + 1.0, 2.0**30), n_d)
        q = np.where(two, dt1 / np.where(two, self.t1 - self.t0, 1.0), 0.0)
        d = np.abs(np.where(two, step1 - step0 * q, 0.0)) / np.sqrt(1.0 + (1.0 + q) ** 2 + q * q)
        d = np.where(n_d >= self.min_differences, np.minimum(d, CLIP * self.abs_d), d)
        g_t = np.maximum(self.k, 1.0 / np.maximum(n_int, 1.0))
        g_d = np.maximum(self.k, 1.0 / np.maximum(n_d2, 1.0))
        interval = np.where(n_int == 1.0, dt1, self.interval_s + g_t * (np.where(linked, dt1, 0.0) - self.interval_s))
        self.interval_s = np.where(linked, interval, self.interval_s)
        self.abs_d = np.where(two, self.abs_d + g_d * (d - self.abs_d), self.abs_d)
        self.n_int, self.n_d = n_int, n_d2
        self.chain = np.where(new, np.where(linked, np.minimum(chain + 1.0, 2.0), 1.0), chain)
        self.t0 = np.where(new, self.t1, self.t0)
        self.y0 = np.where(new, self.y1, self.y0)
        self.t1 = np.where(new, t, self.t1)
        self.y1 = np.where(new, y, self.y1)
        return True

    def _update_one(self, y: float, t: float, ok) -> bool:
        """:meth:`update` for one vehicle (the same arithmetic, on floats, without builtin calls)."""
        t1 = self.t1
        if not (ok and t > t1 + _NEW_S):
            return False
        dt1 = t - t1
        chain = self.chain
        linked = chain >= 1 and dt1 <= self.max_gap_s
        if linked:  # an interval: followed, at first as the mean of those seen
            n = self.n_int + 1
            if n > _CAP:
                n = _CAP
            self.n_int = n
            if n == 1:
                self.interval_s = dt1
            else:
                g = 1.0 / n
                if g < self.k:
                    g = self.k
                self.interval_s += g * (dt1 - self.interval_s)
            if chain >= 2:  # and a second difference
                y1, y0 = self.y1, self.y0
                step1, step0 = y - y1, y1 - y0
                if self.angular:
                    if not -_PI < step1 <= _PI:
                        step1 = wrap_pi(step1)
                    if not -_PI < step0 <= _PI:
                        step0 = wrap_pi(step0)
                q = dt1 / (t1 - self.t0)
                d = abs(step1 - step0 * q) / math.sqrt(1.0 + (1.0 + q) ** 2 + q * q)
                abs_d = self.abs_d
                if self.n_d >= self.min_differences and d > CLIP * abs_d:
                    d = CLIP * abs_d
                n = self.n_d + 1
                if n > _CAP:
                    n = _CAP
                self.n_d = n
                g = 1.0 / n
                if g < self.k:
                    g = self.k
                self.abs_d = abs_d + g * (d - abs_d)
            self.chain = 2
        else:
            self.chain = 1
        self.t0, self.t1, self.y0, self.y1 = t1, t, self.y1, y
        return True


DEAD_BAND = 0.9  # a bandwidth is lowered only below this share of the configured one


def full_bandwidth_density(w_cfg: float, w_ref: float, density_ref: float, order: int) -> float:
    """The noise density (unit^2 s) up to which :func:`bandwidth_scale` leaves the bandwidth alone."""
    return density_ref * (w_ref / (DEAD_BAND * w_cfg)) ** (2 * order - 1)


def bandwidth_scale(density: Value, w_cfg: float, w_ref: float, density_ref: float, order: int) -> Value:
    """Factor (<= 1) on an observer's bandwidth ``w_cfg`` (rad/s) so it stays within what samples of
    noise ``density`` (unit^2 s) support: ``w_ref`` at ``density_ref``, scaling as
    (density_ref / density)^(1 / (2 order - 1)) -- the noise an order-n observer passes to its
    last state grows as w^(2n - 1) x density. 1 while the density is unknown or zero, or w_ref 0,
    and while the allowed bandwidth is above DEAD_BAND of the configured one: the density is
    measured within about +-40 % over 50 samples, and a 10 % change of bandwidth buys nothing
    (lanes near the limit keep one set of gains, and the compiled kernels, between them)."""
    if w_ref <= 0.0 or (type(w_cfg) is not np.ndarray and w_cfg <= 0.0):
        return 1.0
    if type(w_cfg) is np.ndarray:  # a bandwidth a lane (per-lane gains): each lane's own rule
        full = per_lane(lambda w: full_bandwidth_density(w, w_ref, density_ref, order) if w > 0.0 else math.inf, w_cfg)
        lower = density > full
        safe = where(lower, density, full)
        return where(lower, w_ref * (density_ref / safe) ** (1.0 / (2 * order - 1)) / w_cfg, 1.0)
    if type(density) is float and not density > 0.0:  # one vehicle, no noise or none known (nan): as below
        return 1.0
    full = full_bandwidth_density(w_cfg, w_ref, density_ref, order)
    power = 1.0 / (2 * order - 1)
    if type(density) is float:  # one vehicle
        if not density > full:  # (nan: unknown)
            return 1.0
        return w_ref * (density_ref / density) ** power / w_cfg
    lower = density > full
    safe = where(lower, density, full)
    return where(lower, w_ref * (density_ref / safe) ** power / w_cfg, 1.0)
