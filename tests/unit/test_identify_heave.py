"""The heave fit (sitl.bringup.identify_heave) on the SYSID heave segment flown by the depth loop
against a heave plant whose coefficients differ from the prior's: recovered within their
standard errors' reach, and the fitted model flies the held-out part better than the prior."""

from __future__ import annotations

import random
from dataclasses import replace

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.control.depth import DepthLoop, DepthSample
from autopilot.core.guidance.sysid import DURATION_S, TOTAL_S, Manoeuvre, Segment, SysidSettings
from autopilot.core.model.heave import Heave
from sitl.bringup.identify import IdentifyError
from sitl.bringup.identify_heave import fit_heave, heave_rows
from sitl.plant.heave import heave_step
from sitl.plant.thrusters import VerticalThruster

H = 0.02
TRUE = replace(Heave(), Z_wdot=-30.0, Z_w=15.0, Z_ww=150.0, net_buoyancy_n=3.0)


def flown_log(hv: Heave, noise_m: float = 0.002, seed: int = 2) -> dict:
    """The DIVE and HEAVE segments as the SYSID mode flies them (depth loop + PRBS), logged as
    the control log's columns: t, sysid, depth (10 Hz samples, held), thrust_vert."""
    p = Params()
    m = Manoeuvre(SysidSettings.from_params(p), 0.0, 0.0, heave=True)
    loop, thr, rng = DepthLoop(p), VerticalThruster(), random.Random(seed)
    z = w = 0.0
    sample = DepthSample(0.0, 0.0)
    log = {"t": [], "sysid": [], "depth": [], "thrust_vert": []}
    t = TOTAL_S
    for k in range(int((DURATION_S[Segment.DIVE] + DURATION_S[Segment.HEAVE]) / H)):
        t = TOTAL_S + k * H
        if k % 5 == 0:
            sample = DepthSample(z + rng.gauss(0.0, noise_m), t)
        ex = m.step(t, 0.0, 0.0)
        out = loop.step(ex.depth_d, sample, t, H, ex.tau_z)
        force = thr.step(out.rpm, H)
        w, z = heave_step(hv, w, z, force, H, 30.0)
        for c, v in (
            ("t", t),
            ("sysid", int(ex.segment)),
            ("depth", sample.depth_m),
            ("thrust_vert", out.applied.tau_z_n),
        ):
            log[c].append(v)
    return {c: np.array(v, float) for c, v in log.items()}


def test_the_heave_coefficients_are_recovered_from_the_heave_segment():
    fit = fit_heave(*heave_rows(flown_log(TRUE)), Heave())
    want = {"m33": TRUE.m33, "Z_w": TRUE.Z_w, "Z_ww": TRUE.Z_ww, "net_buoyancy_n": TRUE.net_buoyancy_n}
    for k, v in want.items():
        assert fit.values[k] == pytest.approx(v, abs=max(4.0 * fit.se[k], 0.1 * abs(v))), (k, fit.values, fit.se)
    assert fit.b0[0] == pytest.approx(1.0 / TRUE.m33, rel=0.1)
    assert fit.rms_fit_m < fit.rms_prior_m  # the held-out third, flown better by the fit
    assert "ADZ_B0" in fit.table()


def test_a_log_without_the_heave_segment_is_refused_with_its_reason():
    log = flown_log(TRUE)
    log["sysid"][:] = int(Segment.SPIN)
    with pytest.raises(IdentifyError, match="usable rows"):
        fit_heave(*heave_rows(log), Heave())
    del log["depth"]
    with pytest.raises(IdentifyError, match="no depth column"):
        heave_rows(log)


def test_the_horizontal_fit_leaves_the_heave_segments_to_the_heave_fit():
    """A log of SPIN then DIVE and HEAVE (as the manoeuvre flies with a depth): the horizontal
    fit's stretches end where SPIN does (the vehicle at depth, at rest, is not what it fits)."""
    from sitl.bringup.identify import manoeuvre_series

    n = 1500  # 30 s of each
    seg = np.r_[np.full(n, int(Segment.SPIN)), np.full(n, int(Segment.DIVE)), np.full(n, int(Segment.HEAVE))]
    t = np.arange(len(seg)) * H
    log = {c: np.zeros(len(seg)) for c in ("psi", "u", "v", "r", "rpm_port", "rpm_stbd")}
    log.update(t=t, sysid=seg.astype(float))
    series = manoeuvre_series(log)
    assert series and all(set(np.unique(s.segment)) == {int(Segment.SPIN)} for s in series)
    assert max(s.t[-1] for s in series) < n * H
