"""What the thrusters feel: hard reversals, time at a limit, step-to-step thrust change. Pure.

A controller whose cross-track error is perfect while its thrusters swing between full ahead
and full astern several times a second is broken; these figures say so wherever cross-track
error is reported (uuv-sim table, JSON, Monte Carlo, uuv-sitl summary, control log).

- *hard reversal*: a thruster's thrust command swings from above +25 % of full thrust to below
  -25 % (or back). Hysteresis: the command must cross the far threshold, so dithering about
  zero or about one threshold is not counted. Reported per minute per thruster.
- *saturated*: share of steps with a thruster at its limit (the mixer's flags, or |thrust| at
  full thrust when only commands are known, as from CAN frames).
- *step RMS*: RMS of the step-to-step change of each thruster's thrust command (N).

Works on floats (one vehicle) or (N,) arrays (lanes); ``alive`` freezes lanes that finished.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autopilot.core.lanes.backend import REFERENCE, LaneBackend

REVERSAL_FRACTION = 0.25  # of full thrust, each side of zero
SATURATED_FRACTION = 0.999  # |thrust| at or above this share of full thrust counts as at the limit


@dataclass
class HealthFigures:
    """Thruster health of one run (per thruster, port then starboard; a lone thruster's: tuples of one)."""

    reversals: tuple[int, ...]
    reversals_per_min: tuple[float, ...]
    saturation_fraction: float  # steps with either thruster at a limit
    step_rms_n: tuple[float, ...]
    duration_s: float

    @property
    def worst_reversals_per_min(self) -> float:
        return max(self.reversals_per_min)

    def as_dict(self) -> dict:
        return {
            "reversals_per_min": round(self.worst_reversals_per_min, 3),
            "reversals_per_min_port": round(self.reversals_per_min[0], 3),
            "reversals_per_min_stbd": round(self.reversals_per_min[1], 3),
            "reversals_port": self.reversals[0],
            "reversals_stbd": self.reversals[1],
            "thrust_step_rms_n": round(max(self.step_rms_n), 4),
            "saturation_fraction": round(self.saturation_fraction, 6),
        }


class ThrusterHealth:
    """Accumulates thruster health step by step for one vehicle or N lanes."""

    def __init__(
        self, max_thrust_n: float, dt_s: float, n: int | None = None, lanes: LaneBackend = REFERENCE, thrusters: int = 2
    ):
        """``thrusters``: 2 (port, starboard), or 1 for a lone thruster (the vertical: its figures'
        tuples of one; the second thrust given to :meth:`update` is ignored)."""
        if thrusters not in (1, 2):
            raise ValueError(f"thrusters: 1 or 2, not {thrusters}")
        self.lanes = lanes
        self.limit = REVERSAL_FRACTION * max_thrust_n
        self.max_thrust_n = max_thrust_n
        self.dt = dt_s
        shape = (thrusters,) if n is None else (thrusters, n)
        self.side = np.zeros(shape)  # -1 / 0 / +1: beyond which threshold the command last was
        self.reversals = np.zeros(shape, np.int64)
        self.sq = np.zeros(shape)
        self.last = np.full(shape, np.nan)
        self._started = False  # a previous step exists (lanes: all start together)
        self.steps = np.zeros(shape[1:], np.int64)
        self.sat_steps = np.zeros(shape[1:], np.int64)

    def update(self, thrust_port_n, thrust_stbd_n, saturated=None, alive=True) -> None:
        """One step's thrust commands (N); ``saturated`` from the mixer (None: |T| >= full thrust)."""
        if self.steps.ndim == 0 and alive is True:
            return self._update_one(float(thrust_port_n), float(thrust_stbd_n), saturated)
        if self.lanes.health_update is not None and self.steps.ndim == 1:  # lanes, compiled
            self.lanes.health_update(
                thrust_port_n,
                thrust_stbd_n,
                saturated,
                alive,
                self.limit,
                SATURATED_FRACTION * self.max_thrust_n,
                self._started,
                self.side,
                self.reversals,
                self.sq,
                self.last,
                self.sat_steps,
                self.steps,
            )
            self._started = True
            return
        t = np.empty(self.side.shape)  # (2, N): port, starboard (or (1, N): the lone thruster's)
        t[0] = thrust_port_n
        if len(t) == 2:
            t[1] = thrust_stbd_n
        beyond = np.abs(t) > self.limit
        side = np.where(beyond, np.sign(t), self.side)
        flipped = side * self.side < 0.0  # beyond a threshold now, the other one before (0 * x: never)
        if saturated is None:
            saturated = (np.abs(t) >= SATURATED_FRACTION * self.max_thrust_n).any(axis=0)
        d = t - self.last
        if np.ndim(alive) == 0 and alive:  # every lane still running: no masks
            self.reversals += flipped
            self.side = side
            if self._started:
                self.sq += d * d
            self.sat_steps += np.asarray(saturated, bool)
            self.steps += 1
        else:
            live = np.broadcast_to(np.asarray(alive, bool), self.steps.shape)
            self.reversals += flipped & live
            self.side = np.where(live, side, self.side)
            if self._started:
                self.sq += np.where(live, d * d, 0.0)
            self.sat_steps += np.asarray(saturated, bool) & live
            self.steps += live
            t = np.where(live, t, self.last)
        self.last = t
        self._started = True

    def _update_one(self, tp: float, ts: float, saturated) -> None:
        """The same for one vehicle on floats (the control loop's rate: no numpy per step)."""
        lim, side, last = self.limit, self.side, self.last
        for i, t in ((0, tp), (1, ts))[: len(side)]:
            s = 1.0 if t > lim else -1.0 if t < -lim else side[i]
            if s * side[i] < 0.0:
                self.reversals[i] += 1
            side[i] = s
            if last[i] == last[i]:  # not NaN: a previous step exists
                self.sq[i] += (t - last[i]) ** 2
            last[i] = t
        if saturated is None:
            worst = max(abs(tp), abs(ts)) if len(side) == 2 else abs(tp)  # (a lone thruster's second ignored)
            saturated = worst >= SATURATED_FRACTION * self.max_thrust_n
        if saturated:
            self.sat_steps += 1
        self.steps += 1

    @classmethod
    def from_series(cls, thrust_n: np.ndarray, max_thrust_n: float, dt_s: float, saturated=None) -> HealthFigures:
        """The figures of a whole recorded run at once: ``thrust_n`` (steps, 2) port/stbd (N)."""
        t = np.asarray(thrust_n, float).reshape(-1, 2)
        lim = REVERSAL_FRACTION * max_thrust_n
        n = len(t)
        rev = []
        for k in range(2):
            side = np.where(t[:, k] > lim, 1.0, np.where(t[:, k] < -lim, -1.0, 0.0))
            marked = side[side != 0.0]  # the sides the command reached, in order (hysteresis)
            rev.append(int(np.count_nonzero(marked[1:] != marked[:-1])))
        sat = (
            (np.abs(t) >= SATURATED_FRACTION * max_thrust_n).any(axis=1) if saturated is None else np.asarray(saturated)
        )
        minutes = n * dt_s / 60.0
        d = np.diff(t, axis=0)
        rms = tuple(float(np.sqrt(np.mean(d[:, k] ** 2))) if n > 1 else 0.0 for k in range(2))
        per_min = tuple(r / minutes if minutes > 0 else 0.0 for r in rev)
        return HealthFigures((rev[0], rev[1]), per_min, float(np.mean(sat)) if n else 0.0, rms, n * dt_s)

    def lane_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every lane's (reversals a minute (2, N), saturated fraction (N,), step RMS (2, N), N):
        the numbers of :meth:`lane_figures`, as arrays (lanes only)."""
        steps = self.steps.astype(float)
        minutes = steps * self.dt / 60.0
        with np.errstate(invalid="ignore", divide="ignore"):
            per_min = np.where(minutes > 0, self.reversals / minutes, 0.0)
            sat = np.where(steps > 0, self.sat_steps / steps, 0.0)
        return per_min, sat, np.sqrt(self.sq / np.maximum(self.steps - 1, 1))

    def lane_figures(self) -> list[HealthFigures]:
        """:meth:`figures` of every lane (lanes only), without a numpy call per lane."""
        per_min, sat, rms = self.lane_arrays()
        return [
            HealthFigures(r, p, s, q, n * self.dt)
            for r, p, s, q, n in zip(
                zip(*self.reversals.tolist()),
                zip(*per_min.tolist()),
                sat.tolist(),
                zip(*rms.tolist()),
                self.steps.tolist(),
            )
        ]

    def figures(self, lane: int | None = None) -> HealthFigures:
        sel = (slice(None),) if lane is None else (slice(None), lane)
        rev = self.reversals[sel]
        steps = int(self.steps if lane is None else self.steps[lane])
        sat = int(self.sat_steps if lane is None else self.sat_steps[lane])
        minutes = steps * self.dt / 60.0
        per_min = tuple(float(x) / minutes if minutes > 0 else 0.0 for x in rev)
        rms = tuple(float(np.sqrt(x / max(steps - 1, 1))) for x in self.sq[sel])
        return HealthFigures(tuple(int(x) for x in rev), per_min, sat / steps if steps else 0.0, rms, steps * self.dt)
