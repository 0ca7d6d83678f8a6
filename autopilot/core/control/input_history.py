"""The inputs a controller really applied over the last ticks, for observers that run in the past.

A nav sample arrives late (latency) and seldom (a 5 Hz DVL). An observer that assimilates it at
its measurement instant needs the force or moment that acted between the previous sample and
this one, and a prediction from the sample to the control instant needs those applied since.
Each entry is one tick: the input held from ``t_start`` until the next entry's start.

Times are scalars (the control ticks are common to every lane); inputs are floats or (N,) arrays.
"""

from __future__ import annotations

import math
from collections import deque

from autopilot.core.lanes.elementwise import Value


class InputHistory:
    """A bounded record of (t_start, input) per tick; the input before the first entry is ``initial``."""

    __slots__ = ("_t", "_u", "initial")

    def __init__(self, depth: int = 64, initial: Value = 0.0):
        self._t: deque[float] = deque(maxlen=depth)
        self._u: deque[Value] = deque(maxlen=depth)
        self.initial = initial

    def clear(self, initial: Value = 0.0) -> None:
        self._t.clear()
        self._u.clear()
        self.initial = initial

    def record(self, t_start: float, u: Value) -> None:
        """``u`` acts from ``t_start`` (s) until the next record's start."""
        if self._t and t_start <= self._t[-1]:  # a clock that stood still: the newer input wins
            self._u[-1] = u
            return
        self._t.append(t_start)
        self._u.append(u)

    @property
    def last_start(self) -> float:
        """When the newest input began to act (s; -inf before any)."""
        return self._t[-1] if self._t else -math.inf

    def last_start_after(self, t_start: float) -> float:
        """:attr:`last_start` as it will be once an input from ``t_start`` (s) is recorded."""
        return self._t[-1] if self._t and t_start <= self._t[-1] else t_start

    def segments(self, lo: float, hi: float) -> list[tuple[float, float, Value]]:
        """(start, end, input) of the pieces of constant input covering [lo, hi] (s), in order."""
        if hi <= lo:
            return []
        ts, us = self._t, self._u
        if ts and lo >= ts[-1]:  # the usual case at 50 Hz: all within the last tick's input
            return [(lo, hi, us[-1])]
        n = len(ts)
        pieces = []
        end = math.inf
        i = n - 1
        while i >= 0:  # newest first: the pieces asked for are nearly always the last few
            a = ts[i]
            if a < hi:
                pieces.append((max(a, lo), min(end, hi), us[i]))
            if a <= lo:
                break
            end = a
            i -= 1
        else:
            if lo < end:  # before the oldest record (or with none): the input we started with
                pieces.append((lo, min(end, hi), us[0] if n == ts.maxlen else self.initial))
        pieces.reverse()
        return pieces
