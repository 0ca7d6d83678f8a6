"""The depth loop (core.control.depth) on the heave plant (sitl.plant.heave) with a Bar30's
rate and noise: the issue's step figures, the TD's speed limits, the observer's estimate of the
net buoyancy, anti-windup, and no thrust on a stale depth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.control.depth import DepthLoop, DepthSample
from autopilot.core.model.heave import Heave
from autopilot.core.vehicle.thruster_health import ThrusterHealth
from sitl.sim.depth_steps import fly_depth

H = 0.02


def fly(params: Params, targets, t_end: float, **kw):
    """sitl.sim.depth_steps.fly_depth as a dict of arrays: t, z, tau, v2, z3."""
    r = fly_depth(params, targets, t_end, **kw)
    return {"t": r.t, "z": r.z, "tau": r.tau, "v2": r.v2, "z3": r.z3}


def hard_reversals_per_min(tau):
    return ThrusterHealth.from_series(np.c_[tau, 0.0 * tau], 20.0, H).reversals_per_min[0]


@pytest.mark.parametrize("controller", ["ds-adrc", "pid"])
def test_depth_steps_0_5_2_meet_the_issue_figures(controller):
    """0 -> 5 -> 2 m with a Bar30 at 10 Hz (2 mm noise, 50 ms late) and a slow vertical push of
    1 N: overshoot <= 5 %, steady error <= 0.05 m, <= 3 hard reversals a minute."""
    p = Params().replace(DEPTH_CTRL=controller)
    r = fly(p, lambda t: 5.0 if t < 120 else 2.0, 240.0, latency_s=0.05, disturbance=lambda t: math.sin(0.2 * t))
    t, z = r["t"], r["z"]
    first, second = z[t < 120], z[t >= 120]
    assert (first.max() - 5.0) / 5.0 <= 0.05
    assert (2.0 - second.min()) / 3.0 <= 0.05
    settled = np.r_[np.abs(z[(t > 90) & (t < 120)] - 5.0), np.abs(z[t > 210] - 2.0)]
    assert settled.max() <= 0.05
    assert hard_reversals_per_min(r["tau"]) <= 3.0
    assert np.abs(r["tau"]).max() <= 20.0  # the thruster's limit


def test_the_reference_dives_and_climbs_at_the_allowed_speeds():
    p = Params().replace(DEPTH_SPD_DN=0.1, DEPTH_SPD_UP=0.2)
    r = fly(p, lambda t: 6.0 if t < 100 else 1.0, 160.0)
    v2 = r["v2"]
    assert v2.max() == pytest.approx(0.1, abs=1e-9) and v2.min() == pytest.approx(-0.2, abs=1e-9)
    # the vehicle follows: 5 m down at 0.1 m/s takes 50 s and more, 4 m up at 0.2 m/s 20 s and more
    t, z = r["t"], r["z"]
    assert t[np.argmax(z > 5.0)] >= 50.0
    assert 100.0 + 20.0 <= t[np.argmax((t > 100) & (z < 2.0))] <= 100.0 + 35.0


def test_holding_a_depth_the_observer_carries_the_net_buoyancy():
    """At rest at depth the thruster pushes down the net buoyancy (B - W = 2 N) and the ESO's
    total disturbance is what it cancels: z3 = -b0 tau_z = -B_net / (m - Z_wdot) with the model's b0."""
    hv = Heave()
    r = fly(Params(), lambda t: 4.0, 150.0, z0=4.0, noise_m=0.0)
    hold = r["t"] > 100
    assert np.mean(r["tau"][hold]) == pytest.approx(hv.net_buoyancy_n, abs=0.05)
    assert np.mean(r["z3"][hold]) == pytest.approx(-hv.net_buoyancy_n / hv.m33, rel=0.03)


def test_a_saturated_dive_does_not_wind_up():
    """Asked to descend at 1 m/s (the thruster gives 0.28 m/s at most) to 20 m: the thruster
    saturates for a long time, and the vehicle arrives without overshoot (a depth beyond pi:
    nothing wraps)."""
    p = Params().replace(DEPTH_SPD_DN=1.0, ADZ_TD_R=0.5)
    r = fly(p, lambda t: 20.0, 200.0)
    assert np.mean(np.abs(r["tau"]) >= 19.999) > 0.1  # it was saturated
    assert r["z"].max() <= 20.0 * 1.05
    assert abs(r["z"][-1] - 20.0) <= 0.05


def test_no_thrust_on_a_stale_depth_and_re_engaged_when_it_returns():
    p = Params()
    loop = DepthLoop(p)
    for k in range(200):  # holding 5 m while sinking: it pushes up
        out = loop.step(5.0, DepthSample(6.0, k * H), k * H, H)
    assert out.active and out.rpm < 0.0
    t = 200 * H + p["FS_DEPTH_TOUT"] + 0.01
    stale = loop.step(5.0, DepthSample(6.0, 199 * H), t, H)
    assert not stale.active and stale.rpm == 0.0
    bad = loop.step(5.0, DepthSample(math.nan, t), t, H)
    assert not bad.active and bad.rpm == 0.0
    # depth back: engaged afresh from the measured depth (no stored push from before)
    back = loop.step(6.0, DepthSample(6.0, t + H), t + H, H)
    assert back.active and abs(back.tau_z_cmd) < 0.5


def test_no_target_no_thrust():
    loop = DepthLoop(Params())
    out = loop.step(None, DepthSample(3.0, 0.0), 0.0, H)
    assert not out.active and out.rpm == 0.0


def test_the_depth_observer_does_not_wrap():
    """The heading's observer with angular=False: a depth of 10 m stays 10 m."""
    r = fly(Params(), lambda t: 10.0, 20.0, z0=10.0, noise_m=0.0)
    assert np.all(np.abs(r["z"] - 10.0) < 0.05)
