"""Arming, modes and each failsafe of the vehicle state machine."""

from autopilot.core.vehicle import FailsafeInputs, FailsafeSettings, Health, Mode, Vehicle

GOOD = Health(nav_fresh=True, thrusters_ok=True, mission_ready=True, home_set=True)
OK = FailsafeInputs(nav_fresh=True, thrusters_ok=True, gcs_age_s=0.5, home_set=True)
S = FailsafeSettings(gcs_timeout_s=5.0, gcs_action="hold", overrun_burst=5)


def armed_auto():
    v = Vehicle()
    assert v.arm(GOOD)[0] is None
    assert v.set_mode(Mode.AUTO, GOOD)[0] is None
    return v


def test_pre_arm_checks_say_why():
    v = Vehicle()
    assert v.arm(Health())[0] == "Arm refused: navigation not fresh"
    assert v.arm(Health(nav_fresh=True))[0] == "Arm refused: thrusters not answering"
    v.set_mode(Mode.MANUAL, GOOD)
    why, tr = v.arm(Health(nav_fresh=True, thrusters_ok=True))
    assert why is None and v.armed and tr[0].text == "Armed in MANUAL"


def test_nav_stale_stops_thrusters_at_once_and_falls_back_to_hold():
    v = armed_auto()
    tr = v.failsafes(FailsafeInputs(nav_fresh=False, thrusters_ok=True, home_set=True), S)
    assert v.stop_thrusters and v.mode is Mode.HOLD and v.armed
    assert [t.text for t in tr] == ["Failsafe: navigation stale, thrusters stopped", "Mode HOLD: navigation failsafe"]
    assert v.failsafes(FailsafeInputs(nav_fresh=False, thrusters_ok=True), S) == []  # reported once
    tr = v.failsafes(OK, S)
    assert not v.stop_thrusters and [t.text for t in tr] == ["Failsafe cleared: nav"] and v.mode is Mode.HOLD


def test_esc_loss_disarms():
    v = armed_auto()
    tr = v.failsafes(FailsafeInputs(nav_fresh=True, thrusters_ok=False, thrusters_reason="no ESC status from stbd"), S)
    assert not v.armed and v.stop_thrusters
    assert "no ESC status from stbd" in tr[0].text and tr[1].text == "Disarmed: ESC failsafe"


def test_gcs_loss_actions():
    for action, expect in (("continue", Mode.AUTO), ("hold", Mode.HOLD), ("rtl", Mode.RTL)):
        v = armed_auto()
        s = FailsafeSettings(5.0, action, 5)
        v.failsafes(FailsafeInputs(nav_fresh=True, thrusters_ok=True, gcs_age_s=4.0, home_set=True), s)
        assert v.mode is Mode.AUTO
        tr = v.failsafes(FailsafeInputs(nav_fresh=True, thrusters_ok=True, gcs_age_s=6.0, home_set=True), s)
        assert v.mode is expect and "no GCS heartbeat" in tr[0].text
    v = armed_auto()  # never saw a GCS: no GCS failsafe
    assert v.failsafes(FailsafeInputs(nav_fresh=True, thrusters_ok=True, gcs_age_s=None), S) == []


def test_overrun_burst_and_bad_controller_output():
    v = armed_auto()
    v.failsafes(FailsafeInputs(nav_fresh=True, thrusters_ok=True, overruns_in_a_row=4), S)
    assert v.mode is Mode.AUTO
    v.failsafes(FailsafeInputs(nav_fresh=True, thrusters_ok=True, overruns_in_a_row=5), S)
    assert v.mode is Mode.HOLD
    v = armed_auto()
    tr = v.failsafes(FailsafeInputs(nav_fresh=True, thrusters_ok=True, controller_ok=False), S)
    assert v.stop_thrusters and v.mode is Mode.HOLD and "not finite" in tr[0].text


def test_disarmed_vehicle_has_no_failsafe_actions():
    v = Vehicle()
    assert v.failsafes(FailsafeInputs(nav_fresh=False, thrusters_ok=False), S) == [] and not v.stop_thrusters


def test_bottom_lock_lost_past_its_timeout_reports_and_acts_per_fs_dvl_act():
    from dataclasses import replace

    lost = replace(OK, velocity_lost_s=2.5)
    v = armed_auto()
    assert v.failsafes(replace(OK, velocity_lost_s=1.9), replace(S, velocity_timeout_s=2.0)) == []
    tr = v.failsafes(lost, replace(S, velocity_timeout_s=2.0, velocity_action="crab"))
    assert v.mode is Mode.AUTO and not v.stop_thrusters  # the mission goes on
    assert [t.text for t in tr] == ["Failsafe: bottom lock lost for 2 s, learning the crab angle from the cross-track error"]
    assert [t.text for t in v.failsafes(OK, S)] == ["Failsafe cleared: velocity"]
    for action, mode in (("hold", Mode.HOLD), ("loiter", Mode.LOITER)):
        v = armed_auto()
        tr = v.failsafes(lost, replace(S, velocity_timeout_s=2.0, velocity_action=action))
        assert v.mode is mode and tr[-1].text == f"Mode {mode.name}: bottom lock failsafe"
