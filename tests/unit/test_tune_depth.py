"""uuv-tune's depth loop (sitl.bringup.tune_depth): the candidates carry the vehicle's heave b0,
the shipped defaults fly first, and the choice keeps the issue's limits while working the
thruster no harder than the defaults allow."""

from __future__ import annotations

import pytest

from autopilot.config import Params
from sitl.bringup.tune_depth import (
    OBSERVER_W,
    OVERSHOOT_MAX,
    REVERSALS_MAX,
    STEP_GROWTH_MAX,
    SURFACE_K1,
    b0_of,
    depth_candidates,
    heave_draws,
    tune_depth,
)
from sitl.scenarios.vehicle import load_vehicle


def test_candidates_carry_the_heaves_b0_and_the_defaults_come_first():
    pod = load_vehicle("survey-pod")
    c = depth_candidates(pod)
    assert c[0] == {"ADZ_B0": Params()["ADZ_B0"]} and len(c) == 1 + len(OBSERVER_W) * len(SURFACE_K1)
    assert {x["ADZ_B0"] for x in c[1:]} == {b0_of(pod)} and b0_of(pod) == pytest.approx(1.0 / pod.heave.m33, rel=1e-4)
    draws = heave_draws(pod, 5, 3)
    assert draws[0] == pod.heave and all(0.7 * pod.heave.m33 - 1e-9 <= d.m33 <= 1.3 * pod.heave.m33 for d in draws)


def test_the_choice_keeps_the_limits_and_tracks_no_worse_than_the_defaults():
    ch = tune_depth(load_vehicle("survey-pod"), draws=2)
    r, d = ch.rows[ch.index], ch.rows[0]
    assert ch.feasible and r["overshoot"] <= OVERSHOOT_MAX and r["reversals_per_min"] <= REVERSALS_MAX
    assert r["step_rms_n"] <= STEP_GROWTH_MAX * d["step_rms_n"] and r["tracking_rms_m"] <= d["tracking_rms_m"]
    assert set(ch.params) <= {k for k in Params() if k.startswith("ADZ_")}
