"""Figures of merit of one run, from its logged cross-track error, leg index and commands.

- xtrack_rms_m, xtrack_max_m: RMS and max of |eps| over the whole run.
- xtrack_ss_m: RMS of eps over the second half (in time) of every leg after the first, on its
  straight line (a corner's arc, core.guidance.path, is not steady state): the steady state the paper's
  figures show converging to zero. eps is from the path flown: the leg, or the corner's arc.
- xtrack_turn_rms_m: RMS of eps on the corner arcs (NaN: no arcs, the polyline's legs).
- xtrack_leg_rms_m: RMS of the cross-track from the legs' straight lines (the polyline), arcs
  and all: how far the corner path cuts the plan.
- settle_s: per leg after the first, time from the waypoint switch until |eps| stays below
  0.1 m for the rest of the leg (None if it never does).
- tau_u_overshoot: (peak tau_u - steady tau_u) / steady tau_u, steady = median over the
  second halves of legs; tau_r_overshoot_nm: peak |tau_r| minus its steady RMS (N m).
- saturation_fraction: share of steps with a thruster limit active.
- chatter_n: RMS of the second difference of both thrust commands (N per step^2), i.e. of
  the step-to-step change of the thrust slope. A smooth command is near 0 (a 1 N/s ramp that
  turns round once a second: ~4e-4 N); alternating +/-A from step to step gives ~4A. Thrust,
  not RPM: sqrt(T) makes every smooth zero crossing a jump in RPM.
- chatter_fraction: share of steps at which a thruster's command reverses direction of change
  with both changes above 0.2 N -- step-to-step sawtooth. Smooth runs: < 1 % (the transients
  after waypoint switches); an ESO integrated by one Euler step at 0.02 s: > 90 %.
- reversals_per_min (worst thruster; _port, _stbd each), thrust_step_rms_n: thruster health of
  autopilot.core.vehicle.thruster_health, counted at every control step (hard reversal: a thrust
  command swinging between +25 % and -25 % of full thrust).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from autopilot.core.vehicle.thruster_health import HealthFigures, ThrusterHealth
from sitl.sim import compiled_metrics

SETTLE_BAND_M = 0.1
CHATTER_STEP_N = 0.2


@dataclass
class RunMetrics:
    mission_complete: bool
    duration_s: float
    xtrack_rms_m: float
    xtrack_max_m: float
    xtrack_ss_m: float
    settle_s: list
    tau_u_overshoot: float
    tau_r_overshoot_nm: float
    saturation_fraction: float
    chatter_n: float
    chatter_fraction: float
    legs_reached: int
    reversals_per_min: float = math.nan
    reversals_per_min_port: float = math.nan
    reversals_per_min_stbd: float = math.nan
    thrust_step_rms_n: float = math.nan
    xtrack_turn_rms_m: float = math.nan
    xtrack_leg_rms_m: float = math.nan

    def as_dict(self) -> dict:
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, float):
                d[k] = None if not math.isfinite(v) else round(v, 6)
        d["settle_s"] = [None if s is None else round(s, 3) for s in self.settle_s]
        return d


def rounded(x, ndigits: int) -> list:
    """``[round(v, ndigits) for v in x]`` (Python floats, 0 <= ndigits <= 22), vectorised:
    rint(v 10^n) / 10^n. Python rounds v's exact decimal value half to even and returns the double
    nearest the result, which is the exact integer divided by the exact 10^n. The product, rounded,
    is on the same side of every half as the exact one, or on it (rounding is monotone), so rint
    gives that integer unless it landed on a half: those, and products past 2^52, take round."""
    x = np.asarray(x, dtype=float).reshape(-1)
    p = 10.0**ndigits
    with np.errstate(invalid="ignore", over="ignore"):
        y = x * p
        out = (np.rint(y) / p).tolist()  # (NaN and inf: Python's round too)
        odd = (np.abs(y - np.trunc(y)) == 0.5) | ((np.abs(y) >= 2.0**52) & np.isfinite(x))
    for i in np.flatnonzero(odd).tolist():
        out[i] = round(float(x[i]), ndigits)
    return out


def second_halves(k, legs, straight=None) -> np.ndarray:
    """The samples in the second half (in time) of each leg in ``legs``, from the leg index of
    every sample: where the steady state is measured. ``straight`` (bool per sample): only the
    samples on the leg's straight line count (its corner arcs are left out)."""
    k = np.asarray(k)
    sel = np.zeros(len(k), bool)
    for leg in legs:
        idx = np.nonzero((k == leg) if straight is None else (k == leg) & straight)[0]
        if idx.size:
            lo, hi = idx[0], idx[-1] + 1
            sel[lo + (hi - lo) // 2 : hi] = True
    return sel


def true_xtrack(scenario, log: dict) -> np.ndarray:
    """The logged position's signed distance from the leg being followed (m, > 0 right of it):
    ``scenario``'s start and path, the log's x, y and wp_index (the true position where the log
    is the simulator's truth, as closed_loop.simulate's with an estimator is)."""
    pts = np.vstack([np.asarray(scenario.start[:2]), scenario.path])
    k = log["wp_index"].astype(int)
    a, b = pts[k], pts[k + 1]
    d = b - a
    rel = np.stack([log["x"], log["y"]], axis=1) - a
    return (d[:, 0] * rel[:, 1] - d[:, 1] * rel[:, 0]) / np.hypot(d[:, 0], d[:, 1])


def run_metrics(
    dt: float,
    eps,
    k,
    tau_u,
    tau_r,
    thrust,
    saturated,
    complete: bool,
    n_waypoints: int,
    health: HealthFigures | None = None,
    on_arc=None,
    eps_leg=None,
) -> RunMetrics:
    """``on_arc`` (bool per sample): on a corner arc; ``eps_leg``: cross-track from the leg's line
    (default: eps, no corners)."""
    eps = np.asarray(eps, float)
    k = np.asarray(k)
    n = len(eps)
    if n == 0:
        return RunMetrics(
            complete, 0.0, math.nan, math.nan, math.nan, [], math.nan, math.nan, math.nan, math.nan, math.nan, 0
        )
    a = np.abs(eps)
    arc = np.zeros(n, bool) if on_arc is None else np.asarray(on_arc, bool)
    off_line = eps if eps_leg is None else np.asarray(eps_leg, float)
    second = second_halves(k, range(1, n_waypoints), ~arc)
    settle: list = []
    for leg in range(1, n_waypoints):
        idx = np.nonzero(k == leg)[0]
        if idx.size == 0:
            settle.append(None)
            continue
        lo, hi = idx[0], idx[-1] + 1
        out = np.nonzero(a[lo:hi] >= SETTLE_BAND_M)[0]
        if out.size == 0:
            settle.append(0.0)
        elif out[-1] == hi - lo - 1:
            settle.append(None)
        else:
            settle.append(float(out[-1] + 1) * dt)
    ss = float(np.sqrt(np.mean(eps[second] ** 2))) if second.any() else math.nan
    tau_u = np.asarray(tau_u, float)
    tau_r = np.asarray(tau_r, float)
    steady_u = float(np.median(tau_u[second])) if second.any() else math.nan
    over_u = (float(tau_u.max()) - steady_u) / abs(steady_u) if steady_u else math.nan
    steady_r = float(np.sqrt(np.mean(tau_r[second] ** 2))) if second.any() else math.nan
    thrust = np.asarray(thrust, float)
    chatter = float(np.sqrt(np.mean(np.diff(thrust, n=2, axis=0) ** 2))) if n > 2 else 0.0
    d1 = np.diff(thrust, axis=0)
    saw = (d1[1:] * d1[:-1] < 0.0) & (np.abs(d1[1:]) > CHATTER_STEP_N) & (np.abs(d1[:-1]) > CHATTER_STEP_N)
    chatter_frac = float(saw.any(axis=1).mean()) if n > 2 else 0.0
    return RunMetrics(
        mission_complete=bool(complete),
        duration_s=n * dt,
        xtrack_rms_m=float(np.sqrt(np.mean(eps**2))),
        xtrack_max_m=float(a.max()),
        xtrack_ss_m=ss,
        settle_s=settle,
        tau_u_overshoot=over_u,
        tau_r_overshoot_nm=float(np.abs(tau_r).max()) - steady_r,
        saturation_fraction=float(np.mean(saturated)),
        chatter_n=chatter,
        chatter_fraction=chatter_frac,
        legs_reached=int(k.max()) + (1 if complete else 0),
        **_health(health),
        xtrack_turn_rms_m=float(np.sqrt(np.mean(eps[arc] ** 2))) if arc.any() else math.nan,
        xtrack_leg_rms_m=float(np.sqrt(np.mean(off_line**2))),
    )


def batch_metrics(
    dt: float,
    eps,
    k,
    tau_u,
    tau_r,
    thrust,
    saturated,
    length,
    complete,
    n_waypoints: int,
    health: ThrusterHealth | None = None,
    block: int = 64,
    on_arc=None,
    eps_leg=None,
) -> list[RunMetrics]:
    """:func:`run_metrics` of N lanes at once: arrays (rows, N) (``thrust`` (rows, N, 2)), lane j's
    run being its first ``length[j]`` rows; column by column, so a lane's figures do not depend on
    the lanes beside it (equal to run_metrics' up to summation order, ~1e-15 relative). Lanes go
    ``block`` at a time to bound the float64 temporaries."""
    length = np.asarray(length, np.int64)
    complete = np.asarray(complete, bool)
    n = len(length)
    cols: dict[str, list] = {}
    for lo in range(0, n, block):
        sl = slice(lo, min(lo + block, n))
        rows = max(int(length[sl].max(initial=0)), 1)  # lanes of no rows are replaced below
        arc = np.zeros((rows, sl.stop - sl.start), bool) if on_arc is None else on_arc[:rows, sl]
        leg = eps[:rows, sl] if eps_leg is None else eps_leg[:rows, sl]
        args = (
            dt,
            eps[:rows, sl],
            k[:rows, sl],
            tau_u[:rows, sl],
            tau_r[:rows, sl],
            thrust[:rows, sl],
            saturated[:rows, sl],
            length[sl],
            complete[sl],
            n_waypoints,
            arc,
            leg,
        )
        if compiled_metrics.AVAILABLE and sl.stop - sl.start > 1:  # (one lane numpy sums pairwise: kept)
            part = compiled_metrics.block_metrics(*args, SETTLE_BAND_M, CHATTER_STEP_N)
        else:
            part = _block_metrics(*args)
        for key, v in part.items():
            cols.setdefault(key, []).extend(v)
    figures = health.lane_figures() if health is not None else None
    out = []
    for j in range(n):
        if length[j] == 0:
            out.append(
                RunMetrics(
                    bool(complete[j]),
                    0.0,
                    math.nan,
                    math.nan,
                    math.nan,
                    [],
                    math.nan,
                    math.nan,
                    math.nan,
                    math.nan,
                    math.nan,
                    0,
                )
            )
            continue
        out.append(
            RunMetrics(**{key: v[j] for key, v in cols.items()}, **({} if figures is None else _health(figures[j])))
        )
    return out


def _block_metrics(
    dt, eps, k, tau_u, tau_r, thrust, saturated, length, complete, n_waypoints, arc, leg
) -> dict[str, list]:
    rows, n = eps.shape
    row = np.arange(rows)[:, None]
    valid = row < length[None, :]
    count = np.maximum(length, 1)
    eps = np.where(valid, eps.astype(float), 0.0)
    leg = np.where(valid, leg.astype(float), 0.0)
    arc = arc & valid
    n_arc = arc.sum(axis=0)
    a = np.abs(eps)
    second = np.zeros((rows, n), bool)
    settle = []
    for leg_k in range(1, n_waypoints):
        on = (k == leg_k) & valid
        has = on.any(axis=0)
        first = np.argmax(on, axis=0)
        end = rows - np.argmax(on[::-1], axis=0)
        line = on & ~arc  # the steady state: the second half of the leg's straight samples
        has_line = line.any(axis=0)
        l_first = np.argmax(line, axis=0)
        l_end = rows - np.argmax(line[::-1], axis=0)
        second |= (row >= l_first + (l_end - l_first) // 2) & (row < l_end) & has_line
        out = (a >= SETTLE_BAND_M) & (row >= first) & (row < end)
        last_out = rows - 1 - np.argmax(out[::-1], axis=0)
        any_out = out.any(axis=0)
        settle.append(
            [
                None if not h else 0.0 if not o else None if lst == e - 1 else float(lst - f + 1) * dt
                for h, o, lst, f, e in zip(
                    has.tolist(), any_out.tolist(), last_out.tolist(), first.tolist(), end.tolist()
                )
            ]
        )
    n_second = second.sum(axis=0)
    some = n_second > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ss = np.where(some, np.sqrt(np.where(second, eps * eps, 0.0).sum(axis=0) / n_second), math.nan)
        tau_u = tau_u.astype(float)
        tau_r = np.where(valid, tau_r.astype(float), 0.0)
        steady_u = _masked_median(tau_u, second, n_second)
        max_u = np.where(valid, tau_u, -np.inf).max(axis=0)
        over_u = np.where(steady_u != 0.0, (max_u - steady_u) / np.abs(steady_u), math.nan)
        steady_r = np.where(some, np.sqrt(np.where(second, tau_r * tau_r, 0.0).sum(axis=0) / n_second), math.nan)
        over_r = np.abs(tau_r).max(axis=0, initial=0.0) - steady_r
        thrust = thrust.astype(float)
        d1 = np.diff(thrust, axis=0)
        d2 = np.diff(d1, axis=0)
        ok2 = (row[:-2] < (length - 2)[None, :])[..., None]  # second differences inside the run
        chatter = np.sqrt(np.where(ok2, d2 * d2, 0.0).sum(axis=(0, 2)) / np.maximum(2 * (length - 2), 1))
        saw = (d1[1:] * d1[:-1] < 0.0) & (np.abs(d1[1:]) > CHATTER_STEP_N) & (np.abs(d1[:-1]) > CHATTER_STEP_N)
        saw_frac = (saw.any(axis=2) & ok2[..., 0]).sum(axis=0) / np.maximum(length - 2, 1)
    long = length > 2
    return {
        "mission_complete": complete.tolist(),
        "duration_s": (length * dt).tolist(),
        "xtrack_rms_m": np.sqrt((eps * eps).sum(axis=0) / count).tolist(),
        "xtrack_max_m": a.max(axis=0).tolist(),
        "xtrack_ss_m": ss.tolist(),
        "settle_s": [list(s) for s in zip(*settle)] if settle else [[] for _ in range(n)],
        "tau_u_overshoot": over_u.tolist(),
        "tau_r_overshoot_nm": over_r.tolist(),
        "saturation_fraction": ((saturated & valid).sum(axis=0) / count).tolist(),
        "chatter_n": np.where(long, chatter, 0.0).tolist(),
        "chatter_fraction": np.where(long, saw_frac, 0.0).tolist(),
        "legs_reached": (np.where(valid, k, np.iinfo(k.dtype).min).max(axis=0).astype(np.int64) + complete).tolist(),
        "xtrack_turn_rms_m": np.where(
            n_arc > 0, np.sqrt(np.where(arc, eps * eps, 0.0).sum(axis=0) / np.maximum(n_arc, 1)), math.nan
        ).tolist(),
        "xtrack_leg_rms_m": np.sqrt((leg * leg).sum(axis=0) / count).tolist(),
    }


def _masked_median(x, mask, count):
    """np.median of each column's masked values (NaN where none), as np.median takes it: the
    middle value, or the mean of the two middle ones."""
    s = np.sort(np.where(mask, x, np.inf), axis=0)
    lo = np.take_along_axis(s, np.maximum((count - 1) // 2, 0)[None, :], axis=0)[0]
    hi = np.take_along_axis(s, np.minimum(count // 2, len(s) - 1)[None, :], axis=0)[0]
    nan = (mask & np.isnan(x)).any(axis=0) | (count == 0)  # np.median of values with a NaN is NaN
    with np.errstate(invalid="ignore"):
        return np.where(nan, math.nan, np.where(count % 2 == 1, lo, (lo + hi) / 2.0))


def _health(h: HealthFigures | None) -> dict:
    if h is None:
        return {}
    return {
        "reversals_per_min": h.worst_reversals_per_min,
        "reversals_per_min_port": h.reversals_per_min[0],
        "reversals_per_min_stbd": h.reversals_per_min[1],
        "thrust_step_rms_n": max(h.step_rms_n),
    }
