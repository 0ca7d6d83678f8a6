"""Skid-steer mixer: exact round trip, yaw priority on saturation, limits never exceeded."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from autopilot.config import Params
from autopilot.core.model.mixer import Mixer

MIX = Mixer(Params())  # arm 0.2 m, 80 N, 2000 rpm
ARM, TMAX = 0.2, 80.0


def test_unsaturated_round_trip_and_rpm_curve():
    out = MIX.mix(8.3, 0.5)
    assert out.tau_u_n == pytest.approx(8.3) and out.tau_r_nm == pytest.approx(0.5)
    assert out.thrust_port_n == pytest.approx(8.3 / 2 + 0.5 / (2 * ARM))  # more port thrust -> starboard turn
    assert out.rpm_port == pytest.approx(2000.0 * math.sqrt(out.thrust_port_n / 80.0))
    assert not out.saturated


def test_saturation_keeps_the_yaw_moment_and_gives_up_surge():
    out = MIX.mix(200.0, 10.0)
    assert out.tau_r_nm == pytest.approx(10.0)
    assert out.tau_u_n == pytest.approx(2 * TMAX - 10.0 / ARM)  # what is left after the moment
    assert out.surge_hi and not (out.yaw_hi or out.yaw_lo or out.surge_lo)
    assert max(abs(out.thrust_port_n), abs(out.thrust_stbd_n)) == pytest.approx(TMAX)


def test_moment_beyond_the_pair_is_clipped_and_surge_goes_to_zero():
    out = MIX.mix(50.0, -100.0)
    assert out.tau_r_nm == pytest.approx(-2 * ARM * TMAX)
    assert out.tau_u_n == pytest.approx(0.0, abs=1e-9)
    assert out.yaw_lo and out.surge_hi
    assert out.rpm_port == pytest.approx(-2000.0) and out.rpm_stbd == pytest.approx(2000.0)


def test_non_finite_request_gives_zero_thrust():
    for tu, tr in [(math.nan, 1.0), (1.0, math.inf), (-math.inf, math.nan)]:
        out = MIX.mix(tu, tr)
        assert out.rpm_port == 0.0 and out.rpm_stbd == 0.0


@given(st.floats(-1e4, 1e4), st.floats(-1e3, 1e3))
def test_limits_hold_and_achievable_requests_are_met(tu, tr):
    out = MIX.mix(tu, tr)
    assert abs(out.thrust_port_n) <= TMAX + 1e-9 and abs(out.thrust_stbd_n) <= TMAX + 1e-9
    assert abs(out.rpm_port) <= 2000 + 1e-6 and abs(out.rpm_stbd) <= 2000 + 1e-6
    if abs(tr) <= 2 * ARM * TMAX:
        assert out.tau_r_nm == pytest.approx(tr, abs=1e-6)  # yaw is never given up while it fits
    if abs(tu) + abs(tr) / ARM <= 2 * TMAX:
        assert out.tau_u_n == pytest.approx(tu, abs=1e-6) and not out.saturated


def test_vectorised_lanes_match_scalar():
    rng = np.random.default_rng(1)
    tu, tr = rng.normal(0, 100, 300), rng.normal(0, 20, 300)
    tu[:6], tr[:6] = [math.nan, 1.0, math.inf, 0.0, -0.0, 160.0], [0.0, -math.inf, 1.0, 0.0, -0.0, 32.0]
    vec = MIX.mix(tu, tr)
    fields = ("rpm_port", "rpm_stbd", "thrust_port_n", "thrust_stbd_n", "tau_u_n", "tau_r_nm")
    for i in range(300):
        one = MIX.mix(float(tu[i]), float(tr[i]))  # (one vehicle's own path: the same arithmetic to the bit)
        assert [float(getattr(vec, f)[i]) for f in fields] == [getattr(one, f) for f in fields], i
        assert [bool(getattr(vec, f)[i]) for f in ("surge_hi", "surge_lo", "yaw_hi", "yaw_lo")] == [
            one.surge_hi,
            one.surge_lo,
            one.yaw_hi,
            one.yaw_lo,
        ], i


def test_the_forces_of_two_rpms_are_the_inverse_of_the_mix():
    # 2000 rpm: 80 N; 1000 rpm: 20 N (k n|n|); astern -1000 rpm: -20 N
    assert MIX.forces(2000.0, 1000.0) == pytest.approx((100.0, 0.2 * 60.0))
    assert MIX.forces(-1000.0, 1000.0) == pytest.approx((0.0, -0.2 * 40.0))
    m = MIX.mix(35.0, 3.0)
    assert MIX.forces(m.rpm_port, m.rpm_stbd) == pytest.approx((35.0, 3.0))


def test_a_mixer_told_the_astern_ratio_gives_what_is_asked_within_what_astern_can_give():
    mix = Mixer(Params().replace(THR_ASTERN=0.7))  # 80 N ahead, 56 N astern at 2000 rpm
    assert mix.thrust_n(-2000.0) == pytest.approx(-56.0) and mix.rpm(-56.0) == pytest.approx(-2000.0)
    assert mix.max_moment_nm == pytest.approx(0.2 * (80.0 + 56.0))
    for tu, tr in ((30.0, 4.0), (-40.0, 2.0), (0.0, -10.0), (100.0, 0.0)):
        m = mix.mix(tu, tr)
        assert mix.forces(m.rpm_port, m.rpm_stbd) == pytest.approx((tu, tr))  # achievable: met exactly
    m = mix.mix(0.0, 100.0)  # beyond the pair: the moment clipped to one full ahead, one full astern
    assert (m.thrust_port_n, m.thrust_stbd_n) == (pytest.approx(80.0), pytest.approx(-56.0))
    m = mix.mix(-500.0, 0.0)
    assert m.thrust_port_n == pytest.approx(-56.0) and m.thrust_stbd_n == pytest.approx(-56.0) and m.surge_lo


@given(st.floats(-300, 300), st.floats(-40, 40))
def test_with_any_astern_ratio_the_limits_hold(tu, tr):
    mix = Mixer(Params().replace(THR_ASTERN=0.6))
    m = mix.mix(tu, tr)
    for t in (m.thrust_port_n, m.thrust_stbd_n):
        assert -0.6 * 80.0 - 1e-9 <= t <= 80.0 + 1e-9
    assert abs(m.rpm_port) <= 2000.0 + 1e-6 and abs(m.rpm_stbd) <= 2000.0 + 1e-6
