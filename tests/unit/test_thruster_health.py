"""Thruster health (autopilot/core/vehicle/thruster_health.py) against hand-counted signals."""

from __future__ import annotations

import numpy as np
import pytest

from autopilot.core.vehicle.thruster_health import ThrusterHealth

DT = 0.02


def feed(port, stbd=None, sat=None, max_thrust=80.0, n=None):
    h = ThrusterHealth(max_thrust, DT, n)
    stbd = np.zeros_like(port) if stbd is None else stbd
    for i in range(len(port)):
        h.update(port[i], stbd[i], None if sat is None else sat[i])
    return h


def test_a_square_wave_past_both_thresholds_reverses_twice_a_period():
    t = np.arange(3000) * DT  # 60 s
    sq = np.where(np.sin(2 * np.pi * 1.0 * t + 0.1) >= 0, 30.0, -30.0)  # 1 Hz, +/-30 N (> 25 % of 80 N)
    f = feed(sq, -sq).figures()
    assert f.reversals == (119, 119)  # 120 half periods, the first is not a reversal
    assert f.reversals_per_min == pytest.approx((119.0, 119.0))


def test_dither_inside_the_thresholds_is_not_a_reversal():
    rng = np.random.default_rng(1)
    t = np.arange(3000) * DT
    near_zero = 19.0 * np.sin(2 * np.pi * 3 * t)  # +/-19 N: never beyond 20 N
    one_side = 20.0 + 5.0 * rng.standard_normal(3000)  # dithering about +20 N only
    f = feed(near_zero, one_side).figures()
    assert f.reversals == (0, 0)


def test_a_swing_needs_to_reach_the_far_threshold():
    f = feed(np.array([25.0, 0.0, -19.9, 0.0, 25.0, -20.1, -25.0, 21.0])).figures()
    assert f.reversals[0] == 2  # +25 -> -20.1, then -25 -> +21; -19.9 does not count


def test_step_rms_and_saturation():
    ramp = np.arange(100, dtype=float)  # 1 N a step
    f = feed(ramp, 2 * ramp, sat=np.arange(100) < 10).figures()
    assert f.step_rms_n == pytest.approx((1.0, 2.0))
    assert f.saturation_fraction == pytest.approx(0.1)
    # without the mixer's flags: |T| at full thrust counts
    g = feed(np.array([80.0, 10.0, -80.0, 0.0])).figures()
    assert g.saturation_fraction == pytest.approx(0.5)


def test_lanes_count_independently_and_stop_when_told():
    h = ThrusterHealth(80.0, DT, 2)
    for k in range(10):
        v = 30.0 if k % 2 else -30.0
        h.update(np.array([v, v]), np.array([0.0, 0.0]), alive=np.array([True, k < 5]))
    assert h.figures(0).reversals[0] == 9 and h.figures(1).reversals[0] == 4
    assert h.figures(1).duration_s == pytest.approx(5 * DT)


def test_the_recorded_series_gives_what_the_step_by_step_count_gives():
    rng = np.random.default_rng(5)
    t = np.zeros((4000, 2))
    for k in range(1, 4000):  # a wandering command that hits its limits now and then
        t[k] = (0.97 * t[k - 1] + rng.normal(0, 12.0, 2)).clip(-80, 80)
    h = ThrusterHealth(80.0, DT)
    for row in t:
        h.update(row[0], row[1])
    step, whole = h.figures(), ThrusterHealth.from_series(t, 80.0, DT)
    assert step.reversals == whole.reversals and step.reversals[0] > 5
    assert step.step_rms_n == pytest.approx(whole.step_rms_n) and step.saturation_fraction == whole.saturation_fraction


@pytest.mark.parametrize("n", [None, 5])
def test_a_lone_thruster_counts_as_the_first_of_a_pair_whose_second_never_moves(n):
    """The vertical thruster's health (thrusters=1): one vehicle and lanes, the figures of one."""
    rng = np.random.default_rng(9)
    pair, lone = ThrusterHealth(80.0, DT, n), ThrusterHealth(80.0, DT, n, thrusters=1)
    shape = () if n is None else (n,)
    for k in range(3000):
        t = (85.0 * np.sin(k / 40.0) + rng.normal(0.0, 10.0, shape)).clip(-80, 80)
        alive = True if n is None else np.arange(n) * 600 > k - 600
        for h in (pair, lone):
            h.update(float(t) if n is None else t, 0.0, None, alive)
    for lane in [None] if n is None else range(n):
        a, b = pair.figures(lane), lone.figures(lane)
        assert a.reversals[0] > 2 and b.reversals == a.reversals[:1] and b.step_rms_n == a.step_rms_n[:1]
        assert b.reversals_per_min == a.reversals_per_min[:1] and b.saturation_fraction == a.saturation_fraction > 0.0
    if n is not None:
        assert lone.lane_figures() == [lone.figures(j) for j in range(n)]
    with pytest.raises(ValueError, match="thrusters"):
        ThrusterHealth(80.0, DT, n, thrusters=3)
