"""The pre-arm checks (core.vehicle.arming) as ArduPilot's AP_Arming runs them: ARMING_CHECK's bits,
the battery's reasons in AP_BattMonitor's words and order, "PreArm:" every 30 s while disarmed
and failing (the first at 15 s), "Arm:" on a refused arm, SYS_STATUS's device and PREARM_CHECK bits."""

from __future__ import annotations

from dataclasses import replace

import pytest

from autopilot.config import Params
from autopilot.core.vehicle.arming import (
    LABELS,
    REPORT_PERIOD_S,
    Check,
    DeviceStatus,
    PreArmReport,
    enabled,
    parameter_problems,
)
from autopilot.core.vehicle.battery import BatteryMonitor
from autopilot.core.vehicle.events import CRITICAL, Event, Kind
from autopilot.core.vehicle.modes import Mode
from autopilot.core.vehicle.vehicle_state import Health, VehicleState
from autopilot.protocol.common import MAV
from autopilot.protocol.telemetry import Snapshot, Telemetry

GOOD = Health(nav_fresh=True, thrusters_ok=True, mission_ready=True, home_set=True)
DVL_DOWN = DeviceStatus("DVL", Check.DVL, False, "not connected to 192.168.194.95:16171 (No route to host)")


def test_the_bits_are_ardupilots_where_it_has_them():
    """AP_Arming::ArmingChecks: ALL 0, BARO 1, GPS 3, INS 4, PARAMETERS 5, BATTERY 8, LOGGING 10;
    the UUV's bits above ArduPilot's highest (FFT 19), each named for a ground station."""
    assert [c.value.bit_length() - 1 for c in (Check.ALL, Check.BARO, Check.GPS, Check.INS)] == [0, 1, 3, 4]
    assert [c.value.bit_length() - 1 for c in (Check.PARAMETERS, Check.BATTERY, Check.LOGGING)] == [5, 8, 10]
    assert min(c.value for c in (Check.DVL, Check.ACOUSTIC, Check.ESC, Check.CLOCK)) > 1 << 19
    assert set(LABELS) == set(Check)
    assert enabled(1, Check.DVL) and enabled(int(Check.DVL), Check.DVL) and not enabled(int(Check.GPS), Check.DVL)
    assert not enabled(0, Check.BATTERY)


def test_every_failing_check_is_listed_in_order_and_arming_says_the_first():
    v = VehicleState(Mode.AUTO)
    bad = replace(
        GOOD,
        thrusters_ok=False,
        thrusters_why="no ESC status from stbd",
        devices=(DVL_DOWN,),
        battery="Battery 1 unhealthy",
        log_failure="logs is not writable",
    )
    reasons = [f.reason for f in v.pre_arm_failures(bad)]
    assert reasons == [
        "ESCs not answering: no ESC status from stbd",
        "DVL: not connected to 192.168.194.95:16171 (No route to host)",
        "Battery 1 unhealthy",
        "Logging failed: logs is not writable",
    ]
    assert v.arm(bad) == ("Arm: ESCs not answering: no ESC status from stbd", []) and not v.armed
    assert v.arm(bad, force=True)[0] is None and v.armed


def test_a_cleared_bit_skips_its_check_and_zero_keeps_only_the_modes_needs_and_the_fence():
    v = VehicleState(Mode.AUTO)
    bad = replace(GOOD, devices=(DVL_DOWN,), battery="Battery 1 unhealthy")
    assert [f.check for f in v.pre_arm_failures(replace(bad, arming_check=int(Check.BATTERY)))] == [Check.BATTERY]
    assert v.pre_arm_failures(replace(bad, arming_check=0)) == []
    nothing = replace(bad, arming_check=0, nav_fresh=False, mission_ready=False, inside_fence=False)
    assert [f.reason for f in v.pre_arm_failures(nothing)] == [
        "No mission with a waypoint for AUTO",
        "Outside the geofence",
    ]


@pytest.mark.parametrize(
    "volts, params, says",
    [
        (None, {}, "Battery 1 unhealthy"),
        (15.0, {}, None),
        (14.6, {"arm": 14.8}, "Battery 1 below minimum arming voltage"),
        (13.9, {}, "Battery 1 low voltage failsafe"),  # at once, not after BATT_LOW_TIMER (ArduPilot's arming)
        (13.0, {}, "Battery 1 low voltage failsafe"),  # low before critical, as AP_BattMonitor orders them
        (15.0, {"BATT_CRT_VOLT": 14.0}, "Battery 1 voltage failsafe critical >= low"),
        (15.0, {"BATT_CRT_MAH": 2000.0, "BATT_LOW_MAH": 1000.0}, "Battery 1 capacity failsafe critical >= low"),
    ],
)
def test_the_battery_refuses_in_ardupilots_words(volts, params, says):
    arm = params.pop("arm", 0.0)
    b = BatteryMonitor(Params().replace(**params))
    b.update(0.0, volts, 1.0)
    assert b.arming_failure(arm) == says


def test_too_little_charge_left_refuses_with_a_capacity():
    b = BatteryMonitor(Params().replace(BATT_CAPACITY=1000.0))
    b.update(0.0, 15.0, 0.0)
    b.update(3600.0, 15.0, 0.5)  # 500 mAh drawn
    assert b.arming_failure(0.0, 600.0) == "Battery 1 below minimum arming capacity"
    assert b.arming_failure(0.0, 400.0) is None


def test_parameters_that_cannot_all_be_true_are_named():
    assert parameter_problems(Params()) == ""
    p = Params().replace(LOS_SS_U0=0.6, LOS_SS_U1=0.5, SID_DEPTH=50.0, DEPTH_MAX=20.0)
    assert parameter_problems(p) == (
        "LOS_SS_U0 (0.6) must be below LOS_SS_U1 (0.5); SID_DEPTH (50 m) is beyond DEPTH_MAX (20 m)"
    )


def test_prearm_is_told_half_a_period_after_start_then_every_period_only_while_failing_and_disarmed():
    r = PreArmReport()
    told = [t for t in range(0, 200) if r.due(float(t), failing=not 70 <= t < 100, armed=150 <= t < 180)]
    half, period = REPORT_PERIOD_S / 2, REPORT_PERIOD_S
    # due at 15, 45, 75 (passing: nothing), 105, 135, 165 (armed: nothing), 195
    assert told == [half + k * period for k in (0, 1, 3, 4, 6)]


def test_a_prearm_event_is_a_critical_prearm_text():
    e = Event(Kind.PRE_ARM, False, Mode.HOLD, detail="Battery 1 unhealthy")
    assert e.text == "PreArm: Battery 1 unhealthy" and e.severity == CRITICAL == MAV.MAV_SEVERITY_CRITICAL


def test_sys_status_shows_the_verdict_the_log_and_a_silent_battery_monitor():
    """As ArduPilot: PREARM_CHECK present, enabled unless ARMING_CHECK is 0, healthy while the
    checks pass (or armed); the battery present whenever a monitor is configured, unhealthy while
    it reads nothing; LOGGING healthy while the log can be written."""
    t = Telemetry()
    pre, batt, log = MAV.MAV_SYS_STATUS_PREARM_CHECK, MAV.MAV_SYS_STATUS_SENSOR_BATTERY, MAV.MAV_SYS_STATUS_LOGGING

    def status(**kw):
        s = Snapshot()
        for k, v in kw.items():
            setattr(s, k, v)
        (m,) = t.sys_status(s)
        return m.onboard_control_sensors_present, m.onboard_control_sensors_enabled, m.onboard_control_sensors_health

    present, enabled_, health = status(battery_monitored=True, prearm_ok=False, log_ok=False)
    assert present & (pre | batt | log) == pre | batt | log and enabled_ & pre and not health & (pre | batt | log)
    _, _, health = status(battery_monitored=True, prearm_ok=True)
    assert health & pre and health & log
    _, enabled_, _ = status(prearm_enabled=False)
    assert not enabled_ & pre
    present, _, _ = status(battery_monitored=False)
    assert not present & batt
    _, _, health = status(armed=True, prearm_ok=False)
    assert health & pre  # armed: ArduPilot reports it healthy


def test_acoustic_positioning_is_a_gps_to_a_ground_station():
    t, gps = Telemetry(), MAV.MAV_SYS_STATUS_SENSOR_GPS
    s = Snapshot()
    s.nav_ok = True
    s.devices = (DeviceStatus("Underwater GPS", Check.ACOUSTIC, False, "not connected to http://192.168.2.94"),)
    (m,) = t.sys_status(s)
    assert m.onboard_control_sensors_present & gps and not m.onboard_control_sensors_health & gps


def test_the_vehicle_tells_each_failing_check_every_30_s_while_disarmed():
    """Through the vehicle's tick: a battery monitor reading nothing, a DVL not connected: both
    told as PreArm texts 15 s after start and 30 s later, none once armed by force."""
    from tests.unit.test_behaviour import H, Sim

    sim = Sim()
    texts = []
    for _ in range(round(50.0 / H)):
        out = sim.tick(battery_monitored=True, devices=(DVL_DOWN,))
        texts += [(round(sim.t - 100.0, 2), e.text) for e in out.events if isinstance(e, Event)]
    assert [t for t, _ in texts] == pytest.approx([15.0, 15.0, 45.0, 45.0], abs=2 * H)  # to a tick
    assert [x for _, x in texts[:2]] == ["PreArm: DVL: " + DVL_DOWN.why, "PreArm: Battery 1 unhealthy"]
    v = sim.b.vehicle
    v.arm(sim.b.health, force=True)
    later = [e for _ in range(round(40.0 / H)) for e in sim.tick(battery_monitored=True, devices=(DVL_DOWN,)).events]
    assert not [e for e in later if isinstance(e, Event) and e.kind is Kind.PRE_ARM]
