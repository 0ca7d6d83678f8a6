"""Hull and thruster identification from the logs of the SYSID manoeuvre (``uuv-identify``). Pure numpy.

What is fitted, and how (docs/identification.md has the derivation):

- **Equations of motion** (paper eq. 1-2) written linear in the unknowns, one row per control tick
  and equation, with the relative velocities u_r = u - u_c, v_r = v - v_c from the over-ground
  velocity the DVL measured and the current the vehicle's estimator logged (body axes)::

    surge  m11 u_r' + X_u u_r + X_uu |u_r| u_r - a k S-          = k S+
    sway   m22 v_r' + m26 r' + m11 u_r r - Y_r r + Y_v v_r + Y_vv |v_r| v_r = -m u_c r   (the paper's term)
    yaw    m26 v_r' + m66 r' + (m22 - m11) u_r v_r - N_v v_r + N_r r + N_rr |r| r - a l k D- = l k D+

  with k the thrusters' coefficient ahead (N/rpm^2, from their data sheet: THR_MAX_N at
  THR_MAX_RPM), l the arm (MIX_ARM), a the astern ratio, S+/S- the sum of n|n| over the
  thrusters turning ahead / astern (outside the dead band) and D+/D- the same port less
  starboard; n the RPM the ESCs report. The scale needs one known number: k (the masses are
  then in kg); everything the controllers use (b0 = 1/m11 and m22/(m22 m66 - m26^2)) is a ratio
  that does not depend on it.
- **No differentiated noise**: every column is convolved with one Gaussian kernel g, the
  accelerations with its derivative g' (g * x' = g' * x), so the equations hold exactly for
  the filtered signals and the DVL's noise is not differentiated.
- **Least squares with priors**: each equation weighted by its residual's variance, inflated
  by the residual's correlation time (the filtered rows are not independent); a Gaussian prior
  on each unknown (the prior hull, +/-100 %), so a coefficient the manoeuvre does not excite is
  held at its prior and says so (its posterior standard error stays near the prior's).
- **Current term**: the paper's -m u_c r (sway) or the textbook's none, whichever fits the
  manoeuvre better by CURRENT_TERM_CHI2; in still water the two are the same equations and the
  prior's is kept.
- **Dead band**: the fit is repeated over dead bands 0-400 rpm, the best kept. **Lag**: first
  order from the commanded to the reported RPM, spinning up and down apart.
- **Validation**: the identified model is simulated from the logged thrust and current over
  10 s windows of a segment the fit did not see (the zigzag), each window started from the
  measured state; the RMS of u, v and r against the measurement is the figure.
"""

from __future__ import annotations

import csv
import gzip
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from threadpoolctl import threadpool_limits

from autopilot.config import Params
from autopilot.core.geometry.angles import ne_to_body
from autopilot.core.guidance.sysid import HEAVE_SEGMENTS, Segment
from autopilot.core.model.hull import Hull, accelerations
from autopilot.core.pilot import CONTROL_STEP_S

UNKNOWNS = ("m11", "X_u", "X_uu", "astern_ratio", "m22", "m26", "m66", "Y_r", "Y_v", "Y_vv", "N_v", "N_r", "N_rr")
PRIOR_REL_SIGMA = 1.0  # each unknown's prior standard deviation, as a share of its prior value
ASTERN_PRIOR = (0.8, 0.3)  # mean, sigma: real propellers give 60-80 % astern
DEAD_BANDS_RPM = tuple(range(0, 401, 25))
DEAD_BAND_CHI2 = 4.0  # a larger dead band is kept only if it lowers the fit's chi-square by more
CURRENT_TERM_CHI2 = 10.0  # one current term is taken over the prior's only if it fits this much better
FILTER_SIGMA_S = 0.6  # the Gaussian kernel's standard deviation
IDENTIFIED_SHARE = 0.5  # posterior sigma below this share of the prior's: identified by the manoeuvre
VALIDATION_WINDOW_S = 10.0
IV_PASSES = 2
IV_RESET_S = 30.0  # the instruments' simulation restarts from the measured state this often (s)
DEPARTURE_SHARE = 0.5  # a simulation farther than this share of a state's measured span from it has left it
DEPARTURE_FLOOR = (0.1, 0.05, 0.05)  # m/s, m/s, rad/s: the least such distance
DEPARTURES_NOTED_S = 30.0  # restarts more often than once in this many seconds are noted
HELD_OUT = Segment.ZIGZAG
MIN_SERIES_S = 10.0  # a stretch shorter than this is not fitted
ESC_FROZEN_S = 0.2  # an ESC report held this long while its command is away from it: the ESC is silent
ESC_FROZEN_GAP_RPM = 100.0
NEEDED = ("t", "psi", "u", "v", "r", "rpm_port", "rpm_stbd", "sysid")


class IdentifyError(ValueError):
    """A log that cannot be fitted, with what is wrong."""


# -- the logs ---------------------------------------------------------------------------------
def read_control_log(path: str | Path) -> dict[str, np.ndarray]:
    """A control log (core.vehicle.record's columns, CSV, gzipped if its name ends in .gz) as arrays;
    ``mode`` as strings."""
    path = Path(path)
    try:
        with gzip.open(path, "rt", newline="") if path.suffix == ".gz" else path.open(newline="") as f:
            rows = list(csv.DictReader(f))
    except (OSError, EOFError) as e:
        raise IdentifyError(f"{path}: {e.strerror or e}") from e
    if not rows:
        raise IdentifyError(f"{path}: no rows")
    missing = [c for c in NEEDED if c not in rows[0]]
    if missing:
        raise IdentifyError(f"{path}: not a control log with the manoeuvre's columns (missing {', '.join(missing)})")
    out: dict[str, np.ndarray] = {}
    for c in rows[0]:
        if c == "mode":
            out[c] = np.array([r[c] for r in rows])
            continue
        try:
            out[c] = np.array([float(r[c]) if r[c] not in ("", None) else math.nan for r in rows])
        except ValueError as e:
            raise IdentifyError(f"{path}: column {c}: {e}") from e
    return out


def concat(logs: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    keys = set.intersection(*(set(log) for log in logs))
    return {k: np.concatenate([log[k] for log in logs]) for k in keys}


@dataclass
class Series:
    """One contiguous stretch of the manoeuvre, on the control ticks (s, m/s, rad, rad/s, rpm)."""

    t: np.ndarray
    segment: np.ndarray
    psi: np.ndarray
    u: np.ndarray  # over ground, at the tick, interpolated from the samples at their measurement times
    v: np.ndarray
    r: np.ndarray
    u_c: np.ndarray  # the current, body axes
    v_c: np.ndarray
    n_port: np.ndarray  # RPM the thrusters turn (ESC report; the command where there is none)
    n_stbd: np.ndarray
    cmd_port: np.ndarray
    cmd_stbd: np.ndarray
    reported: bool  # n_* are ESC reports

    @property
    def u_r(self) -> np.ndarray:
        return self.u - self.u_c

    @property
    def v_r(self) -> np.ndarray:
        return self.v - self.v_c

    def parts(self, mask: np.ndarray) -> list[Series]:
        """The contiguous stretches where ``mask`` holds (a filter must not run across a cut)."""
        idx = np.flatnonzero(mask)
        if len(idx) == 0:
            return []
        return [
            Series(
                *(
                    getattr(self, f)[run]
                    for f in (
                        "t",
                        "segment",
                        "psi",
                        "u",
                        "v",
                        "r",
                        "u_c",
                        "v_c",
                        "n_port",
                        "n_stbd",
                        "cmd_port",
                        "cmd_stbd",
                    )
                ),
                self.reported,
            )
            for run in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
        ]


def manoeuvre_series(log: dict[str, np.ndarray], gap_s: float = 0.5, notes: list[str] | None = None) -> list[Series]:
    """The SYSID stretches of a log (rows whose ``sysid`` column is a segment), split wherever
    the log cannot be fitted across: a gap in time over ``gap_s``, a stamp that does not move
    forward, a row whose state or command is not a number, a stretch where an ESC that
    reported falls silent (no report, or the same value held while its command moves away).
    Stretches under MIN_SERIES_S are left out. What was cut, and why, is appended to ``notes``."""
    notes = [] if notes is None else notes
    seg = np.nan_to_num(log["sysid"]).astype(int)
    # the heave segments are the heave fit's (sitl.bringup.identify_heave): the horizontal model
    # is not excited there, and the vehicle below the surface is not the one this fit describes
    seg = np.where(np.isin(seg, [int(s) for s in HEAVE_SEGMENTS]), 0, seg)
    if not (seg > 0).any():
        raise IdentifyError("no identification manoeuvre in the log (the sysid column is 0 throughout: fly SYSID mode)")
    t_all = log["t"]
    finite = np.logical_and.reduce([np.isfinite(log[c]) for c in NEEDED])
    _note_cut(notes, seg, (seg > 0) & ~finite, "a state or command that is not a number")
    idx = np.flatnonzero((seg > 0) & finite)
    dt = np.diff(t_all[idx])
    if (dt <= 0.0).any():
        k = int(np.flatnonzero(dt <= 0.0)[0])
        notes.append(
            f"the log's time does not move forward {int((dt <= 0.0).sum())} times (first at t = "
            f"{t_all[idx[k]]:.2f} s, in {_segment(seg[idx[k]])}): the manoeuvre is split there"
        )
    breaks = np.flatnonzero((dt > gap_s) | (dt <= 0.0) | (np.diff(idx) > 1)) + 1
    ep, es = log.get("esc_rpm_port"), log.get("esc_rpm_stbd")
    out = []
    for part in np.split(idx, breaks):
        if ep is None or es is None:
            pieces, reported = [part], False
        else:
            silent = _esc_silent(ep[part], log["rpm_port"][part]) | _esc_silent(es[part], log["rpm_stbd"][part])
            reported = not silent.all()
            if reported and silent.any():
                _note_cut(notes, seg[part], silent, "an ESC that stopped reporting")
                pieces = [part[run] for run in _runs(~silent)]
            else:
                pieces = [part]
            if not reported and len(part) >= MIN_SERIES_S / CONTROL_STEP_S:
                notes.append(
                    f"no ESC reports in {_segment_names_of(seg[part])}: the commanded RPM is fitted "
                    "(the motors' lag is in the hull's coefficients)"
                )
        for piece in pieces:
            if len(piece) * CONTROL_STEP_S < MIN_SERIES_S:
                continue
            out.append(_series(log, piece, seg, reported))
    if not out:
        raise IdentifyError(
            f"no stretch of the manoeuvre in the log is long enough to fit (at least {MIN_SERIES_S:g} s "
            "without a gap" + "".join(f"; {n}" for n in notes) + ")"
        )
    return out


def _series(log: dict[str, np.ndarray], part: np.ndarray, seg: np.ndarray, reported: bool) -> Series:
    t = log["t"][part]
    u, v = _at_measurement(log, part, "nav_meas_age_ms", ("u", "v"))
    psi, r = _at_measurement(log, part, "att_meas_age_ms", ("psi", "r"))
    cn = np.nan_to_num(log["current_n"][part]) if "current_n" in log else np.zeros(len(part))
    ce = np.nan_to_num(log["current_e"][part]) if "current_e" in log else np.zeros(len(part))
    u_c, v_c = ne_to_body(cn, ce, psi)
    cp, cs = log["rpm_port"][part], log["rpm_stbd"][part]
    n_port = log["esc_rpm_port"][part] if reported else cp
    n_stbd = log["esc_rpm_stbd"][part] if reported else cs
    return Series(t, seg[part], psi, u, v, r, np.asarray(u_c), np.asarray(v_c), n_port, n_stbd, cp, cs, reported)


def _at_measurement(log: dict[str, np.ndarray], part: np.ndarray, age_column: str, columns: tuple[str, ...]):
    """The log's ``columns`` (heading unwrapped) at the ticks' times, interpolated between the
    samples at their measurement times (tick time less ``age_column``; at the tick without it)."""
    t = log["t"][part]
    age = log.get(age_column)
    tm = t - (np.nan_to_num(age[part]) * 1e-3 if age is not None else 0.0)
    # a new sample (a 5 Hz DVL repeats it for 10 ticks), later than every one before it
    new = np.r_[True, tm[1:] > np.maximum.accumulate(tm)[:-1] + 1e-6]
    out = []
    for c in columns:
        x = np.unwrap(log[c][part]) if c == "psi" else log[c][part]
        out.append(np.interp(t, tm[new], x[new]))
    return out


def _esc_silent(reported: np.ndarray, command: np.ndarray) -> np.ndarray:
    """Ticks where an ESC's report is missing, or frozen: the same value for ESC_FROZEN_S or
    more while the command stays over ESC_FROZEN_GAP_RPM from it (a live motor would have moved)."""
    missing = ~np.isfinite(reported)
    x = np.where(missing, np.nan, reported)
    run = np.cumsum(np.r_[True, ~(x[1:] == x[:-1])])  # NaN never equals: each missing tick its own run
    length = np.bincount(run)
    apart = np.bincount(run, weights=np.abs(command - x) <= ESC_FROZEN_GAP_RPM) == 0
    frozen = (length[run] * CONTROL_STEP_S >= ESC_FROZEN_S) & apart[run]
    return missing | frozen


def _runs(mask: np.ndarray) -> list[np.ndarray]:
    """Index runs where ``mask`` holds."""
    idx = np.flatnonzero(mask)
    return [r for r in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1) if len(r)]


def _segment(x: int) -> str:
    return Segment(int(x)).name if int(x) in Segment._value2member_map_ else f"segment {int(x)}"


def _segment_names_of(seg: np.ndarray) -> str:
    return ", ".join(_segment(x) for x in np.unique(seg[seg > 0]))


def _note_cut(notes: list[str], seg: np.ndarray, cut: np.ndarray, why: str) -> None:
    if cut.any():
        notes.append(f"{cut.sum() * CONTROL_STEP_S:.1f} s left out for {why} (in {_segment_names_of(seg[cut])})")


# -- the filter ---------------------------------------------------------------------------------
def _kernels(dt: float, sigma_s: float) -> tuple[np.ndarray, np.ndarray]:
    half = int(math.ceil(4.0 * sigma_s / dt))
    x = np.arange(-half, half + 1) * dt
    g = np.exp(-0.5 * (x / sigma_s) ** 2)
    g /= g.sum()
    dg = -x / sigma_s**2 * g  # d/dt of g: (g' * x)(t) = (g * x')(t)
    return g, dg


def _filt(x: np.ndarray, k: np.ndarray) -> np.ndarray:
    return np.convolve(x, k, mode="same")


# -- the regression -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Prior:
    """What the fit starts from and what it takes as known: a hull (the MkII, or the team's
    guess), the thrusters' coefficient ahead and their arm."""

    hull: Hull = field(default_factory=Hull)
    k: float = 80.0 / 2000.0**2  # N/rpm^2
    arm_m: float = 0.2
    max_rpm: float = 2000.0
    max_thrust_n: float = 80.0

    @classmethod
    def from_params(cls, p: Params, hull: Hull | None = None) -> Prior:
        return cls(
            hull or Hull(), p["THR_MAX_N"] / p["THR_MAX_RPM"] ** 2, p["MIX_ARM"], p["THR_MAX_RPM"], p["THR_MAX_N"]
        )

    def values(self) -> np.ndarray:
        h = self.hull
        return np.array(
            [h.m11, h.X_u, h.X_uu, ASTERN_PRIOR[0], h.m22, h.m26, h.m66, h.Y_r, h.Y_v, h.Y_vv, h.N_v, h.N_r, h.N_rr],
            float,
        )

    def sigmas(self) -> np.ndarray:
        v = np.abs(self.values()) * PRIOR_REL_SIGMA
        v[UNKNOWNS.index("astern_ratio")] = ASTERN_PRIOR[1]
        return np.maximum(v, 0.5)  # a prior of 0 still lets the data speak


def _thrust_terms(n: np.ndarray, dead_band: float) -> tuple[np.ndarray, np.ndarray]:
    """n|n| ahead and astern (0 in the dead band)."""
    q = n * np.abs(n) * (np.abs(n) >= dead_band)
    return np.maximum(q, 0.0), np.minimum(q, 0.0)


def _rows(s: Series, prior: Prior, dead_band: float, sigma_s: float, paper_term: bool, states=None):
    """([Phi surge, sway, yaw], [y ...]) of one series: the filtered equations, one row per tick
    away from the ends. ``states`` (u_r, v_r, r) replace the measured ones in Phi: the
    instruments, from the model simulated on the logged thrust."""
    n = len(s.t)
    dt = float(np.median(np.diff(s.t))) if n > 1 else CONTROL_STEP_S
    g, dg = _kernels(dt, sigma_s)
    f = lambda x: _filt(x, g)  # noqa: E731
    d = lambda x: _filt(x, dg)  # noqa: E731
    edge = len(g) // 2 + 1
    if n <= 2 * edge:  # a stretch shorter than the kernel gives no row away from its ends
        return [np.empty((0, len(UNKNOWNS)))] * 3, [np.empty(0)] * 3
    ur, vr, r = (s.u_r, s.v_r, s.r) if states is None else states
    pp, pm = _thrust_terms(s.n_port, dead_band)
    sp, sm = _thrust_terms(s.n_stbd, dead_band)
    k, arm, m = prior.k, prior.arm_m, prior.hull.m
    z = np.zeros(n)
    dur, dvr, dr = d(ur), d(vr), d(r)
    fur, fvr, fr = f(ur), f(vr), f(r)
    surge = [dur, fur, f(np.abs(ur) * ur), -k * f(pm + sm), z, z, z, z, z, z, z, z, z]
    sway = [f(ur * r), z, z, z, dvr, dr, z, -fr, fvr, f(np.abs(vr) * vr), z, z, z]
    yaw = [-f(ur * vr), z, z, -arm * k * f(pm - sm), f(ur * vr), dvr, dr, z, z, z, -fvr, fr, f(np.abs(r) * r)]
    y_surge = k * f(pp + sp)
    y_sway = -m * f(s.u_c * s.r) if paper_term else z
    y_yaw = arm * k * f(pp - sp)
    keep = np.zeros(n, bool)
    keep[edge : n - edge] = True
    keep &= s.segment != 0
    cols = [np.column_stack(c)[keep] for c in (surge, sway, yaw)]
    ys = [y[keep] for y in (y_surge, y_sway, y_yaw)]
    return cols, ys


def _corr_time(e: np.ndarray, max_lag: int = 400) -> float:
    """Integrated autocorrelation time of a residual, in samples (1 for white noise)."""
    e = e - e.mean()
    var = float(e @ e)
    if var <= 0:
        return 1.0
    tau = 1.0
    for lag in range(1, min(max_lag, len(e) // 4)):
        rho = float(e[:-lag] @ e[lag:]) / var
        if rho < 0.05:
            break
        tau += 2.0 * rho
    return tau


@dataclass
class Fit:
    theta: np.ndarray
    cov: np.ndarray
    cost: float  # the weighted data residual
    sigma_eq: np.ndarray  # residual standard deviation per equation (N, N, N m)
    weights: np.ndarray  # per equation: 1 / (sigma^2 x the residual's correlation time in rows)
    dead_band_rpm: float
    rows: int
    notes: list[str] = field(default_factory=list)  # what the fit could not do as designed, and what it did instead


def hull_of(theta: np.ndarray, prior: Prior, paper_term: bool = True) -> Hull:
    """The hull of the unknowns ``theta``; m and Iz are the prior's (weighed and guessed, not
    identified): the added masses take what the fit found beyond them."""
    h = prior.hull
    v = dict(zip(UNKNOWNS, (float(x) for x in theta)))
    return Hull(
        m=h.m,
        Iz=h.Iz,
        X_udot=h.m - v["m11"],
        Y_vdot=h.m - v["m22"],
        Y_rdot=-v["m26"],
        N_rdot=h.Iz - v["m66"],
        N_vdot=h.N_vdot,
        X_u=v["X_u"],
        X_uu=v["X_uu"],
        Y_v=v["Y_v"],
        Y_vv=v["Y_vv"],
        Y_r=v["Y_r"],
        N_v=v["N_v"],
        N_r=v["N_r"],
        N_rr=v["N_rr"],
        paper_current_term=paper_term,
    )


def thrust_of(n, k: float, astern: float, dead_band: float):
    """Thrust (N) at ``n`` rpm: k n|n| ahead, ``astern`` of it astern, none in the dead band."""
    q = k * n * np.abs(n) * (np.abs(n) >= dead_band)
    return np.where(n < 0.0, astern * q, q)


class Simulated(NamedTuple):
    """A hull's relative velocities simulated on a series' logged thrust (m/s, m/s, rad/s)."""

    u_r: np.ndarray
    v_r: np.ndarray
    r: np.ndarray
    departures: np.ndarray  # tick indices where the model left the measured motion and was restarted from it


def departure_bounds(series: list[Series]) -> tuple[float, float, float]:
    """How far (u_r, v_r, r) of a simulation may stray from the measured motion before it is
    taken to have left it: DEPARTURE_SHARE of each state's measured span, at least
    DEPARTURE_FLOOR (m/s, m/s, rad/s). A model that tracks a manoeuvre stays well inside; one
    that diverges (an unstable hull open loop, where the vehicle's own controller held it)
    crosses it within seconds, long before it overflows."""
    out = []
    for name, floor in zip(("u_r", "v_r", "r"), DEPARTURE_FLOOR):
        x = np.concatenate([getattr(s, name) for s in series])
        out.append(max(DEPARTURE_SHARE * float(np.ptp(x)), floor))
    return out[0], out[1], out[2]


def simulate_states(
    s: Series,
    hull: Hull,
    k: float,
    arm: float,
    astern: float,
    dead_band: float,
    reset_s: float = math.inf,
    bounds: tuple[float, float, float] | None = None,
) -> Simulated:
    """(u_r, v_r, r) of ``hull`` driven by the series' thrust and current (Heun, tick by tick),
    from its measured state at the start and every ``reset_s`` after; with ``bounds`` (see
    :func:`departure_bounds`) also wherever it strays farther than them from the measurement
    (or stops being finite): those ticks are the result's ``departures``."""
    tp, ts = thrust_of(s.n_port, k, astern, dead_band), thrust_of(s.n_stbd, k, astern, dead_band)
    tu, tr = tp + ts, arm * (tp - ts)
    n = len(s.t)
    out = np.empty((3, n))
    mu, mv, mr = s.u_r, s.v_r, s.r
    bounded = bounds is not None
    bu, bv, br = bounds if bounded else (math.inf, math.inf, math.inf)
    departures = []
    ur, vr, r = mu[0], mv[0], mr[0]
    t_reset = s.t[0]
    for j in range(n):
        if s.t[j] - t_reset >= reset_s:
            ur, vr, r, t_reset = mu[j], mv[j], mr[j], s.t[j]
        elif bounded and not (
            abs(ur - mu[j]) <= bu and abs(vr - mv[j]) <= bv and abs(r - mr[j]) <= br
        ):  # NaN fails too
            departures.append(j)
            ur, vr, r, t_reset = mu[j], mv[j], mr[j], s.t[j]
        out[0, j], out[1, j], out[2, j] = ur, vr, r
        if j == n - 1:
            break
        dt = s.t[j + 1] - s.t[j]
        a1 = accelerations(hull, ur, vr, r, tu[j], tr[j], s.u_c[j])
        a2 = accelerations(hull, ur + dt * a1[0], vr + dt * a1[1], r + dt * a1[2], tu[j], tr[j], s.u_c[j])
        ur += 0.5 * dt * (a1[0] + a2[0])
        vr += 0.5 * dt * (a1[1] + a2[1])
        r += 0.5 * dt * (a1[2] + a2[2])
    return Simulated(out[0], out[1], out[2], np.array(departures, int))


def instrument_hull(theta: np.ndarray, prior: Prior, paper_term: bool) -> Hull:
    """The hull the instruments are simulated with: the estimate's, made dissipative (its
    quadratic damping at least 0: with X_uu, Y_vv or N_rr below 0 an open-loop simulation runs
    away in finite time), or the prior's where the estimate's mass matrix is not positive
    definite. Any hull gives valid instruments (the measurement noise does not reach them);
    the closer to the vehicle, the stronger they are."""
    th = np.array(theta, float)
    for name in ("X_uu", "Y_vv", "N_rr"):
        th[UNKNOWNS.index(name)] = max(th[UNKNOWNS.index(name)], 0.0)
    if not _is_hull(th):
        th = prior.values()
    return hull_of(th, prior, paper_term)


def fit(
    series: list[Series],
    prior: Prior,
    dead_band: float = 0.0,
    sigma_s: float = FILTER_SIGMA_S,
    paper_term: bool = True,
    weights: np.ndarray | None = None,
    iv_passes: int = IV_PASSES,
) -> Fit:
    """The weighted least-squares fit with priors, then ``iv_passes`` instrumental-variable
    passes: the measured velocities in the regressors are noisy (they bias plain least squares
    towards zero: the masses came out 3-13 % low under a DVL's noise), so the normal equations
    are formed with the same regressors computed from the model simulated on the logged thrust,
    which the measurement noise does not reach. ``cost`` is the residuals' chi-square under
    ``weights`` per equation (default: the fit's own, 1 / (sigma^2 x correlation time)).

    The simulation restarts from the measurement wherever it leaves it (:func:`simulate_states`);
    a pass whose estimate is not finite, or not a hull (its mass matrix not positive definite),
    is not taken: the estimate before it is kept, and the fit's ``notes`` say so."""
    rows = [_rows(s, prior, dead_band, sigma_s, paper_term) for s in series]
    Phi = [np.vstack([r[0][e] for r in rows]) for e in range(3)]
    Y = [np.concatenate([r[1][e] for r in rows]) for e in range(3)]
    if len(Y[0]) < 100:
        raise IdentifyError("too few rows to fit")
    th0, s0 = prior.values(), prior.sigmas()
    P0 = np.diag(1.0 / s0**2)

    def solve(Z, w):
        A = P0.copy()
        b = P0 @ th0
        for e in range(3):
            A += w[e] * Z[e].T @ Phi[e]
            b += w[e] * Z[e].T @ Y[e]
        try:
            return np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            return np.full(len(th0), math.nan)

    def residual_weights(theta):
        res = [Y[e] - Phi[e] @ theta for e in range(3)]
        sig = np.array([max(float(np.std(r)), 1e-9) for r in res])
        tau = np.array([_corr_time(r) for r in res])
        return res, sig, 1.0 / (sig**2 * tau)

    w = np.ones(3)
    theta = th0.copy()
    for _ in range(3):  # weights from the residuals, then the fit again
        theta = solve(Phi, w)
        res, sig, w = residual_weights(theta)
    if not np.isfinite(theta).all():
        raise IdentifyError(
            f"the least-squares fit of {_segment_names(series)} is singular (the log's columns "
            "are constant or not finite)"
        )
    Z = Phi
    notes: list[str] = []
    bounds = departure_bounds(series)
    departed: dict[Segment, int] = {}
    for k in range(iv_passes):
        hull = instrument_hull(theta, prior, paper_term)
        a = float(np.clip(theta[UNKNOWNS.index("astern_ratio")], 0.05, 1.5))
        sims = [simulate_states(s, hull, prior.k, prior.arm_m, a, dead_band, IV_RESET_S, bounds) for s in series]
        Z_k = [
            np.vstack(z)
            for z in zip(*(_rows(s, prior, dead_band, sigma_s, paper_term, sim[:3])[0] for s, sim in zip(series, sims)))
        ]
        theta_k = solve(Z_k, w)
        if not _is_hull(theta_k):
            notes.append(
                f"instrumental-variable pass {k + 1} gave {_what_is_wrong(theta_k)}: the "
                f"{'least-squares' if k == 0 else 'previous pass'}' estimate is kept (the masses may "
                "be a few percent low under noisy velocities)"
            )
            break
        departed = _departures(series, sims)
        Z, theta = Z_k, theta_k
        res, sig, w = residual_weights(theta)
    if departed:
        seconds = sum(s.t[-1] - s.t[0] for s in series)
        total = sum(departed.values())
        if total > seconds / DEPARTURES_NOTED_S:
            notes.append(
                "the model left the measured motion open loop and was restarted from it "
                + ", ".join(f"{n} times in {seg.name}" for seg, n in departed.items())
                + " (an open-loop unstable hull where the vehicle's controller held it: the "
                "instruments are weaker there)"
            )
    A = P0.copy()
    B = P0.copy()
    for e in range(3):
        A += w[e] * Z[e].T @ Phi[e]
        B += w[e] * Z[e].T @ Z[e]
    Ainv = np.linalg.inv(A)
    cov = Ainv @ B @ Ainv.T  # the instrumental-variable estimator's (= (Phi' W Phi + P0)^-1 without them)
    ref = w if weights is None else weights
    cost = float(sum(ref[e] * (r @ r) for e, r in enumerate(res)))
    return Fit(theta, cov, cost, sig, w, dead_band, len(Y[0]), notes)


def _segment_names(series: list[Series]) -> str:
    return "the segments " + _segment_names_of(np.concatenate([s.segment for s in series]))


def _departures(series: list[Series], sims: list[Simulated]) -> dict[Segment, int]:
    out: dict[Segment, int] = {}
    for s, sim in zip(series, sims):
        for x in s.segment[sim.departures]:
            if int(x) in Segment._value2member_map_:
                out[Segment(int(x))] = out.get(Segment(int(x)), 0) + 1
    return out


def _is_hull(theta: np.ndarray) -> bool:
    return _what_is_wrong(theta) == ""


def _what_is_wrong(theta: np.ndarray) -> str:
    """'' for unknowns that make a hull, else what does not: non-finite values, or a mass
    matrix that is not positive definite."""
    bad = [n for n, x in zip(UNKNOWNS, theta) if not math.isfinite(x)]
    if bad:
        return "non-finite " + ", ".join(bad)
    v = dict(zip(UNKNOWNS, theta))
    if v["m11"] <= 0.0:
        return f"a surge mass m11 of {v['m11']:.3g} kg"
    if v["m22"] <= 0.0 or v["m22"] * v["m66"] <= v["m26"] ** 2:
        masses = f"m22 {v['m22']:.3g}, m26 {v['m26']:.3g}, m66 {v['m66']:.3g}"
        return f"a sway-yaw mass matrix that is not positive definite ({masses})"
    return ""


# -- the thrusters' lag -------------------------------------------------------------------------
def fit_lag(series: list[Series]) -> tuple[float, float, int, int]:
    """(spin-up, spin-down) first-order time constants (s) from the commanded and reported RPM,
    and how many ticks each rests on; NaN where there are no ESC reports or too few."""
    ups, downs = ([], []), ([], [])
    for s in series:
        if not s.reported:
            continue
        dt = float(np.median(np.diff(s.t)))
        for cmd, n in ((s.cmd_port, s.n_port), (s.cmd_stbd, s.n_stbd)):
            gap = cmd[:-1] - n[:-1]
            step = n[1:] - n[:-1]
            big = np.abs(gap) > 50.0  # rpm: below it the report's resolution and noise dominate
            up = big & (cmd[:-1] * n[:-1] >= 0.0) & (np.abs(cmd[:-1]) > np.abs(n[:-1]))
            down = big & ~up
            for sel, acc in ((up, ups), (down, downs)):
                acc[0].append(gap[sel])
                acc[1].append(step[sel])

    def tau(acc) -> tuple[float, int]:
        if not acc[0]:
            return math.nan, 0
        g, st = np.concatenate(acc[0]), np.concatenate(acc[1])
        if len(g) < 20:
            return math.nan, len(g)
        alpha = float(g @ st) / float(g @ g)  # step = alpha * gap, alpha = 1 - exp(-dt/tau)
        if not 0.0 < alpha < 1.0:
            return math.nan, len(g)
        return -dt / math.log(1.0 - alpha), len(g)

    (tu, nu), (td, nd) = tau(ups), tau(downs)
    return tu, td, nu, nd


# -- the result ---------------------------------------------------------------------------------
@dataclass
class Identification:
    prior: Prior
    fit: Fit
    tau_up_s: float
    tau_down_s: float
    lag_ticks: tuple[int, int]
    validation: dict[str, float]  # rms_u, rms_v (m/s), rms_r (rad/s) on the held-out segment
    seconds: float  # of manoeuvre fitted
    paper_term: bool
    # which current term, from where (manoeuvre, prior or given), and each one's chi-square
    current_term: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)  # what the fit could not do as designed (printed as warnings)

    def value(self, name: str) -> float:
        return float(self.fit.theta[UNKNOWNS.index(name)])

    def se(self, name: str) -> float:
        i = UNKNOWNS.index(name)
        return float(math.sqrt(self.fit.cov[i, i]))

    def identified(self, name: str) -> bool:
        i = UNKNOWNS.index(name)
        return self.se(name) < IDENTIFIED_SHARE * float(self.prior.sigmas()[i])

    def hull(self) -> Hull:
        return hull_of(self.fit.theta, self.prior, self.paper_term)

    def current_term_text(self) -> str:
        """Which current term and why, e.g. 'paper (from the manoeuvre; chi-square 689 paper, 2048 textbook)'."""
        c = self.current_term
        why = f"; chi-square {c['chi2_paper']:g} paper, {c['chi2_textbook']:g} textbook" if "chi2_paper" in c else ""
        return f"{c.get('term', '?')} (from the {c.get('from', '?')}{why})"

    def b0(self) -> dict[str, tuple[float, float]]:
        """The controllers' input gains with standard errors (delta method): surge 1/m11, yaw
        m22 / (m22 m66 - m26^2)."""
        th, cov = self.fit.theta, self.fit.cov
        i11, i22, i26, i66 = (UNKNOWNS.index(n) for n in ("m11", "m22", "m26", "m66"))
        m11, m22, m26, m66 = th[i11], th[i22], th[i26], th[i66]
        b_s = 1.0 / m11
        se_s = math.sqrt(cov[i11, i11]) / m11**2
        det = m22 * m66 - m26**2
        b_y = m22 / det
        grad = np.zeros(len(th))
        grad[i22] = (det - m22 * m66) / det**2
        grad[i66] = -m22 * m22 / det**2
        grad[i26] = 2.0 * m22 * m26 / det**2
        se_y = math.sqrt(float(grad @ cov @ grad))
        return {"surge": (b_s, se_s), "yaw": (b_y, se_y)}

    def d11(self, u: float = 1.0) -> tuple[float, float]:
        """Surge damping X_u + X_uu |u| at ``u`` (kg/s) and its standard error."""
        return self._lin("X_u", "X_uu", u)

    def d66(self, r: float = 0.2) -> tuple[float, float]:
        """Yaw damping N_r + N_rr |r| at ``r`` (kg m^2/s) and its standard error."""
        return self._lin("N_r", "N_rr", r)

    def _lin(self, a: str, b: str, x: float) -> tuple[float, float]:
        ia, ib = UNKNOWNS.index(a), UNKNOWNS.index(b)
        g = np.zeros(len(UNKNOWNS))
        g[ia], g[ib] = 1.0, abs(x)
        return float(g @ self.fit.theta), math.sqrt(float(g @ self.fit.cov @ g))

    def table(self) -> str:
        lines = [f"{'unknown':<13s} {'value':>10s} {'std err':>9s} {'prior':>9s}  from"]
        pv = self.prior.values()
        for i, n in enumerate(UNKNOWNS):
            lines.append(
                f"{n:<13s} {self.value(n):10.4g} {self.se(n):9.2g} {pv[i]:9.4g}  "
                f"{'the manoeuvre' if self.identified(n) else 'the prior (not excited enough)'}"
            )
        b = self.b0()
        d11, d66 = self.d11(), self.d66()
        lines += [
            f"{'b0 surge':<13s} {b['surge'][0]:10.4g} {b['surge'][1]:9.2g}  (1/m11; ADS_B0)",
            f"{'b0 yaw':<13s} {b['yaw'][0]:10.4g} {b['yaw'][1]:9.2g}  (m22/(m22 m66 - m26^2); ADH_B0)",
            f"{'d11 at 1 m/s':<13s} {d11[0]:10.4g} {d11[1]:9.2g}",
            f"{'d66 at 0.2/s':<13s} {d66[0]:10.4g} {d66[1]:9.2g}",
            f"{'dead band':<13s} {self.fit.dead_band_rpm:10.0f} rpm",
            f"{'current term':<13s} {self.current_term_text()}",
            f"{'spin-up':<13s} {self.tau_up_s:10.3f} s   ({self.lag_ticks[0]} ticks)",
            f"{'spin-down':<13s} {self.tau_down_s:10.3f} s   ({self.lag_ticks[1]} ticks)",
        ]
        v = self.validation
        if v:
            lines.append(
                f"validation on the held-out {HELD_OUT.name.lower()} ({v['windows']:.0f} windows of "
                f"{VALIDATION_WINDOW_S:g} s): RMS u {v['rms_u']:.3f} m/s, v {v['rms_v']:.3f} m/s, "
                f"r {math.degrees(v['rms_r']):.2f} deg/s"
            )
        return "\n".join(lines)


def choose_current_term(held: list[Series], prior: Prior, sigma_s: float = FILTER_SIGMA_S) -> dict:
    """The current term (the paper's -m u_c r in the sway equation, or the textbook's none) that
    fits the manoeuvre: both fitted (plain least squares, no dead band), their chi-squares under
    the same weights; the prior's unless the other is CURRENT_TERM_CHI2 better. In still water
    u_c = 0 and the two are the same equations: the prior's it is."""
    paper = fit(held, prior, 0.0, sigma_s, True, iv_passes=0)
    textbook = fit(held, prior, 0.0, sigma_s, False, paper.weights, iv_passes=0)
    shown = abs(paper.cost - textbook.cost) > CURRENT_TERM_CHI2
    chosen = paper.cost < textbook.cost if shown else bool(prior.hull.paper_current_term)
    return {
        "term": "paper" if chosen else "textbook",
        "from": "manoeuvre" if shown else "prior",
        "chi2_paper": round(paper.cost, 1),
        "chi2_textbook": round(textbook.cost, 1),
    }


def identify(
    log: dict[str, np.ndarray], prior: Prior, paper_term: bool | None = None, sigma_s: float = FILTER_SIGMA_S
) -> Identification:
    """Fit the hull and thrusters to a log holding one or more SYSID manoeuvres; the current
    term as given, or (None) the one the manoeuvre shows (:func:`choose_current_term`).

    BLAS runs on one thread: the fit's products are 13 columns wide, where more threads only
    wait on each other, and on a machine whose other core is busy they spin (the fit took 3x
    as long there, measured)."""
    with threadpool_limits(limits=1, user_api="blas"):
        return _identify(log, prior, paper_term, sigma_s)


def _identify(log: dict[str, np.ndarray], prior: Prior, paper_term: bool | None, sigma_s: float) -> Identification:
    notes: list[str] = []
    series = manoeuvre_series(log, notes=notes)
    held = [p for s in series for p in s.parts(s.segment != HELD_OUT)]
    if paper_term is None:
        term = choose_current_term(held, prior, sigma_s)
        paper_term = term["term"] == "paper"
    else:
        term = {"term": "paper" if paper_term else "textbook", "from": "given"}
    scale = None  # every dead band's residuals against the first fit's weights
    fits = []
    for db in DEAD_BANDS_RPM:  # the search by plain least squares; the instruments once it is chosen
        f = fit(held, prior, db, sigma_s, paper_term, scale, iv_passes=0)
        scale = f.weights if scale is None else scale
        fits.append(f)
    least = min(f.cost for f in fits)
    db = next(
        f for f in fits if f.cost <= least + DEAD_BAND_CHI2
    ).dead_band_rpm  # the smallest the data cannot tell from the best
    best = fit(held, prior, db, sigma_s, paper_term)
    tu, td, nu, nd = fit_lag(series)
    ident = Identification(
        prior, best, tu, td, (nu, nd), {}, float(sum(s.t[-1] - s.t[0] for s in series)), paper_term, term
    )
    ident.validation = validate(
        ident, [p for s in series for p in s.parts(s.segment == HELD_OUT)], departure_bounds(series)
    )
    ident.fit = fit(series, prior, best.dead_band_rpm, sigma_s, paper_term)  # the result: all the data
    ident.notes = list(dict.fromkeys(notes + best.notes + ident.fit.notes))
    if ident.validation.get("departures"):
        ident.notes.append(
            f"the identified model left the held-out {HELD_OUT.name.lower()}'s measured motion "
            f"{ident.validation['departures']:.0f} times open loop (restarted from it each time)"
        )
    _refuse_unless_finite(ident, series)
    from_prior = [n for n in UNKNOWNS if not ident.identified(n)]
    if len(from_prior) == len(UNKNOWNS):
        raise IdentifyError(
            f"the manoeuvre in the log ({_segment_names(series)}) excited none of the unknowns: "
            "every coefficient would be the prior's; no vehicle file written"
        )
    unexcited = [n for n in ("m11", "m22", "m66") if n in from_prior]
    if unexcited:
        ident.notes.append(
            f"{', '.join(unexcited)} are the prior's: the manoeuvre in the log "
            f"({_segment_names(series)}) did not excite them"
        )
    return ident


def _refuse_unless_finite(ident: Identification, series: list[Series]) -> None:
    """An IdentifyError unless every figure a vehicle file takes is finite."""
    figures = {n: (ident.value(n), ident.se(n)) for n in UNKNOWNS}
    b = ident.b0()
    figures.update({"b0 surge": b["surge"], "b0 yaw": b["yaw"], "d11": ident.d11(), "d66": ident.d66()})
    bad = [n for n, (v, se) in figures.items() if not (math.isfinite(v) and math.isfinite(se))]
    wrong = _what_is_wrong(ident.fit.theta)
    if bad or wrong:
        raise IdentifyError(
            f"the fit of {_segment_names(series)} gave {wrong or 'non-finite ' + ', '.join(bad)}: "
            "no vehicle file written" + "".join(f"; {n}" for n in ident.notes)
        )


def validate(
    ident: Identification, series: list[Series], bounds: tuple[float, float, float] | None = None
) -> dict[str, float]:
    """Simulate the identified model from the logged thrust and current over windows of
    VALIDATION_WINDOW_S, each from the measured state; RMS against the measurement, and how
    many times it left the measurement by more than ``bounds`` (and was restarted from it)."""
    hull = ident.hull()
    eu, ev, er = [], [], []
    windows = departures = 0
    for s in series:
        if len(s.t) < 50:
            continue
        ur, vr, r, dep = simulate_states(
            s,
            hull,
            ident.prior.k,
            ident.prior.arm_m,
            ident.value("astern_ratio"),
            ident.fit.dead_band_rpm,
            VALIDATION_WINDOW_S,
            bounds,
        )
        eu.append(ur + s.u_c - s.u)
        ev.append(vr + s.v_c - s.v)
        er.append(r - s.r)
        windows += int(math.ceil((s.t[-1] - s.t[0]) / VALIDATION_WINDOW_S))
        departures += len(dep)
    if not eu:
        return {}
    rms = lambda e: float(np.sqrt(np.mean(np.square(np.concatenate(e)))))  # noqa: E731
    return {
        "rms_u": rms(eu),
        "rms_v": rms(ev),
        "rms_r": rms(er),
        "windows": float(windows),
        "departures": float(departures),
    }
