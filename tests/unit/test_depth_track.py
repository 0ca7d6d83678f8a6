"""The estimator's depth (core.navigation.depth_track, through DeadReckoning): the pressure depth
carried to the instant asked by the DVL's vertical velocity, its sigma as the module states."""

from __future__ import annotations

import math

import pytest

from autopilot.core.navigation.depth_track import PRESSURE_SIGMA_M, UNKNOWN_SPEED_MS, VZ_HOLD_S, DepthTrack
from autopilot.core.navigation.estimator import DeadReckoning, EstimatorSettings, estimator_status
from autopilot.protocol.telemetry import Snapshot, Telemetry


def test_without_a_vertical_velocity_the_depth_is_held_and_its_sigma_grows_by_the_speed_bound():
    d = DepthTrack()
    assert all(math.isnan(x) for x in d.at(1.0))
    d.pressure(10.0, 3.0)
    z, s = d.at(10.3)
    assert z == 3.0 and s == pytest.approx(math.hypot(PRESSURE_SIGMA_M, UNKNOWN_SPEED_MS * 0.3), rel=1e-12)
    d.pressure(9.0, 5.0)  # an older sample than the last: ignored
    assert d.at(10.0) == (3.0, PRESSURE_SIGMA_M)


def test_a_dive_at_constant_rate_is_carried_to_now_exactly():
    """vz = 0.2 m/s from 5 Hz samples; the pressure depth 0.15 s old: z = z_p + 0.2 * 0.15, sigma^2 =
    sigma_p^2 + (fom * 0.15)^2 -- and the samples dated before the pressure's count from its time."""
    d = DepthTrack()
    for k in range(10):
        d.vertical_velocity(0.2 * k, 0.2, 0.01)
    d.pressure(1.75, 2.0)
    z, s = d.at(1.9)
    assert z == pytest.approx(2.0 + 0.2 * 0.15, abs=1e-12)
    assert s == pytest.approx(math.hypot(PRESSURE_SIGMA_M, 0.01 * 0.15), rel=1e-9)


def test_a_changing_vertical_velocity_is_integrated_piece_by_piece_and_an_old_one_expires():
    d = DepthTrack()
    d.pressure(0.0, 1.0)
    d.vertical_velocity(0.0, 0.1, 0.0)
    d.vertical_velocity(0.5, -0.3, 0.0)
    assert d.at(0.8)[0] == pytest.approx(1.0 + 0.1 * 0.5 - 0.3 * 0.3, abs=1e-12)
    # the last vz carried for VZ_HOLD_S, then the depth is held and the sigma grows by the bound
    z, s = d.at(0.5 + VZ_HOLD_S + 2.0)
    assert z == pytest.approx(1.0 + 0.05 - 0.3 * VZ_HOLD_S, abs=1e-12)
    assert s == pytest.approx(math.hypot(PRESSURE_SIGMA_M, UNKNOWN_SPEED_MS * 2.0), rel=1e-9)


def test_the_estimators_status_and_ekf_status_report_carry_the_depth():
    est = DeadReckoning(EstimatorSettings())
    est.ahrs(0.0, 0.0, 0.0)
    assert estimator_status(est, 0.0, 1.0, 0.0).depth_ok is False  # no pressure depth yet
    est.depth(0.0, 4.0)
    est.dvl(0.1, 0.5, 0.0, 0.01, True, vz=-0.1)  # climbing
    st = estimator_status(est, 0.3, 1.0, 0.0)
    assert st.depth_m == pytest.approx(4.0 - 0.1 * 0.2, abs=1e-12) and st.depth_ok
    snap = Snapshot()
    snap.estimator = st
    (msg,) = Telemetry().ekf_status_report(snap)
    assert msg.flags & 32 and msg.pos_vert_variance == pytest.approx(st.depth_sigma_m / 0.5)
    lost = estimator_status(est, 0.1 + VZ_HOLD_S + 2.0, 1.0, 0.0)  # nothing since: 1 s at 0.5 m/s unknown
    assert not lost.depth_ok and lost.depth_ratio > 1.0
