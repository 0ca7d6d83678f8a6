"""ODOMETRY -> NavState: frames, quaternion, staleness, refusal of bad frames."""

import math

import pytest
from pymavlink.dialects.v20 import common as m

from drivers.nav import NavSource, odometry_message, odometry_to_nav, yaw_from_quaternion


@pytest.mark.parametrize("psi", [0.0, 0.5, -2.0, math.pi - 1e-9, -math.pi / 2])
def test_quaternion_yaw_round_trip(psi):
    msg = odometry_message(1.0, 1.0, 2.0, psi, 1.0, 0.1, 0.01)
    assert yaw_from_quaternion(*msg.q) == pytest.approx(psi, abs=1e-12)


def test_body_frd_and_local_ned_velocities():
    nav = odometry_to_nav(odometry_message(12.5, 3.0, -4.0, math.pi / 2, 1.0, 0.2, 0.05))
    assert (nav.t_s, nav.x_m, nav.y_m, nav.u_ms, nav.v_ms, nav.r_rads) == (12.5, 3.0, -4.0, 1.0, pytest.approx(0.2), pytest.approx(0.05))
    ned = odometry_message(0.0, 0.0, 0.0, math.pi / 2, 0.0, 1.0, 0.0)  # moving east while heading east
    ned.child_frame_id = m.MAV_FRAME_LOCAL_NED
    nav = odometry_to_nav(ned)
    assert nav.u_ms == pytest.approx(1.0) and nav.v_ms == pytest.approx(0.0, abs=1e-12)


def test_bad_frames_are_refused_and_counted():
    src = NavSource()
    wrong_frame = odometry_message(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    wrong_frame.frame_id = m.MAV_FRAME_GLOBAL
    nan_pos = odometry_message(0.0, math.nan, 0.0, 0.0, 1.0, 0.0, 0.0)
    for msg in (wrong_frame, nan_pos):
        assert src.on_message(msg, None, 0.0) is None
    assert src.counters["odometry"] == 0 and src.counters["refused"] == 2 and src.nav is None


def test_staleness_on_the_callers_clock():
    src = NavSource(timeout_s=0.5)
    assert not src.latest(0.0).fresh
    src.on_message(odometry_message(100.0, 1.0, 2.0, 0.0, 1.0, 0.0, 0.0), None, 10.0)
    assert src.latest(10.4).fresh and not src.latest(10.6).fresh
    assert src.latest(10.6).nav.x_m == 1.0 and src.sim_time_s == 100.0
