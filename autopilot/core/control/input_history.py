"""The inputs a controller really applied over the last ticks, for observers that run in the past.

A nav sample arrives late (latency) and seldom (a 5 Hz DVL). An observer that assimilates it at
its measurement instant needs the force or moment that acted between the previous sample and
this one, and a prediction from the sample to the control instant needs those applied since.
Each entry is one tick: the input held from ``t_start`` until the next entry's start.

Times are scalars (the control ticks are common to every lane); inputs are floats or (N,) arrays.
Lanes' inputs are copied into one (depth, N) ring of rows, so a compiled catch-up reads a piece's
input of any lane from there (:class:`Pieces`' ``rows``) instead of gathering the pieces first.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from autopilot.core.lanes.elementwise import Value


class Pieces(list):
    """:meth:`InputHistory.segments` of lanes' inputs: the (start, end, input) list, and where
    each piece's input is in the history's ring: ``buf[rows[k]]`` ((N,) rows of ``buf``); ``rows``
    None when a piece's input is not in it (the input before the first record, a float)."""

    __slots__ = ("buf", "rows")


class InputHistory:
    """A bounded record of (t_start, input) per tick; the input before the first entry is ``initial``."""

    __slots__ = ("_t", "_u", "_row", "_buf", "_next", "initial")

    def __init__(self, depth: int = 64, initial: Value = 0.0):
        self._t: deque[float] = deque(maxlen=depth)
        self._u: deque[Value] = deque(maxlen=depth)
        self._row: deque[int] = deque(maxlen=depth)  # lanes (once _buf is): each entry's row of it, -1: not in it
        self._buf: np.ndarray | None = None  # lanes: (depth, N), a row a recorded (N,) input
        self._next = 0  # the row the next record takes (the oldest entry's, once full)
        self.initial = initial

    def clear(self, initial: Value = 0.0) -> None:
        self._t.clear()
        self._u.clear()
        self._row.clear()
        self._next = 0
        self.initial = initial

    def record(self, t_start: float, u: Value) -> None:
        """``u`` acts from ``t_start`` (s) until the next record's start."""
        ts = self._t
        if ts and t_start <= ts[-1]:  # a clock that stood still: the newer input wins
            self._overwrite(u)
            return
        if self._buf is None and type(u) is not np.ndarray:  # (one vehicle's floats: kept as they are)
            ts.append(t_start)
            self._u.append(u)
            return
        row = -1
        if type(u) is np.ndarray and u.ndim == 1 and u.dtype == np.float64:  # lanes: into the ring
            if not _fits(u, self._buf):
                self._buf = np.empty((ts.maxlen, u.shape[0]))
                self._row = deque([-1] * len(ts), maxlen=ts.maxlen)  # (none in the new ring)
                self._next = 0
            # each record takes at most one row, round the ring: the row taken depth records ago
            # belongs to an entry the deque has let go
            row, self._next = self._next, (self._next + 1) % ts.maxlen
            np.copyto(self._buf[row], u)
            u = self._buf[row]
        ts.append(t_start)
        self._u.append(u)
        if self._buf is not None:
            self._row.append(row)

    def _overwrite(self, u: Value) -> None:
        """The newest entry's input replaced by ``u``."""
        if self._buf is None:
            self._u[-1] = u
            return
        row = self._row[-1]
        if row >= 0 and _fits(u, self._buf):
            np.copyto(self._buf[row], u)
        else:  # (kept as it is: a row taken now could be one an older entry still holds)
            self._u[-1], self._row[-1] = u, -1

    @property
    def last_start(self) -> float:
        """When the newest input began to act (s; -inf before any)."""
        return self._t[-1] if self._t else -math.inf

    def last_start_after(self, t_start: float) -> float:
        """:attr:`last_start` as it will be once an input from ``t_start`` (s) is recorded."""
        return self._t[-1] if self._t and t_start <= self._t[-1] else t_start

    def segments(self, lo: float, hi: float) -> list[tuple[float, float, Value]]:
        """(start, end, input) of the pieces of constant input covering [lo, hi] (s), in order
        (lanes' inputs: a :class:`Pieces`)."""
        if hi <= lo:
            return []
        ts, us = self._t, self._u
        if ts and lo >= ts[-1]:  # the usual case at 50 Hz: all within the last tick's input
            if self._buf is None:
                return [(lo, hi, us[-1])]
            return self._pieces([(lo, hi, us[-1])], [self._row[-1]])
        n = len(ts)
        pieces, rows, ring = [], [], self._buf is not None
        end = math.inf
        i = n - 1
        while i >= 0:  # newest first: the pieces asked for are nearly always the last few
            a = ts[i]
            if a < hi:
                pieces.append((max(a, lo), min(end, hi), us[i]))
                if ring:
                    rows.append(self._row[i])
            if a <= lo:
                break
            end = a
            i -= 1
        else:
            if lo < end:  # before the oldest record (or with none): the input we started with
                full = n == ts.maxlen
                pieces.append((lo, min(end, hi), us[0] if full else self.initial))
                if ring:
                    rows.append(self._row[0] if full else -1)
        pieces.reverse()
        if not ring:
            return pieces
        rows.reverse()
        return self._pieces(pieces, rows)

    def _pieces(self, pieces: list, rows: list[int]) -> Pieces:
        out = Pieces(pieces)
        out.buf, out.rows = self._buf, None if min(rows) < 0 else rows
        return out


def _fits(u: Value, buf: np.ndarray | None) -> bool:
    """Whether ``u`` is an (N,) float array for the ring ``buf`` ((depth, N)) to hold."""
    return buf is not None and type(u) is np.ndarray and u.shape == buf.shape[1:] and u.dtype == np.float64
