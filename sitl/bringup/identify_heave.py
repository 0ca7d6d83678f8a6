"""Heave from the SYSID manoeuvre's heave segment: added mass, damping, net buoyancy, b0. Pure.

The model is the autopilot's (core.model.heave): m33 w' + Z_w w + Z_ww |w| w + B_net = tau_z,
m33 = m - Z_wdot. The control log gives the depth (the pressure sensor's, at its rate, held
between samples: taken where it changes and interpolated, so the hold's half-interval lag does
not bias the added mass) and the vertical thruster's commanded thrust, passed through the
motor's lag (``lag_s``, the vertical thruster's time constant). Depth is smoothed and
differentiated with Gaussian kernels (sigma ``sigma_s``) twice, so w and w' carry the same
filter, and the thrust is filtered the same way; the four coefficients come by least squares
on the first 2/3 of the segment, with standard errors from the residual's variance inflated by
its correlation time (the filter makes neighbouring rows alike). Held out: the last third,
flown by the fitted model and by the prior from the measured state in 5 s windows under the
logged thrust: the depth error of each (m RMS).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.core.guidance.sysid import Segment
from autopilot.core.model.heave import Heave
from sitl.bringup.identify import IdentifyError, _corr_time, _filt, _kernels
from sitl.plant.heave import heave_step

NAMES = ("m33", "Z_w", "Z_ww", "net_buoyancy_n")
SIGMA_S = 0.5  # s, the Gaussian kernels' width
WINDOW_S = 5.0  # s, each validation window
MIN_DEPTH_M = 0.3  # rows shallower than this are not used (the surface stops the hull)


@dataclass
class HeaveFit:
    values: dict[str, float]
    se: dict[str, float]
    samples: int
    seconds: float
    rms_fit_m: float = math.nan  # held out: the fitted model's depth error (m RMS over 5 s windows)
    rms_prior_m: float = math.nan  # ... the prior's

    def heave(self, m: float) -> Heave:
        """The identified heave of a hull of mass ``m`` (kg)."""
        v = self.values
        return Heave(m, m - v["m33"], v["Z_w"], v["Z_ww"], v["net_buoyancy_n"], assumed=False)

    @property
    def b0(self) -> tuple[float, float]:
        """(1/m33, its standard error): the depth loop's ADZ_B0."""
        m33, se = self.values["m33"], self.se["m33"]
        return 1.0 / m33, se / m33**2

    def table(self) -> str:
        lines = ["| coefficient | value | standard error |", "|---|---|---|"]
        lines += [f"| {k} | {self.values[k]:.4g} | {self.se[k]:.2g} |" for k in NAMES]
        b, se = self.b0
        lines.append(f"| b0 = 1/m33 (ADZ_B0) | {b:.5g} | {se:.2g} |")
        return "\n".join(lines)


def heave_rows(log: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, depth, thrust) of the HEAVE segment's rows (armed, depth known, below MIN_DEPTH_M)."""
    for c in ("t", "sysid", "depth", "thrust_vert"):
        if c not in log:
            raise IdentifyError(f"the control log has no {c} column: not a log with depth")
    sel = (log["sysid"] == int(Segment.HEAVE)) & np.isfinite(log["depth"]) & (log["depth"] > MIN_DEPTH_M)
    return log["t"][sel], log["depth"][sel], log["thrust_vert"][sel]


def unheld(t: np.ndarray, z: np.ndarray) -> np.ndarray:
    """A sample-and-hold signal as its samples joined by straight lines (each where it first appears)."""
    new = np.r_[True, np.diff(z) != 0.0]
    return np.interp(t, t[new], z[new])


def lagged(tau: np.ndarray, dt: float, lag_s: float) -> np.ndarray:
    """The commanded thrust through a first-order motor lag of ``lag_s`` (0: as commanded)."""
    if lag_s <= 0.0:
        return tau
    a = 1.0 - math.exp(-dt / lag_s)
    out = np.empty_like(tau)
    y = float(tau[0])
    for k, u in enumerate(tau):
        out[k] = y
        y += a * (float(u) - y)
    return out


def fit_heave(
    t: np.ndarray,
    z: np.ndarray,
    tau: np.ndarray,
    prior: Heave,
    sigma_s: float = SIGMA_S,
    lag_s: float = 0.1,
) -> HeaveFit:
    """The four coefficients from one contiguous heave segment; IdentifyError if it is too short."""
    if len(t) < 20.0 / 0.02:
        raise IdentifyError(f"the heave segment has {len(t)} usable rows (at least 20 s are needed)")
    dt = float(np.median(np.diff(t)))
    z = unheld(t, z)
    tau = lagged(np.asarray(tau, float), dt, lag_s)
    g, dg = _kernels(dt, sigma_s)
    edge = len(g)
    w = _filt(_filt(z, dg), g)
    wd = _filt(_filt(z, dg), dg)
    f = _filt(_filt(tau, g), g)
    X = np.c_[wd, w, np.abs(w) * w, np.ones_like(w)]
    n = len(t)
    cut = int(n * 2 / 3)
    rows = slice(edge, cut - edge)
    theta, *_ = np.linalg.lstsq(X[rows], f[rows], rcond=None)
    e = f[rows] - X[rows] @ theta
    dof = max(1, len(e) - len(theta))
    cov = (e @ e / dof) * np.linalg.inv(X[rows].T @ X[rows]) * _corr_time(e)
    fit = HeaveFit(
        dict(zip(NAMES, (float(x) for x in theta))),
        dict(zip(NAMES, (float(x) for x in np.sqrt(np.diag(cov))))),
        len(e),
        float(t[cut] - t[0]),
    )
    if not fit.values["m33"] > 0:
        raise IdentifyError(f"the heave fit gives m - Z_wdot = {fit.values['m33']:.3g} kg: not a hull")
    held = slice(cut + edge, n - edge)
    fit.rms_fit_m = _window_rms(t[held], z[held], w[held], tau[held], fit.heave(prior.m))
    fit.rms_prior_m = _window_rms(t[held], z[held], w[held], tau[held], prior)
    return fit


def _window_rms(t, z, w, tau, hv: Heave) -> float:
    """Depth error (m RMS) of ``hv`` flown in WINDOW_S windows from the measured depth and rate."""
    if len(t) < 2:
        return math.nan
    dt = float(np.median(np.diff(t)))
    per = max(2, int(round(WINDOW_S / dt)))
    errs = []
    for a in range(0, len(t) - per + 1, per):
        zz, ww = float(z[a]), float(w[a])
        for k in range(a + 1, a + per):
            ww, zz = heave_step(hv, ww, zz, float(tau[k - 1]), dt, 1e6)
            errs.append(zz - z[k])
    return float(np.sqrt(np.mean(np.square(errs)))) if errs else math.nan
