"""Arming, modes and each row of the failsafe table (core.vehicle.vehicle_state, core.vehicle.modes,
core.vehicle.failsafes); the events they make and the text derived from them (core.vehicle.events)."""

from dataclasses import replace
from pathlib import Path

import pytest

from autopilot.config import PARAMS, Params
from autopilot.core.navigation.bottom_lock import BottomLockTimer, crab_after_s
from autopilot.core.vehicle.battery import BatteryLevel
from autopilot.core.vehicle.events import Cause, Event, Kind
from autopilot.core.vehicle.failsafes import (
    TABLE,
    Action,
    Failsafe,
    FailsafeInputs,
    Failsafes,
    FailsafeSettings,
    acting_in,
    failsafe_table,
)
from autopilot.core.vehicle.modes import MODES, STICK_MODES, TARGET_MODE, Mode, mode_table
from autopilot.core.vehicle.vehicle_state import Health, VehicleState

GOOD = Health(nav_fresh=True, thrusters_ok=True, mission_ready=True, home_set=True)
OK = FailsafeInputs(nav_fresh=True, thrusters_ok=True, gcs_age_s=0.5, home_set=True)
S = FailsafeSettings(gcs_timeout_s=5.0, gcs_action="hold", overrun_burst=5)
DOCS = Path(__file__).resolve().parents[2] / "docs"


def armed_in(mode=Mode.AUTO):
    v = VehicleState()
    assert v.arm(GOOD)[0] is None
    if mode is not v.mode:
        assert v.set_mode(mode, GOOD)[0] is None
    return v


def said(events):
    return [(e.kind, e.failsafe or e.cause, e.mode) for e in events]


def test_pre_arm_checks_say_why():
    v = VehicleState()
    assert v.arm(Health())[0] == "Arm: Navigation not fresh"
    assert v.arm(Health(nav_fresh=True))[0] == "Arm: ESCs not answering: no status"
    v.set_mode(Mode.AUTO, GOOD)
    assert v.arm(replace(GOOD, mission_ready=False))[0] == "Arm: No mission with a waypoint for AUTO"
    v.set_mode(Mode.MANUAL, GOOD)
    why, tr = v.arm(Health(nav_fresh=True, thrusters_ok=True))
    assert why is None and v.armed and tr == [Event(Kind.ARMED, True, Mode.MANUAL)]


@pytest.mark.parametrize(
    "mode,health,why",
    [
        (Mode.AUTO, replace(GOOD, mission_ready=False), "AUTO refused: no mission with a waypoint"),
        (Mode.RTL, replace(GOOD, home_set=False), "RTL refused: no home position"),
        (Mode.LOITER, replace(GOOD, nav_fresh=False), "LOITER refused: navigation not fresh"),
        (Mode.GUIDED, replace(GOOD, nav_fresh=False), "GUIDED refused: navigation not fresh"),
    ],
)
def test_a_mode_is_refused_for_what_its_class_requires(mode, health, why):
    v = VehicleState()
    assert v.set_mode(mode, health) == (why, []) and v.mode is Mode.HOLD
    assert v.set_mode(mode, GOOD)[0] is None and v.mode is mode


def test_manual_and_hold_need_nothing():
    v = VehicleState(Mode.AUTO)
    assert v.set_mode(Mode.MANUAL, Health())[0] is None
    assert v.set_mode(Mode.HOLD, Health())[0] is None


class Recorder:
    def __init__(self):
        self.calls = []

    def mode_changed(self, old, new, cause=None):
        self.calls.append((old, new))

    def disarmed(self):
        self.calls.append("disarmed")


def test_set_mode_and_fall_back_tell_the_listener_at_once_and_disarm_too():
    v = armed_in(Mode.HOLD)
    v.listener = rec = Recorder()
    v.set_mode(Mode.AUTO, GOOD)
    v.fall_back(Mode.HOLD, Cause.MISSION_COMPLETE)
    v.fall_back(Mode.HOLD, Cause.MISSION_COMPLETE)  # no change: no call
    v.disarm(Cause.COMMAND)
    assert rec.calls == [(Mode.HOLD, Mode.AUTO), (Mode.AUTO, Mode.HOLD), "disarmed"]


def test_the_registry_numbers_every_mode_and_its_heartbeat_flags():
    assert sorted(MODES) == list(Mode) and all(cls.number is m for m, cls in MODES.items())
    assert [m for m, c in MODES.items() if c.manual_input] == [Mode.MANUAL, Mode.ALT_HOLD]
    # SYSID flies itself (ArduPilot Copter's SystemId adds its excitation to a pilot's sticks; ours has none)
    assert [m for m, c in MODES.items() if c.auto] == [Mode.LOITER, Mode.AUTO, Mode.RTL, Mode.SYSID]
    assert not MODES[Mode.HOLD].guided and MODES[Mode.GUIDED].guided and not MODES[Mode.GUIDED].auto


# -- the failsafe table, row by row ----------------------------------------------------------
def test_nav_stale_stops_thrusters_at_once_and_falls_back_to_hold():
    v, fs = armed_in(), Failsafes()
    tr = fs.evaluate(v, FailsafeInputs(nav_fresh=False, thrusters_ok=True, home_set=True), S)
    assert fs.stop_thrusters and v.mode is Mode.HOLD and v.armed
    assert said(tr) == [(Kind.FAILSAFE, Failsafe.NAV, Mode.AUTO), (Kind.MODE, Failsafe.NAV, Mode.HOLD)]
    assert fs.evaluate(v, FailsafeInputs(nav_fresh=False, thrusters_ok=True), S) == []  # reported once
    assert fs.stop_thrusters  # ... and still stopping
    tr = fs.evaluate(v, OK, S)
    assert not fs.stop_thrusters and said(tr) == [(Kind.FAILSAFE_CLEARED, Failsafe.NAV, Mode.HOLD)]


def test_esc_loss_disarms_and_nothing_else_is_evaluated_that_tick():
    v, fs = armed_in(), Failsafes()
    tr = fs.evaluate(
        v, FailsafeInputs(nav_fresh=False, thrusters_ok=False, thrusters_reason="no ESC status from stbd"), S
    )
    assert not v.armed and fs.stop_thrusters and v.mode is Mode.AUTO  # nav's HOLD never came
    assert said(tr) == [(Kind.FAILSAFE, Failsafe.ESC, Mode.AUTO), (Kind.DISARMED, Failsafe.ESC, Mode.AUTO)]
    assert "no ESC status from stbd" in tr[0].detail
    assert said(fs.evaluate(v, OK, S)) == [(Kind.FAILSAFE_CLEARED, Failsafe.ESC, Mode.AUTO)]  # disarmed: all clear


@pytest.mark.parametrize(
    "action,start,expect",
    [
        ("continue", Mode.AUTO, Mode.AUTO),
        ("hold", Mode.AUTO, Mode.HOLD),
        ("rtl", Mode.AUTO, Mode.RTL),
        ("hold", Mode.MANUAL, Mode.HOLD),
        ("hold", Mode.GUIDED, Mode.HOLD),
        ("hold", Mode.LOITER, Mode.LOITER),
        ("hold", Mode.RTL, Mode.RTL),  # HOLD acts in AUTO, GUIDED, MANUAL only
        ("rtl", Mode.LOITER, Mode.RTL),  # RTL in any mode
    ],
)
def test_gcs_loss_acts_per_fs_gcs_act_in_the_modes_its_row_lists(action, start, expect):
    v, fs = armed_in(start), Failsafes()
    s = FailsafeSettings(5.0, action, 5)
    assert fs.evaluate(v, replace(OK, gcs_age_s=4.0), s) == [] and v.mode is start
    tr = fs.evaluate(v, replace(OK, gcs_age_s=6.0), s)
    assert v.mode is expect and tr[0].kind is Kind.FAILSAFE and tr[0].failsafe is Failsafe.GCS


def test_gcs_loss_with_rtl_and_no_home_holds():
    v, fs = armed_in(), Failsafes()
    fs.evaluate(v, replace(OK, gcs_age_s=6.0, home_set=False), FailsafeSettings(5.0, "rtl", 5))
    assert v.mode is Mode.HOLD


def test_no_gcs_seen_no_gcs_failsafe():
    v, fs = armed_in(), Failsafes()
    assert fs.evaluate(v, replace(OK, gcs_age_s=None), S) == []


def test_overrun_burst_holds_and_zero_turns_it_off():
    v, fs = armed_in(), Failsafes()
    fs.evaluate(v, replace(OK, overruns_in_a_row=4), S)
    assert v.mode is Mode.AUTO
    fs.evaluate(v, replace(OK, overruns_in_a_row=5), S)
    assert v.mode is Mode.HOLD and not fs.stop_thrusters
    v, fs = armed_in(), Failsafes()
    fs.evaluate(v, replace(OK, overruns_in_a_row=500), replace(S, overrun_burst=0))
    assert v.mode is Mode.AUTO


def test_a_non_finite_controller_output_stops_the_thrusters_and_holds():
    v, fs = armed_in(), Failsafes()
    tr = fs.evaluate(v, replace(OK, controller_ok=False), S)
    assert fs.stop_thrusters and v.mode is Mode.HOLD and tr[0].failsafe is Failsafe.CONTROLLER


@pytest.mark.parametrize(
    "action,home,expect",
    [
        ("report", True, Mode.AUTO),
        ("rtl", True, Mode.RTL),
        ("rtl", False, Mode.HOLD),
        ("hold", True, Mode.HOLD),
        ("loiter", True, Mode.LOITER),
    ],
)
def test_fence_breach_acts_per_fence_action_in_any_mode(action, home, expect):
    for start in (Mode.AUTO, Mode.MANUAL):
        v, fs = armed_in(start), Failsafes()
        fs.evaluate(v, replace(OK, fence_breached=True, home_set=home), replace(S, fence_action=action))
        assert v.mode is (start if expect is Mode.AUTO else expect)


def test_the_critical_battery_row_follows_the_low_one_in_the_same_tick():
    v, fs = armed_in(), Failsafes()
    s = replace(S, battery_low_action="none", battery_critical_action="hold")
    tr = fs.evaluate(v, replace(OK, battery=BatteryLevel.CRITICAL), s)
    assert [e.failsafe for e in tr if e.kind is Kind.FAILSAFE] == [Failsafe.BATTERY_LOW, Failsafe.BATTERY_CRITICAL]
    assert v.mode is Mode.HOLD


def test_bottom_lock_lost_past_its_timeout_reports_and_acts_per_fs_dvl_act():
    lost = replace(OK, velocity_lost_s=2.5)
    v, fs = armed_in(), Failsafes()
    assert fs.evaluate(v, replace(OK, velocity_lost_s=1.9), replace(S, velocity_timeout_s=2.0)) == []
    tr = fs.evaluate(v, lost, replace(S, velocity_timeout_s=2.0, velocity_action="crab"))
    assert v.mode is Mode.AUTO and not fs.stop_thrusters  # the mission goes on
    assert said(tr) == [(Kind.FAILSAFE, Failsafe.VELOCITY, Mode.AUTO)]
    assert said(fs.evaluate(v, OK, S)) == [(Kind.FAILSAFE_CLEARED, Failsafe.VELOCITY, Mode.AUTO)]
    for action, mode in (("hold", Mode.HOLD), ("loiter", Mode.LOITER)):
        v, fs = armed_in(), Failsafes()
        tr = fs.evaluate(v, lost, replace(S, velocity_timeout_s=2.0, velocity_action=action))
        assert v.mode is mode and said(tr)[-1] == (Kind.MODE, Failsafe.VELOCITY, mode)
    v, fs = armed_in(Mode.MANUAL), Failsafes()  # not steering along a route: reported, no mode change
    fs.evaluate(v, lost, replace(S, velocity_timeout_s=2.0, velocity_action="hold"))
    assert v.mode is Mode.MANUAL and Failsafe.VELOCITY in fs.active


def test_a_position_known_worse_than_fs_pos_sigma_says_so_and_acts_per_fs_pos_act():
    s = replace(S, position_limit_m=20.0, position_action="hold")
    v, fs = armed_in(), Failsafes()
    assert fs.evaluate(v, replace(OK, position_sigma_m=19.9), s) == []
    assert fs.evaluate(v, OK, s) == []  # NaN: no onboard estimator, nothing to judge
    tr = fs.evaluate(v, replace(OK, position_sigma_m=23.4), s)
    assert said(tr) == [(Kind.FAILSAFE, Failsafe.POSITION, Mode.AUTO), (Kind.MODE, Failsafe.POSITION, Mode.HOLD)]
    assert tr[0].text == ("Failsafe: position uncertain, sigma 23.4 m above FS_POS_SIGMA 20 m, thrusters stopped")
    assert fs.stop_thrusters and v.mode is Mode.HOLD  # not keeping station on a position it does not know
    assert said(fs.evaluate(v, replace(OK, position_sigma_m=1.0), s)) == [
        (Kind.FAILSAFE_CLEARED, Failsafe.POSITION, Mode.HOLD)
    ]  # a fix brought it back
    v, fs = armed_in(), Failsafes()
    tr = fs.evaluate(v, replace(OK, position_sigma_m=23.4), replace(s, position_action="report"))
    assert v.mode is Mode.AUTO and not fs.stop_thrusters and "flying on by dead reckoning" in tr[0].text
    assert (
        Failsafes().evaluate(armed_in(), replace(OK, position_sigma_m=1e4), replace(s, position_limit_m=0.0)) == []
    )  # off


def test_arming_is_refused_while_the_position_is_not_known_well_enough():
    v = VehicleState()
    why, _ = v.arm(Health(nav_fresh=True, thrusters_ok=True, mission_ready=True, home_set=True, position_known=False))
    assert why == "Arm: Position uncertain (sigma above FS_POS_SIGMA)" and not v.armed


def test_disarmed_vehicle_has_no_failsafe_actions():
    v, fs = VehicleState(), Failsafes()
    assert fs.evaluate(v, FailsafeInputs(nav_fresh=False, thrusters_ok=False), S) == [] and not fs.stop_thrusters


def test_every_failsafe_has_one_row_and_its_actions_are_its_parameters_choices():
    from autopilot.config import PARAMS

    assert [r.failsafe for r in TABLE] == list(Failsafe)
    choices = {p.name: p.choices for p in PARAMS}
    for r in TABLE:
        if r.action_param:
            assert tuple(Action.of(c) for c in choices[r.action_param]) == r.actions, r.failsafe


def test_acting_in_reads_the_rows():
    assert Failsafe.VELOCITY not in acting_in(Mode.MANUAL) and Failsafe.VELOCITY in acting_in(Mode.RTL)
    assert Failsafe.GCS in acting_in(Mode.LOITER)  # by its RTL
    assert Failsafe.NAV in acting_in(Mode.HOLD)
    assert MODES[Mode.MANUAL].failsafes() == acting_in(Mode.MANUAL)


def test_the_bottom_lock_timer_counts_from_the_first_sample_without_velocity():
    t = BottomLockTimer()
    t.update(10.0, True)
    assert t.lost_s(10.0) == 0.0
    t.update(11.0, False)
    t.update(12.5, False)
    assert t.lost_s(12.5) == pytest.approx(1.5)
    t.update(13.0, True)
    assert t.lost_s(13.0) == 0.0


# -- the events' text -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "event,text",
    [
        (Event(Kind.ARMED, True, Mode.HOLD), "Armed in HOLD"),
        (Event(Kind.ARMED, True, Mode.AUTO, Cause.FORCED), "Armed in AUTO (forced)"),
        (Event(Kind.DISARMED, False, Mode.AUTO, Cause.COMMAND), "Disarmed: by command"),
        (Event(Kind.DISARMED, False, Mode.AUTO, Cause.FAILSAFE, Failsafe.ESC), "Disarmed: ESC failsafe"),
        (Event(Kind.MODE, True, Mode.GUIDED), "Mode GUIDED"),
        (Event(Kind.MODE, True, Mode.HOLD, Cause.MISSION_COMPLETE), "Mode HOLD: mission complete"),
        (Event(Kind.MODE, True, Mode.HOLD, Cause.FAILSAFE, Failsafe.VELOCITY), "Mode HOLD: bottom lock failsafe"),
        (
            Event(Kind.FAILSAFE, True, Mode.AUTO, Cause.FAILSAFE, Failsafe.NAV, "navigation stale, thrusters stopped"),
            "Failsafe: navigation stale, thrusters stopped",
        ),
        (
            Event(Kind.FAILSAFE_CLEARED, True, Mode.AUTO, Cause.FAILSAFE, Failsafe.BATTERY_LOW),
            "Failsafe cleared: battery_low",
        ),
        (Event(Kind.ARRIVED, True, Mode.RTL, Cause.HOME_REACHED), "RTL: home reached, keeping station there"),
        (Event(Kind.MOTOR_TEST_DONE, False, Mode.HOLD), "Motor test finished"),
    ],
)
def test_the_statustext_is_derived_from_the_event(event, text):
    assert event.text == text


def test_the_docs_carry_the_generated_failsafe_and_mode_tables():
    doc = (DOCS / "vehicle.md").read_text()
    assert failsafe_table() in doc, "run: python -m autopilot.reference failsafes (into docs/vehicle.md)"
    assert mode_table() in doc, "run: python -m autopilot.reference modes (into docs/vehicle.md)"


def test_the_pilot_learns_the_crab_exactly_when_the_bottom_lock_row_says_crab():
    """crab_after_s (navigation, below the failsafes) reads FS_DVL_ACT's choice: it agrees with
    the failsafe table's Action for every choice the parameter has."""
    spec = next(q for q in PARAMS if q.name == "FS_DVL_ACT")
    for k, choice in enumerate(spec.choices):
        p = Params().replace(FS_DVL_ACT=k, FS_DVL_TOUT=4.0)
        assert (crab_after_s(p) == 4.0) is (Action.of(choice) is Action.CRAB), choice
        assert crab_after_s(p) is None or Action.of(choice) is Action.CRAB


def test_the_sticks_fly_manual_and_go_to_points_are_for_guided_as_in_ardupilot_rover():
    """Which mode takes which request is read from the mode classes: the sticks fly MANUAL and
    ALT_HOLD (ArduSub's, the depth held), go-to points are for GUIDED alone."""
    assert STICK_MODES == {Mode.MANUAL, Mode.ALT_HOLD} and TARGET_MODE is Mode.GUIDED
    assert not MODES[Mode.MANUAL].holds_depth and MODES[Mode.ALT_HOLD].holds_depth
    assert [m for m, c in MODES.items() if c.takes_target] == [Mode.GUIDED]
