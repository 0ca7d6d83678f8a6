"""The MAVLink AHRS reader (drivers.ahrs): ATTITUDE and ATTITUDE_QUATERNION into heading samples,
the mounting offset, another system's attitude kept out, bad messages refused and counted, the
flight controller's boot clock mapped onto ours (and a reboot)."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from drivers.ahrs import AhrsReader
from drivers.nav import quaternion_from_yaw
from drivers.timesync import NavClock


def attitude(t_ms, yaw, r=0.0, src=1):
    m = mavlink.MAVLink_attitude_message(t_ms, 0.0, 0.0, yaw, 0.0, 0.0, r)
    m._header = mavlink.MAVLink_header(m.id, srcSystem=src)
    return m


def quaternion(t_ms, q, r=0.0):
    m = mavlink.MAVLink_attitude_quaternion_message(t_ms, *q, 0.0, 0.0, r)
    m._header = mavlink.MAVLink_header(m.id, srcSystem=1)
    return m


def test_attitude_gives_heading_and_yaw_rate_at_the_measurement_time_with_clocks_in_sync():
    rd = AhrsReader(clock=NavClock("synced"))
    s = rd.on_message(attitude(12_340, 0.5, 0.1), arrival_s=12.39)
    assert (s.t_s, s.psi_rad, s.r_rads) == (pytest.approx(12.34), 0.5, pytest.approx(0.1))
    # a "synchronised" stamp 87 s old is no measurement time of ours: timed by its arrival, counted
    s = rd.on_message(attitude(12_360, 0.5, 0.1), arrival_s=99.0)
    assert s.t_s == 99.0 and rd.clock.counters["bad_stamp"] == 1


def test_a_quaternion_gives_the_same_heading_and_one_not_of_unit_norm_is_refused():
    rd = AhrsReader(clock=NavClock("synced"))
    assert rd.on_message(quaternion(1000, quaternion_from_yaw(-2.0)), 0.0).psi_rad == pytest.approx(-2.0)
    assert rd.on_message(quaternion(1020, [0.5, 0.0, 0.0, 0.0]), 0.0) is None
    assert rd.counters["refused"] == 1 and "norm" in rd.last_error


def test_the_mounting_offset_is_taken_off_and_the_heading_wrapped():
    rd = AhrsReader(yaw_offset_rad=math.radians(90.0), clock=NavClock("synced"))
    assert rd.on_message(attitude(0, math.radians(-135.0)), 0.0).psi_rad == pytest.approx(math.radians(135.0))


def test_another_systems_attitude_and_non_finite_fields_are_not_used():
    rd = AhrsReader(sysid=1, clock=NavClock("synced"))
    assert rd.on_message(attitude(0, 0.1, src=255), 0.0) is None and rd.counters["other_system"] == 1
    assert rd.on_message(attitude(20, math.nan), 0.0) is None and rd.counters["refused"] == 1
    assert rd.on_message(mavlink.MAVLink_system_time_message(0, 0), 0.0) is None  # not an attitude: ignored


def test_the_boot_clock_is_mapped_onto_ours_and_a_reboot_starts_over():
    rd = AhrsReader()
    # the FC's clock 1000 s behind ours, 5 ms transport: the mapping takes the smallest lag
    for k in range(10):
        s = rd.on_message(attitude(1_000_000 + 20 * k, 0.0), 2000.0 + 0.02 * k + 0.005)
    assert s.t_s == pytest.approx(2000.0 + 0.18 + 0.005)
    s = rd.on_message(attitude(500, 0.0), 2000.3)  # rebooted: its clock back near zero
    assert rd.counters["reboots"] == 1 and s.t_s == pytest.approx(2000.3)


def test_ten_thousand_fuzzed_attitude_messages_never_raise_and_bad_ones_are_counted():
    """Random fields (NaN, inf, huge, denormal, random quaternions, clocks jumping about), as a
    flight controller gone wrong or a corrupted link could send them: every sample that comes out
    is finite and wrapped, every other one is counted."""
    import random

    rng = random.Random(15)
    specials = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 0.0, 3.4e38]
    val = lambda: rng.choice(specials) if rng.random() < 0.3 else rng.uniform(-10, 10)  # noqa: E731
    rd = AhrsReader(sysid=1)
    out = 0
    for k in range(10_000):
        t_ms = rng.choice([0, 2**32 - 1, rng.randrange(2**32), 20 * k])
        if rng.random() < 0.5:
            m = mavlink.MAVLink_attitude_message(t_ms, val(), val(), val(), val(), val(), val())
        else:
            m = mavlink.MAVLink_attitude_quaternion_message(t_ms, val(), val(), val(), val(), val(), val(), val())
        m._header = mavlink.MAVLink_header(m.id, srcSystem=rng.choice([1, 1, 1, 2]))
        s = rd.on_message(m, 0.02 * k)
        if s is not None:
            out += 1
            assert math.isfinite(s.t_s) and -math.pi <= s.psi_rad <= math.pi and math.isfinite(s.r_rads)
    c = rd.counters
    assert out == c["attitude"] and out + c["refused"] + c["other_system"] == 10_000 and c["refused"] > 1000


def test_without_a_system_id_the_first_attitude_heard_is_the_ahrs():
    """sysid 0: the first system and component heard; another's ATTITUDE after it (a second
    vehicle's GCS stream on this port) is refused and named."""
    rd = AhrsReader(clock=NavClock("synced"))
    assert rd.on_message(attitude(0, 0.4, src=1), 0.0) is not None
    assert rd.on_message(attitude(20, 0.0, src=2), 0.02) is None and rd.counters["other_system"] == 1
    assert rd.last_error == "ATTITUDE from 2/0 ignored: the AHRS is 1/0 (the first heard)"
    assert rd.on_message(attitude(40, 0.41, src=1), 0.04).psi_rad == 0.41
