"""Depth at the autopilot's edge and on the wire: the configured source read (SCALED_PRESSURE2,
a Bar30 behind an emulated bus, none), its surface pressure, staleness and faults said; the
telemetry fields ArduSub uses for depth."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as MAV

from autopilot.config import Params
from autopilot.core.geometry.geo import Home
from autopilot.protocol.telemetry import Snapshot, Telemetry
from autopilot.runtime.depth_input import DepthInput
from autopilot.runtime.settings import DepthSettings
from autopilot.types import NavState
from drivers.ms5837 import G
from drivers.timesync import NavClock
from sitl.devices.bar30 import EmulatedBar30

SURFACE = 101_325.0


def pressure_msg(t_s: float, depth_m: float, sg: float = 1.0):
    m = MAV.MAVLink_scaled_pressure2_message(
        int(t_s * 1e3), (SURFACE + 1000.0 * sg * G * depth_m) / 100.0, 0.0, 1234, 0
    )
    m._header = MAV.MAVLink_header(m.id, srcSystem=1, srcComponent=1)
    return m


def test_scaled_pressure2_gives_depth_after_the_surface_is_taken_and_goes_stale():
    d = DepthInput(DepthSettings(calibration_s=1.0), Params(), NavClock("synced"))
    assert d.state(0.0).why_not == "no pressure received"
    for k in range(11):  # at the surface for a second
        d.on_message(pressure_msg(0.1 * k, 0.0), 0.1 * k)
    assert d.state(1.0).depth_m == pytest.approx(0.0, abs=1e-3)
    d.on_message(pressure_msg(2.0, 4.0), 2.0)
    st = d.state(2.1)
    assert st.fresh and st.depth_m == pytest.approx(4.0, abs=1e-3) and st.temperature_c == 12.34
    assert st.pressure_pa == pytest.approx(SURFACE + 1000.0 * G * 4.0, abs=1.0)
    stale = d.state(2.0 + Params()["FS_DEPTH_TOUT"] + 0.1)
    assert not stale.fresh and stale.why_not == "depth stale"
    d.set_params(Params().replace(BARO_SPEC_GRAV=1.024))  # salt water: the same pressure is shallower
    d.on_message(pressure_msg(3.0, 4.0), 3.0)
    assert d.state(3.0).depth_m == pytest.approx(4.0 / 1.024, abs=1e-3)


def test_a_bar30_is_polled_at_the_tick_and_a_bad_one_is_said_not_raised():
    t = [0.0]
    emu = EmulatedBar30(lambda: (SURFACE + 1000.0 * G * (0.0 if t[0] < 2.0 else 2.5), 10.0), lambda: t[0])
    d = DepthInput(DepthSettings(source="bar30", calibration_s=1.0), Params(), NavClock("synced"), bus=emu)
    for k in range(200):
        t[0] = 0.02 * k
        d.poll(t[0])
    st = d.state(t[0])
    assert st.fresh and st.depth_m == pytest.approx(2.5, abs=0.01)
    emu.timeouts = [(4.0, 10.0)]
    for k in range(200, 260):
        t[0] = 0.02 * k
        d.poll(t[0])
    assert not d.state(t[0]).fresh and "ETIMEDOUT" in d.state(t[0]).why_not
    bad = EmulatedBar30(lambda: (SURFACE, 10.0), lambda: 0.0)
    bad.crc_error = True
    d = DepthInput(DepthSettings(source="bar30", i2c_bus=3), Params(), NavClock("synced"), bus=bad)
    assert "Bar30 on I2C bus 3: PROM CRC mismatch" in d.state(0.0).why_not
    assert math.isnan(d.state(0.0).depth_m)
    none = DepthInput(DepthSettings(source="none"), Params(), NavClock("synced"))
    assert none.state(0.0).why_not == "no depth sensor configured"


def test_telemetry_carries_depth_where_ardusub_does():
    tel = Telemetry()
    s = Snapshot(nav=NavState(1.0, 2.0, 0.0, 1.0, 0.0, 0.0, 0.0), origin=Home(59.88, 10.65, 3.0))
    (g,) = tel.build(MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, s)
    assert (g.relative_alt, g.alt) == (0, 3000) and tel.build(MAV.MAVLINK_MSG_ID_SCALED_PRESSURE2, s) == []
    s.depth_m, s.pressure_pa, s.water_temp_c = 4.25, SURFACE + 41_680.0, 11.5
    (g,) = tel.build(MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, s)
    (v,) = tel.build(MAV.MAVLINK_MSG_ID_VFR_HUD, s)
    (lp,) = tel.build(MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED, s)
    (sp,) = tel.build(MAV.MAVLINK_MSG_ID_SCALED_PRESSURE2, s)
    assert (g.relative_alt, g.alt) == (-4250, 3000 - 4250)
    assert v.alt == pytest.approx(-4.25) and lp.z == pytest.approx(4.25)
    assert sp.press_abs == pytest.approx((SURFACE + 41_680.0) / 100.0) and sp.temperature == 1150
    assert tel.build(MAV.MAVLINK_MSG_ID_DISTANCE_SENSOR, s) == []  # no DVL altitude
    s.altitude_m = 12.345
    (r,) = tel.build(MAV.MAVLINK_MSG_ID_DISTANCE_SENSOR, s)
    assert (r.current_distance, r.orientation) == (1234, MAV.MAV_SENSOR_ROTATION_PITCH_270)
