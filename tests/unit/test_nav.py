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
    assert (nav.t_s, nav.x_m, nav.y_m, nav.u_ms, nav.v_ms, nav.r_rads) == (
        12.5,
        3.0,
        -4.0,
        1.0,
        pytest.approx(0.2),
        pytest.approx(0.05),
    )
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
    assert src.latest(10.6).nav.x_m == 1.0


# --- measurement times, ATTITUDE beside ODOMETRY, bottom-lock loss ---------------------------

from drivers.nav import attitude_message  # noqa: E402
from drivers.timesync import NavClock, StampMapper  # noqa: E402


def test_stamps_on_the_sim_clock_are_taken_as_they_are():
    src = NavSource(clock=NavClock("synced"))
    nav = src.on_message(odometry_message(9.94, 1.0, 2.0, 0.3, 1.0, 0.0, 0.0), None, now=10.0)
    assert nav.t_s == pytest.approx(9.94) and nav.att_t_s == pytest.approx(9.94)


def test_sender_stamps_map_to_our_clock_as_ardupilots_jitter_correction():
    """A sender 1000 s ahead of us, sampling at 5 Hz, packets 20-80 ms in transit: the offset is
    the smallest transit seen, so each sample's age on our clock is its extra delay."""
    mapper = StampMapper()
    delays = [0.05, 0.02, 0.08, 0.03, 0.02, 0.06]
    for k, d in enumerate(delays):
        stamp = 1000.0 + 0.2 * k
        local = mapper.local(stamp, arrival_s=0.2 * k + d)
    assert local == pytest.approx(0.2 * 5 + 0.02)  # measured at 1.02 on our clock (min delay 20 ms absorbed)
    assert mapper.local(1000.0 + 0.2 * 6, arrival_s=1.2 + 0.5) == pytest.approx(
        1.22
    )  # a late packet: still its own time
    assert mapper.local(1000.0 + 0.2 * 7, arrival_s=1.4 + 0.9) == pytest.approx(2.3 - 0.5)  # older than 0.5 s: clamped


def test_attitude_gives_heading_and_rate_with_its_own_time():
    src = NavSource(clock=NavClock("synced"))
    src.on_message(odometry_message(1.00, 5.0, 6.0, 0.1, 1.0, 0.1, 0.0), None, now=1.06)
    nav = src.on_message(attitude_message(1.04, 0.5, 0.02), None, now=1.06)
    assert (nav.psi_rad, nav.r_rads, nav.att_t_s, nav.t_s, nav.x_m) == (
        pytest.approx(0.5),
        pytest.approx(0.02),
        pytest.approx(1.04),
        pytest.approx(1.0),
        5.0,
    )
    nav = src.on_message(odometry_message(1.20, 5.2, 6.0, 0.1, 1.0, 0.1, 0.0), None, now=1.26)
    assert nav.psi_rad == pytest.approx(0.5) and nav.att_t_s == pytest.approx(1.04)  # ODOMETRY's q no longer used
    assert src.latest(1.3).fresh and src.counters["attitude"] == 1


def test_nan_velocity_is_position_without_bottom_lock():
    src = NavSource(clock=NavClock("synced"))
    src.on_message(odometry_message(1.0, 5.0, 6.0, 0.1, 0.9, 0.1, 0.0), None, now=1.0)
    nav = src.on_message(odometry_message(1.2, 5.2, 6.0, 0.1, math.nan, math.nan, 0.0), None, now=1.2)
    assert nav is not None and not nav.vel_ok and nav.x_m == 5.2
    assert (nav.u_ms, nav.v_ms) == (0.9, pytest.approx(0.1))  # the last measured velocity, held
    assert (
        src.on_message(odometry_message(1.4, 5.4, 6.0, 0.1, math.nan, 0.0, 0.0), None, now=1.4) is None
    )  # one NaN: bad


def test_a_bridge_without_timestamps_is_timed_by_arrival():
    """time_usec = 0 (common in hand-written bridges) or not advancing: each sample is as old as its
    arrival, so the pilot still sees new samples (a stuck stamp would freeze its observers)."""
    src = NavSource()
    for k, now in enumerate((5.00, 5.02, 5.04)):
        nav = src.on_message(odometry_message(0.0, 1.0 + k, 0.0, 0.0, 1.0, 0.0, 0.0), None, now=now)
        assert nav.t_s == pytest.approx(now)
    src.on_message(odometry_message(7.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0), None, now=5.06)
    nav = src.on_message(odometry_message(7.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0), None, now=5.08)  # repeated stamp
    assert nav.t_s == pytest.approx(5.08) and src.counters["unstamped"] == 4


def _from(msg, sysid: int, compid: int):
    msg._header = m.MAVLink_header(msg.id, srcSystem=sysid, srcComponent=compid)
    return msg


def test_a_heading_that_stopped_is_stale_though_odometry_goes_on():
    """The AHRS's ATTITUDE stops while ODOMETRY still comes: the sample is stale once the
    heading is older than the timeout (it was steered by a heading frozen for an hour)."""
    src = NavSource(timeout_s=0.5, clock=NavClock("synced"))
    src.on_message(attitude_message(1.0, 0.5, 0.0), None, now=1.0)
    for k in range(20):
        t = 1.0 + 0.1 * k
        src.on_message(odometry_message(t, 5.0, 6.0, 0.1, 1.0, 0.0, 0.0), None, now=t)
        assert src.latest(t).fresh == (t - 1.0 <= 0.5), t
    assert src.latest(2.9).age_s == pytest.approx(1.9)


def test_another_senders_attitude_is_not_taken_for_the_ahrs():
    """ODOMETRY from the navigator (1/197) alone, then a second vehicle's GCS stream (1/1) sent to
    this port by mistake: its ATTITUDE (heading 0) is refused, counted and named; the heading stays
    ODOMETRY's. The AHRS a stream is read from is the first heard: a second one is refused too."""
    src = NavSource(clock=NavClock("synced"))
    src.on_message(_from(odometry_message(1.0, 5.0, 6.0, 0.8, 1.0, 0.0, 0.0), 1, 197), None, now=1.0)
    assert src.on_message(_from(odometry_message(1.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 2, 197), None, now=1.1) is None
    src.on_message(_from(attitude_message(1.1, 0.7, 0.01), 1, 198), None, now=1.1)  # the AHRS
    assert src.on_message(_from(attitude_message(1.2, 0.0, 0.0), 1, 1), None, now=1.2) is None
    nav = src.on_message(_from(odometry_message(1.2, 5.1, 6.0, 0.8, 1.0, 0.0, 0.0), 1, 197), None, now=1.2)
    assert (nav.x_m, nav.psi_rad, nav.att_t_s) == (5.1, pytest.approx(0.7), pytest.approx(1.1))
    assert src.counters["other_sender"] == 2 and src.counters["attitude"] == 1
    assert src.senders["ATTITUDE"].last_refusal == "ATTITUDE from 1/1 ignored: the AHRS is 1/198 (the first heard)"
