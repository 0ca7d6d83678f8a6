"""A fix's correction of the dead-reckoned position: fed in gently, remembered for late fixes. Pure.

The estimator's filter decides *how much* a fix moves the position (its Kalman gain); this part
decides *how it gets there* and what a later fix is compared with:

- a correction is not stepped into the position the pilot flies: it is pending and fed in
  over ``spread_s``, never faster than ``spread_max_ms`` (:meth:`feed`);
- the dead-reckoned track of the last ``history_s`` is kept (:meth:`remember`), so that a fix
  measured seconds before it arrives (acoustic positioning) is compared with the position *at
  its measurement time* (:meth:`position_at`); the whole kept track moves with every
  correction taken (dead reckoning's positions differ by velocity alone).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque


def _time(entry: tuple) -> float:
    return entry[0]


class Corrections:
    """The corrections (m, north and east) not fed in yet, and the track kept for late fixes."""

    def __init__(self, history_s: float, spread_s: float, spread_max_ms: float):
        self.history_s, self.spread_s, self.spread_max_ms = history_s, spread_s, spread_max_ms
        self.history: deque = deque()  # (t, x, y) of the estimate, history_s long, less the shift below
        self._shift_n = self._shift_e = 0.0  # every correction taken so far: the kept estimates move with them
        self.pending_n = self.pending_e = 0.0  # the part of the fixes' corrections not fed in yet (m)
        self.fed_max_m = 0.0  # the largest correction fed into the position in one step (m; a snap not counted)

    def add(self, cn: float, ce: float) -> None:
        """A correction of the position (m), to be fed in."""
        self.pending_n += cn
        self.pending_e += ce
        # the whole trajectory kept moves with it: a later fix measured before this one's arrival
        # is compared with the corrected one
        self._shift_n += cn
        self._shift_e += ce

    def feed(self, dt: float) -> tuple[float, float]:
        """The share of the pending correction to take over dt (s; inf: all of it at once):
        dt / spread_s of it, at most spread_max_ms x dt."""
        pn, pe = self.pending_n, self.pending_e
        if pn == 0.0 and pe == 0.0:
            return 0.0, 0.0
        share = 1.0 if self.spread_s <= 0.0 or dt == math.inf else min(1.0, dt / self.spread_s)
        cn, ce = pn * share, pe * share
        step = math.hypot(cn, ce)
        cap = self.spread_max_ms * dt if self.spread_s > 0.0 and dt != math.inf else math.inf
        if step > cap:
            cn, ce = cn * cap / step, ce * cap / step
        if dt != math.inf:
            self.fed_max_m = max(self.fed_max_m, math.hypot(cn, ce))
        self.pending_n, self.pending_e = pn - cn, pe - ce
        if abs(self.pending_n) < 1e-6 and abs(self.pending_e) < 1e-6:
            self.pending_n = self.pending_e = 0.0
        return cn, ce

    def remember(self, t: float, x: float, y: float) -> None:
        """The estimate (m) the pilot was given at t, kept history_s."""
        h = self.history
        h.append((t, x + self.pending_n - self._shift_n, y + self.pending_e - self._shift_e))
        while h and h[0][0] < t - self.history_s:
            h.popleft()

    def oldest_t(self) -> float:
        """The earliest time the track kept reaches back to (s; inf: nothing kept yet)."""
        return self.history[0][0] if self.history else math.inf

    def position_at(self, t: float) -> tuple[float, float] | None:
        """The estimate at a past ``t`` with every correction taken so far (fed in or not); None:
        before the track kept."""
        h = self.history
        if not h or t < h[0][0]:
            return None
        k = bisect_right(h, t, key=_time)
        if k >= len(h):
            x, y = h[-1][1], h[-1][2]
        else:
            (t0, x0, y0), (t1, x1, y1) = h[k - 1], h[k]
            a = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
            x, y = x0 + a * (x1 - x0), y0 + a * (y1 - y0)
        return (x + self._shift_n, y + self._shift_e)
