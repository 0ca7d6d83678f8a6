"""The fast simulator's one vehicle with its controllers' usual tick compiled
(sitl.sim.compiled_vehicle) against the core's own code: the same numbers, to the bit."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.control.ds_adrc import DsAdrcHeading, DsAdrcSurge
from autopilot.core.guidance.los import WaypointGuidance
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from sitl.plant import compiled_model
from sitl.plant.sensors import IDEAL, NavConditions
from sitl.scenarios.scenario import load_scenario
from sitl.sim import closed_loop, compiled_vehicle

pytestmark = pytest.mark.skipif(not compiled_model.AVAILABLE, reason="numba not installed (pip install .[jit])")
H = 0.02
COMPILED = compiled_vehicle.vehicle_backend()
# noisy navigation without latency: the observers' schedule lowers their bandwidth (scale < 1)
NOISY = NavConditions("noisy", heading_sigma_deg=1.0, velocity_sigma_ms=0.05, yaw_rate_sigma_dps=0.5)


def counted() -> tuple[LaneBackend, dict[str, int]]:
    calls = dict.fromkeys(LaneBackend.TICKS, 0)

    def wrap(name):
        def call(*args):
            calls[name] += 1
            return getattr(COMPILED, name)(*args)

        return call

    return LaneBackend(**{name: wrap(name) for name in LaneBackend.TICKS}), calls


def fly(monkeypatch, scenario, nav, backend):
    monkeypatch.setattr(closed_loop.compiled_vehicle, "vehicle_backend", lambda: backend)
    return closed_loop.simulate(scenario, "ds-adrc", nav=nav)


@pytest.mark.parametrize(
    ("name", "nav"), [("paper-disturbance", IDEAL), ("paper-dive", IDEAL), ("paper-disturbance", NOISY)]
)
def test_a_run_with_the_compiled_ticks_is_the_reference_run_to_the_bit(monkeypatch, name, nav):
    scenario = replace(load_scenario(name), max_time_s=60.0)
    ref = fly(monkeypatch, scenario, nav, REFERENCE)
    backend, calls = counted()
    got = fly(monkeypatch, scenario, nav, backend)
    steps = len(ref.log["t"])
    assert all(n > 0.9 * steps for n in calls.values()), calls  # the kernels flew it
    for column, want in ref.log.items():
        np.testing.assert_array_equal(got.log[column], want, err_msg=column)
    assert repr(got.metrics) == repr(ref.metrics) and repr(got.depth) == repr(ref.depth)


def _states(ctl) -> tuple:
    td, eso, st = ctl.td, ctl.eso, ctl.stats
    own = (ctl.alpha, ctl.tau_now, eso.z3) if isinstance(ctl, DsAdrcHeading) else (ctl.z2_avg, ctl.tau_now, ctl._hold)
    stats = (st.t1, st.t0, st.y1, st.y0, st.chain, st.n_int, st.n_d, st.interval_s, st.abs_d)
    info = tuple(getattr(ctl.info, f) for f in ctl.info.__slots__)
    return (td.v1, td.v2, eso.z1, eso.z2, eso.y_prev, eso.t_obs, eso.scale, ctl.t_prev) + own + stats + info


@pytest.mark.parametrize(
    ("cls", "feedback"), [(DsAdrcHeading, 0), (DsAdrcHeading, 1), (DsAdrcSurge, 0), (DsAdrcSurge, 1)]
)
def test_a_controller_with_the_compiled_tick_steps_as_the_reference(cls, feedback):
    """Noisy samples on time (the schedule lowers the bandwidth), a held sample, a late one, a jump
    of the reference, and a measurement whose law overflows: state and info the same after every
    step, the compiled tick taken on the usual ones and nowhere else."""
    backend, calls = counted()
    p = Params().replace(ADH_FB_EST=feedback, ADS_FB_EST=feedback)
    ref, got = cls(p), cls(p, backend)
    rng = np.random.default_rng(7)
    y, t_meas = 0.3, 0.0
    for ctl in (ref, got):
        if cls is DsAdrcHeading:
            ctl.reset(y, 0.0, 0.0)
        else:
            ctl.reset(y, 0.0)
    usual = invalid = 0
    lowest = 1.0
    for k in range(1, 700):
        t = k * H
        if k % 97 == 0:  # a held sample: the one before again
            pass
        elif k % 89 == 0:  # a late one
            t_meas = t - 0.05
        else:
            t_meas = t
            y = 0.3 + 0.2 * math.sin(0.05 * t) + float(rng.normal(0.0, 0.2))
        ref_in = 2.0 if k < 350 else -1.0
        applied = float(rng.normal(0.0, 5.0))
        huge = 600 <= k < 603  # finite, but the law's arithmetic overflows (the rate; the speed)
        before = calls["heading_tick"] + calls["surge_tick"]
        for ctl in (ref, got):
            if cls is DsAdrcHeading:
                out = ctl.step(ref_in, y, 1.7e308 if huge else 0.01, applied, H, t, t_meas)
            else:
                out = ctl.step(ref_in, 1.7e308 if huge else y, applied, H, t, t_meas, True)
            if ctl is ref:
                want = out
        usual += calls["heading_tick"] + calls["surge_tick"] - before
        invalid += got.info.valid is False
        lowest = min(lowest, got.eso.scale)
        assert repr(out) == repr(want), k
        assert repr(_states(got)) == repr(_states(ref)), k
    assert 600 < usual < 699  # the usual ticks compiled; the held, late and first ones not
    assert invalid > 0 or (cls is DsAdrcHeading and feedback)  # (the rate does not enter the law fed back)
    assert lowest < 1.0  # (the schedule lowered the bandwidth)


@pytest.mark.parametrize(
    "params",
    [
        {"WP_FILLET": 0},  # the paper's legs: first-order crab filter, a waypoint passed is reached
        {"WP_FILLET": 0, "LOS_SS_ORDER": 2, "WP_PASS": 0, "LOS_DELTA": 3.0},
        {"WP_FILLET": 0, "LOS_SS_TAU": 0.0, "WP_SPEED": 0.8},
        {"WP_FILLET": 1},  # corner arcs: the step's own code throughout
    ],
)
def test_the_guidance_with_the_compiled_tick_steps_as_the_reference(params):
    """A vehicle driven along and across four legs (waypoint radius and speed given for some,
    NaN for the others), past the last: state and info the same every step; the compiled tick
    flies the legs and leaves the switches and the route's end to the step's own code."""
    backend, calls = counted()
    p = Params().replace(**params)
    ref, got = WaypointGuidance(p), WaypointGuidance(p, backend)
    wps = (np.array([40.0, 40.0, 0.0, -10.0]), np.array([0.0, 30.0, 30.0, -5.0]))
    for g in (ref, got):
        g.start(0.0, 0.0, *wps, radius=np.array([np.nan, 2.0, np.nan, 4.0]), speed=np.array([1.2, np.nan, 0.5, np.nan]))
    rng = np.random.default_rng(3)
    x = y = 0.0
    switches = 0
    for k in range(6000):
        g_ref = ref.step(x, y, 0.8, 0.05, H, None if k % 3 else 0.9)
        info_ref = tuple(getattr(g_ref, f) for f in g_ref.__slots__)
        g_got = got.step(x, y, 0.8, 0.05, H, None if k % 3 else 0.9)
        info_got = tuple(getattr(g_got, f) for f in g_got.__slots__)
        assert repr(info_got) == repr(info_ref), k
        assert repr((got.k, got.complete, got.beta_f, got.beta_f1, got.beta_hat)) == repr(
            (ref.k, ref.complete, ref.beta_f, ref.beta_f1, ref.beta_hat)
        ), k
        switches += bool(g_ref.switched)
        x += H * math.cos(g_ref.psi_d) * 2.0 + float(rng.normal(0.0, 0.01))  # heads where it is told
        y += H * math.sin(g_ref.psi_d) * 2.0 + float(rng.normal(0.0, 0.01))
    assert ref.complete and switches == 4
    if params["WP_FILLET"]:
        assert calls["guidance_tick"] == 0
    else:
        assert 0.9 * 6000 < calls["guidance_tick"] <= 6000
