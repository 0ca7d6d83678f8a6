"""The vehicle per tick (core.vehicle.behaviour): every mode, the transitions between them, every failsafe
raised and cleared. Expected values come from the mixer's equations and the mission's items,
not from a run of the code."""

import math

import pytest

from autopilot.config import Params
from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import Mission, MissionItem
from autopilot.core.mission.store import MissionState, MissionStore
from autopilot.core.vehicle.behaviour import VehicleBehaviour
from autopilot.core.vehicle.events import Cause, Event, Kind
from autopilot.core.vehicle.failsafes import Failsafe as F
from autopilot.core.vehicle.modes import Mode, Route
from autopilot.core.vehicle.requests import (
    CurrentItemSet,
    GuidedTarget,
    ManualInput,
    MissionReplaced,
    MissionStart,
    ParamsChanged,
    SpeedChange,
)
from autopilot.core.vehicle.tick import ItemReached, TickInput
from autopilot.types import NavState

ORIGIN = Home(59.88, 10.65)
H = 0.02
P = Params()
MAX_N, MAX_RPM, ARM = P["THR_MAX_N"], P["THR_MAX_RPM"], P["MIX_ARM"]


def wp(north, east):
    lat, lon = ORIGIN.to_latlon(north, east)
    return MissionItem(16, 6, x=lat, y=lon)


# items 0 and 2 are waypoints 20 m and 40 m north; item 1 is a DO_CHANGE_SPEED (not a waypoint)
MISSION = Mission((wp(20.0, 0.0), MissionItem(178, 2, param2=0.8), wp(40.0, 0.0)))


class Sim:
    """Time and a nav state the test moves by hand; one tick() per control step."""

    def __init__(self, mission=MISSION, params=P, home=ORIGIN):
        self.store = MissionStore(mission, home)
        self.b = VehicleBehaviour(params, self.store, ORIGIN, h=H, manual_timeout_s=0.5)
        self.t = 100.0
        self.x = self.y = 0.0
        self.nav_fresh, self.thr_ok, self.gcs_age, self.overruns = True, True, None, 0

    def nav(self):
        return NavState(self.t, self.x, self.y, 0.0, 0.0, 0.0, 0.0)

    def tick(self, **kw):
        self.t += H
        inp = dict(
            now=self.t,
            nav=self.nav(),
            nav_fresh=self.nav_fresh,
            thrusters_ok=self.thr_ok,
            thrusters_reason="" if self.thr_ok else "no ESC status from stbd",
            gcs_age_s=self.gcs_age,
            overruns_in_a_row=self.overruns,
        )
        inp.update(kw)
        return self.b.tick(TickInput(**inp))

    def armed_in(self, mode):
        self.tick()  # one tick with fresh nav and thrusters: the health the checks read
        v = self.b.vehicle
        assert v.arm(self.b.health) == (None, [Event(Kind.ARMED, True, v.mode)])
        if mode is not v.mode:
            why, _ = v.set_mode(mode, self.b.health)
            assert why is None
        return self


def said(events):
    """The events as (kind, why, mode): why is the failsafe, else the cause."""
    events = events.events if hasattr(events, "events") else events
    return [(e.kind, e.failsafe or e.cause, e.mode) for e in events if isinstance(e, Event)]


def reached(out):
    return [e for e in out.events if isinstance(e, ItemReached)]


# -- HOLD, LOITER, disarmed ------------------------------------------------------------------
def test_disarmed_and_a_drifting_hold_command_zero_whatever_the_sticks():
    s = Sim(params=P.replace(HOLD_KEEP_POS=0))
    s.b.request(ManualInput(1.0, 1.0, 0.0), s.t)
    out = s.tick()
    assert (out.rpm_port, out.rpm_stbd, out.events) == (0.0, 0.0, [])
    s.armed_in(Mode.HOLD)
    s.b.request(ManualInput(1.0, 1.0, 0.0), s.t)
    out = s.tick()
    assert (out.rpm_port, out.rpm_stbd, out.pilot, s.b.route) == (0.0, 0.0, None, None)


@pytest.mark.parametrize("mode,route", [(Mode.HOLD, Route.HOLD), (Mode.LOITER, Route.LOITER)])
def test_hold_and_loiter_keep_station_where_they_began_drifting_inside_the_radius(mode, route):
    s = Sim()
    s.x, s.y = 3.0, 4.0
    s.armed_in(mode)
    out = s.tick()
    assert s.b.route is route and s.b.pilot.station.x_p == 3.0 and s.b.pilot.station.y_p == 4.0
    assert (out.rpm_port, out.rpm_stbd) == (0.0, 0.0)  # on the point: thrusters off
    s.x = 3.0 - (P["LOIT_RADIUS"] + 0.5)  # pushed 2.5 m south of it, bow north: drive back
    out = s.tick()
    assert out.pilot.guidance.approach and out.rpm_port > 0.0 and out.rpm_stbd > 0.0


def test_hold_stops_keeping_station_when_hold_keep_pos_is_cleared():
    s = Sim().armed_in(Mode.HOLD)
    s.tick()
    assert s.b.route is Route.HOLD
    s.b.request(ParamsChanged(P.replace(HOLD_KEEP_POS=0), "HOLD_KEEP_POS"), s.t)
    out = s.tick()
    assert s.b.route is None and out.pilot is None


# -- MANUAL ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "surge,yaw,tp,ts",
    [
        (1.0, 0.0, MAX_N, MAX_N),  # full surge stick: both thrusters' full force
        (0.5, 0.0, MAX_N / 2, MAX_N / 2),
        (0.0, 1.0, MAX_N, -MAX_N),  # full yaw stick: the pair's full moment, 2 arm T_max
        (0.0, -0.25, -MAX_N / 4, MAX_N / 4),
    ],
)
def test_manual_mixes_the_sticks_to_thrust(surge, yaw, tp, ts):
    s = Sim().armed_in(Mode.MANUAL)
    s.b.request(ManualInput(surge, yaw, -1.0), s.t)
    out = s.tick()
    k = MAX_N / MAX_RPM**2  # T = k n |n|
    assert out.thrust_port_n == pytest.approx(tp) and out.thrust_stbd_n == pytest.approx(ts)
    assert out.rpm_port == pytest.approx(math.copysign(math.sqrt(abs(tp) / k), tp))
    assert out.tau_u_n == pytest.approx(tp + ts) and out.tau_r_nm == pytest.approx(ARM * (tp - ts))


def test_manual_sticks_older_than_the_timeout_count_as_centred():
    s = Sim().armed_in(Mode.MANUAL)
    s.b.request(ManualInput(1.0, 0.0, -1.0), s.t)  # stamped with the control clock, not the sender's
    for _ in range(int(0.5 / H) - 1):
        assert s.tick().rpm_port == pytest.approx(MAX_RPM)
    for _ in range(3):
        out = s.tick()
    assert (out.rpm_port, out.rpm_stbd) == (0.0, 0.0)


# -- AUTO -----------------------------------------------------------------------------------
def test_auto_runs_the_mission_item_by_item_and_ends_in_hold():
    s = Sim().armed_in(Mode.AUTO)
    out = s.tick()
    assert s.b.route is Route.MISSION and s.store.running and s.store.current == 0
    assert out.pilot is not None and out.rpm_port > 0.0 and out.rpm_stbd > 0.0  # ahead to 20 m north
    s.x = 19.5  # inside WP_RADIUS (2 m) of item 0
    out = s.tick()
    assert reached(out) == [ItemReached(0, 2)] and s.store.current == 2  # item 1 is no waypoint
    s.x = 39.5
    out = s.tick()
    assert reached(out) == [ItemReached(2, None)]
    assert (
        said(out) == [(Kind.MODE, Cause.MISSION_COMPLETE, Mode.HOLD)] and s.b.vehicle.mode is Mode.HOLD
    )  # MIS_DONE_BEHAVE 0
    assert (out.rpm_port, out.rpm_stbd) == (0.0, 0.0) and not s.store.running and s.store.current == 2
    assert out.events.index(reached(out)[0]) < len(out.events) - 1  # reached, then complete
    assert s.store.state is MissionState.COMPLETE
    s.tick()
    assert s.b.route is Route.HOLD and s.b.pilot.station.x_p == pytest.approx(39.5)  # where it ended


def finish_into_loiter():
    """A mission with MIS_DONE_BEHAVE loiter run to its end (item 2, 40 m north); the tick that ends it."""
    s = Sim(params=P.replace(MIS_DONE_BEHAVE=1)).armed_in(Mode.AUTO)
    s.tick()
    s.store.set_current(2)
    s.b.request(CurrentItemSet(2), s.t)
    s.tick()
    s.x = 39.5
    return s, s.tick()


def test_mis_done_behave_loiter_keeps_station_at_the_last_waypoint():
    s, out = finish_into_loiter()
    assert said(out) == [(Kind.MODE, Cause.MISSION_COMPLETE, Mode.LOITER)]
    s.tick()
    assert s.b.route is Route.LOITER and s.b.pilot.station.x_p == pytest.approx(40.0)


def test_a_pause_keeps_station_and_auto_again_resumes_the_interrupted_leg():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    s.x = 19.5
    s.tick()
    assert s.store.current == 2 and s.store.state is MissionState.ACTIVE
    s.b.vehicle.set_mode(Mode.HOLD, s.b.health)  # MAVSDK's pause_mission, QGC's Pause
    s.y = 3.0  # pushed off the leg while paused
    out = s.tick()
    assert s.b.route is Route.HOLD and not s.store.running and s.store.state is MissionState.PAUSED
    assert (s.b.pilot.station.x_p, s.b.pilot.station.y_p) == (19.5, 3.0) and (out.rpm_port, out.rpm_stbd) == (0.0, 0.0)
    s.b.vehicle.set_mode(Mode.AUTO, s.b.health)
    s.b.request(MissionStart(), s.t)  # what the endpoint sends with AUTO
    s.tick()
    assert s.store.running and s.store.current == 2 and s.b.pilot.guidance.n_waypoints == 1  # only item 2 left
    assert s.b.pilot.guidance.leg_start() == pytest.approx((20.0, 0.0))  # the leg from item 0, not from the vehicle
    assert s.store.state is MissionState.ACTIVE


def test_a_run_started_afresh_begins_its_leg_where_the_vehicle_is():
    s = Sim()
    s.x, s.y = 1.0, 2.0
    s.armed_in(Mode.AUTO)
    s.tick()
    assert s.b.pilot.guidance.leg_start() == (1.0, 2.0)


def test_auto_after_a_complete_mission_starts_it_again_from_the_first_item():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    s.store.set_current(2)
    s.b.request(CurrentItemSet(2), s.t)
    s.tick()
    s.x = 39.5
    s.tick()
    assert s.store.state is MissionState.COMPLETE and s.b.vehicle.mode is Mode.HOLD
    s.b.vehicle.set_mode(Mode.AUTO, s.b.health)
    s.b.request(MissionStart(), s.t)
    s.tick()
    assert s.store.running and s.store.current == 0 and s.b.pilot.guidance.n_waypoints == 2


def test_a_current_item_set_while_running_restarts_the_run_there():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    s.store.set_current(2)  # what the mission protocol does, then it emits the event
    s.b.request(CurrentItemSet(2), s.t)
    assert s.b.route is None
    s.tick()
    assert s.b.route is Route.MISSION and s.store.current == 2 and s.b.pilot.guidance.n_waypoints == 1


def test_a_mission_replaced_while_running_stops_the_vehicle_in_hold():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    new = Mission((wp(5.0, 5.0),))
    s.store.replace(new)
    tr = s.b.request(MissionReplaced(new, None), s.t)
    assert said(tr) == [(Kind.MODE, Cause.MISSION_REPLACED, Mode.HOLD)] and s.b.route is None
    assert s.tick().rpm_port == 0.0


def test_auto_without_a_waypoint_from_the_current_item_falls_back_to_hold():
    s = Sim(Mission((wp(20.0, 0.0), MissionItem(178, 2, param2=0.8))))
    s.armed_in(Mode.AUTO)
    s.store.set_current(1)  # only a DO_CHANGE_SPEED from here on
    out = s.tick()
    assert said(out) == [(Kind.MODE, Cause.NO_WAYPOINT, Mode.HOLD)] and s.b.route is None


def test_disarming_ends_the_route():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    s.b.vehicle.disarm(Cause.COMMAND)
    out = s.tick()
    assert s.b.route is None and not s.store.running and (out.rpm_port, out.rpm_stbd) == (0.0, 0.0)


# -- a mode change runs exit and enter at once (core.vehicle.modes) ---------------------------------
def test_leaving_auto_mid_leg_pauses_the_mission_at_once_not_at_the_next_tick():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    assert s.store.state is MissionState.ACTIVE
    s.b.vehicle.set_mode(Mode.LOITER, s.b.health)
    assert s.store.state is MissionState.PAUSED and s.b.route is None  # before any tick
    assert s.b.runner.run is None


def test_a_failsafes_mode_change_exits_the_mode_in_the_same_tick():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    s.nav_fresh = False
    s.tick()
    assert s.b.vehicle.mode is Mode.HOLD and s.store.state is MissionState.PAUSED and s.b.route is None


def test_leaving_guided_drops_a_target_not_yet_flown_and_a_target_outside_guided_is_ignored():
    s = Sim().armed_in(Mode.GUIDED)
    s.nav_fresh = False  # the leg cannot start yet
    s.b.request(GuidedTarget(0.0, 30.0, 0.5), s.t)
    s.tick()
    s.b.vehicle.set_mode(Mode.HOLD, s.b.health)
    s.b.request(GuidedTarget(0.0, -30.0, 0.5), s.t)  # not in GUIDED: not for a later GUIDED
    s.nav_fresh = True
    s.tick()
    s.b.vehicle.set_mode(Mode.GUIDED, s.b.health)
    out = s.tick()
    assert s.b.route is None and (out.rpm_port, out.rpm_stbd) == (0.0, 0.0)


def test_leaving_loiter_forgets_the_finished_missions_point():
    s, _ = finish_into_loiter()  # LOITER at the last waypoint, 40 m north
    assert s.b.modes[Mode.LOITER].at == pytest.approx((40.0, 0.0))
    s.b.vehicle.set_mode(Mode.HOLD, s.b.health)
    s.b.vehicle.set_mode(Mode.LOITER, s.b.health)
    s.x, s.y = 10.0, 5.0
    s.tick()
    assert (s.b.pilot.station.x_p, s.b.pilot.station.y_p) == (10.0, 5.0)  # where LOITER began this time


def test_each_mode_is_an_object_of_its_class_and_the_current_one_follows_the_vehicle():
    from autopilot.core.vehicle.modes import MODES

    s = Sim()
    s.tick()  # the health the mode checks read
    assert {m: type(o) for m, o in s.b.modes.items()} == MODES
    for mode in (Mode.MANUAL, Mode.LOITER, Mode.RTL, Mode.GUIDED, Mode.AUTO, Mode.HOLD):
        assert s.b.vehicle.set_mode(mode, s.b.health)[0] is None
        assert s.b.current is s.b.modes[mode] and s.b.current.number is mode


# -- GUIDED ---------------------------------------------------------------------------------
def test_guided_goes_to_the_target_then_keeps_station_there():
    s = Sim().armed_in(Mode.GUIDED)
    out = s.tick()
    assert s.b.route is None and (out.rpm_port, out.rpm_stbd) == (0.0, 0.0)  # no target yet: stay put
    s.b.request(GuidedTarget(0.0, 30.0, 0.5), s.t)
    out = s.tick()
    assert s.b.route is Route.GUIDED and out.rpm_port > out.rpm_stbd  # target due east: turn to starboard
    assert s.b.pilot.guidance.n_waypoints == 1
    s.y = 29.0
    out = s.tick()
    assert said(out) == [(Kind.ARRIVED, Cause.GUIDED_TARGET_REACHED, Mode.GUIDED)] and reached(out) == []
    s.tick()
    assert s.b.vehicle.mode is Mode.GUIDED and s.b.route is Route.GUIDED and s.b.pilot.loitering
    assert (s.b.pilot.station.x_p, s.b.pilot.station.y_p) == pytest.approx((0.0, 30.0))  # at the target


def test_a_new_guided_target_replaces_the_leg():
    s = Sim().armed_in(Mode.GUIDED)
    s.b.request(GuidedTarget(0.0, 30.0, 0.5), s.t)
    s.tick()
    s.b.request(GuidedTarget(0.0, -30.0, 0.5), s.t)
    out = s.tick()
    assert s.b.route is Route.GUIDED and out.rpm_stbd > out.rpm_port  # now due west: turn to port


# -- RTL ------------------------------------------------------------------------------------
def test_rtl_goes_home_then_keeps_station_there():
    home = Home(*ORIGIN.to_latlon(-30.0, 0.0))
    s = Sim(home=home).armed_in(Mode.RTL)
    s.x = 0.0
    out = s.tick()
    assert s.b.route is Route.RTL and said(out) == []
    assert s.b.pilot.guidance.n_waypoints == 1
    s.x = -29.5
    out = s.tick()
    assert said(out) == [(Kind.ARRIVED, Cause.HOME_REACHED, Mode.RTL)] and not s.store.running
    s.tick()
    assert s.b.vehicle.mode is Mode.RTL and s.b.pilot.loitering and s.b.pilot.station.x_p == pytest.approx(-30.0)


# -- failsafes ------------------------------------------------------------------------------
def test_stale_navigation_stops_the_thrusters_and_holds_until_it_returns():
    s = Sim().armed_in(Mode.AUTO)
    assert s.tick().rpm_port > 0.0
    s.nav_fresh = False
    out = s.tick()
    assert said(out) == [(Kind.FAILSAFE, F.NAV, Mode.AUTO), (Kind.MODE, F.NAV, Mode.HOLD)]
    assert (out.rpm_port, out.rpm_stbd) == (0.0, 0.0) and s.b.route is None
    s.nav_fresh = True
    out = s.tick()
    assert (
        said(out) == [(Kind.FAILSAFE_CLEARED, F.NAV, Mode.HOLD)] and s.b.vehicle.mode is Mode.HOLD
    )  # it does not resume


def test_lost_esc_status_disarms():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    s.thr_ok = False
    out = s.tick()
    assert said(out) == [(Kind.FAILSAFE, F.ESC, Mode.AUTO), (Kind.DISARMED, F.ESC, Mode.AUTO)]
    assert "no ESC status from stbd" in out.events[0].detail
    assert not s.b.vehicle.armed and (out.rpm_port, out.rpm_stbd) == (0.0, 0.0)
    s.thr_ok = True
    assert said(s.tick()) == [(Kind.FAILSAFE_CLEARED, F.ESC, Mode.AUTO)]


@pytest.mark.parametrize("action,mode", [(0, Mode.AUTO), (1, Mode.HOLD)])
def test_gcs_loss_continues_or_holds(action, mode):
    s = Sim(params=P.replace(FS_GCS_ACT=action)).armed_in(Mode.AUTO)
    s.gcs_age = 1.0
    s.tick()
    s.gcs_age = P["FS_GCS_TOUT"] + 0.1
    out = s.tick()
    assert said(out)[0][:2] == (Kind.FAILSAFE, F.GCS)
    assert s.b.vehicle.mode is mode
    s.gcs_age = 0.5
    assert [k[:2] for k in said(s.tick())] == [(Kind.FAILSAFE_CLEARED, F.GCS)]


def test_gcs_loss_with_rtl_really_goes_home():
    """Before the redesign the failsafe's RTL kept following the mission (the route was only
    started from a GCS's mode command)."""
    home = Home(*ORIGIN.to_latlon(-30.0, 0.0))
    s = Sim(params=P.replace(FS_GCS_ACT=2), home=home).armed_in(Mode.AUTO)
    s.gcs_age = 1.0
    s.tick()
    s.gcs_age = 10.0
    out = s.tick()
    assert (Kind.MODE, F.GCS, Mode.RTL) in said(out) and s.b.route is Route.RTL
    assert s.b.pilot.guidance.n_waypoints == 1  # the leg home, not the mission's two waypoints
    assert out.rpm_port != out.rpm_stbd  # home is astern: turning


def test_an_overrun_burst_holds_and_clears():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    s.overruns = int(P["FS_OVR_BURST"])
    out = s.tick()
    assert said(out) == [(Kind.FAILSAFE, F.OVERRUN, Mode.AUTO), (Kind.MODE, F.OVERRUN, Mode.HOLD)]
    s.overruns = 0
    assert [k[:2] for k in said(s.tick())] == [(Kind.FAILSAFE_CLEARED, F.OVERRUN)]


def test_a_non_finite_controller_output_holds_on_the_next_tick_with_zero_thrust_meanwhile():
    s = Sim().armed_in(Mode.AUTO)
    s.tick()
    s.b.pilot.heading_ctl.step = lambda *a, **k: math.nan  # a controller that cannot answer
    out = s.tick()
    assert (out.rpm_port, out.rpm_stbd) == (0.0, 0.0) and said(out) == []
    out = s.tick()
    assert [k[:2] for k in said(out)] == [(Kind.FAILSAFE, F.CONTROLLER), (Kind.MODE, F.CONTROLLER)]
    assert [k[:2] for k in said(s.tick())] == [(Kind.FAILSAFE_CLEARED, F.CONTROLLER)]


def test_one_failsafe_evaluation_a_tick_a_controller_fault_does_not_clear_an_active_gcs_failsafe():
    """Regression: the runtime evaluated the failsafes a second time in a tick with made-up
    inputs after a non-finite output, which cleared an active GCS failsafe ("Failsafe cleared:
    gcs") and raised it again on the next tick."""
    s = Sim(params=P.replace(FS_GCS_ACT=0)).armed_in(Mode.AUTO)  # continue: keep following
    s.gcs_age = 1.0
    s.tick()
    s.gcs_age = 10.0
    assert said(s.tick())[0][:2] == (Kind.FAILSAFE, F.GCS)
    s.b.pilot.heading_ctl.step = lambda *a, **k: math.nan
    seen = []
    for _ in range(3):
        seen += [k[:2] for k in said(s.tick())]
    assert (Kind.FAILSAFE_CLEARED, F.GCS) not in seen and (Kind.FAILSAFE, F.GCS) not in seen
    assert F.GCS in s.b.failsafes.active


# -- requests ---------------------------------------------------------------------------------
def test_parameters_and_speed_reach_the_pilot_and_the_failsafes_at_the_next_step():
    """A DO_CHANGE_SPEED right after a parameter write keeps the write (it was lost: the speed
    was applied to the pilot's old set, replacing the pending one)."""
    s = Sim()
    s.b.request(ParamsChanged(P.replace(FS_GCS_TOUT=20.0, WP_SPEED=0.7), "FS_GCS_TOUT"), s.t)
    assert s.b.fs_settings.gcs_timeout_s == 20.0
    s.b.request(SpeedChange(1.3), s.t)
    s.armed_in(Mode.AUTO)
    s.tick()
    assert s.b.pilot.params["WP_SPEED"] == 1.3 and s.b.pilot.params["FS_GCS_TOUT"] == 20.0


# -- mission items planners send: holds, loiters, delays, home changes ------------------------
def run_until(s, pred, seconds):
    for _ in range(int(seconds / H)):
        out = s.tick()
        if pred(out):
            return out
    raise AssertionError("condition not met in time")


def test_a_waypoint_hold_keeps_station_there_with_the_waypoint_current_then_goes_on():
    held = MissionItem(16, 6, param1=3.0, x=wp(20.0, 0.0).x, y=wp(20.0, 0.0).y)
    s = Sim(Mission((held, wp(40.0, 0.0)))).armed_in(Mode.AUTO)
    s.tick()
    assert s.b.pilot.guidance.n_waypoints == 1  # the segment ends at the waypoint with a hold
    s.x = 19.5
    out = s.tick()
    assert reached(out) == [ItemReached(0, 1)] and s.store.current == 0  # reached; current while holding
    assert s.b.pilot.loitering and s.b.pilot.station.x_p == pytest.approx(20.0)
    t0 = s.t
    out = run_until(s, lambda o: not s.b.pilot.loitering, 5.0)
    assert s.t - t0 == pytest.approx(3.0, abs=2 * H) and s.store.current == 1 and reached(out) == []
    assert s.b.pilot.guidance.leg_start() == pytest.approx((20.0, 0.0))  # on from the waypoint


def test_a_nav_delay_is_current_while_it_lasts_and_reached_when_it_ends():
    s = Sim(
        Mission((wp(20.0, 0.0), MissionItem(93, 2, param1=2.0, param2=-1, param3=-1, param4=-1), wp(40.0, 0.0)))
    ).armed_in(Mode.AUTO)
    s.tick()
    s.x = 19.5
    out = s.tick()
    assert reached(out) == [ItemReached(0, 2)] and s.store.current == 1  # the delay item
    out = run_until(s, lambda o: reached(o), 3.0)
    assert reached(out) == [ItemReached(1, 2)] and s.store.current == 2 and not s.b.pilot.loitering


def test_a_delay_before_the_first_waypoint_keeps_station_where_the_run_began():
    s = Sim(Mission((MissionItem(93, 2, param1=1.0), wp(20.0, 0.0))))
    s.x, s.y = 2.0, 3.0
    s.armed_in(Mode.AUTO)
    s.tick()
    assert s.b.pilot.loitering and (s.b.pilot.station.x_p, s.b.pilot.station.y_p) == (2.0, 3.0) and s.store.current == 0
    out = run_until(s, lambda o: reached(o), 2.0)
    assert reached(out) == [ItemReached(0, 1)] and s.b.pilot.guidance.leg_start() == (2.0, 3.0)


def test_loiter_unlimited_keeps_station_until_told_and_the_mission_stays_active():
    unlim = MissionItem(17, 6, x=wp(20.0, 0.0).x, y=wp(20.0, 0.0).y)
    s = Sim(Mission((unlim, wp(40.0, 0.0)))).armed_in(Mode.AUTO)
    s.tick()
    s.x = 19.5
    s.tick()
    for _ in range(int(60.0 / H)):
        s.tick()
    assert s.b.pilot.loitering and s.store.current == 0 and s.store.state is MissionState.ACTIVE
    s.store.set_current(1)  # the GCS moves it on (MISSION_SET_CURRENT)
    s.b.request(CurrentItemSet(1), s.t)
    s.tick()
    assert not s.b.pilot.loitering and s.store.current == 1


def test_a_hold_on_the_last_waypoint_completes_the_mission_when_it_ends():
    held = MissionItem(19, 6, param1=1.0, x=wp(20.0, 0.0).x, y=wp(20.0, 0.0).y)  # NAV_LOITER_TIME
    s = Sim(Mission((held,))).armed_in(Mode.AUTO)
    s.tick()
    s.x = 19.5
    out = s.tick()
    assert reached(out) == [ItemReached(0, None)] and s.b.vehicle.mode is Mode.AUTO
    out = run_until(s, lambda o: said(o), 2.0)
    assert said(out) == [(Kind.MODE, Cause.MISSION_COMPLETE, Mode.HOLD)] and s.store.state is MissionState.COMPLETE


def test_do_set_home_takes_effect_at_the_waypoint_before_it():
    new_home = ORIGIN.to_latlon(-5.0, 5.0)
    s = Sim(
        Mission(
            (
                wp(20.0, 0.0),
                MissionItem(179, 0, x=new_home[0], y=new_home[1]),
                wp(40.0, 0.0),
                MissionItem(179, 2, param1=1.0),
            )
        )
    ).armed_in(Mode.AUTO)
    s.tick()
    assert s.store.home == ORIGIN
    s.x = 19.5
    out = s.tick()
    assert s.store.home.lat_deg == pytest.approx(new_home[0]) and said(out)[0][0] is Kind.HOME_SET
    s.x, s.y = 39.5, 0.25
    out = s.tick()
    here = ORIGIN.to_latlon(39.5, 0.25)  # param1 = 1: where the vehicle is
    assert s.store.home.lat_deg == pytest.approx(here[0]) and s.store.home.lon_deg == pytest.approx(here[1])


# -- motor test -------------------------------------------------------------------------------
def test_a_motor_test_turns_the_thrusters_while_disarmed_for_its_time_and_arming_ends_it():
    from autopilot.core.vehicle.requests import MotorTest

    s = Sim()
    s.b.request(MotorTest(0.25, -0.1, 1.0), s.t)
    out = s.tick()
    assert out.thrust_port_n == pytest.approx(0.25 * MAX_N) and out.thrust_stbd_n == pytest.approx(-0.1 * MAX_N)
    out = run_until(s, lambda o: said(o), 1.5)
    assert said(out) == [(Kind.MOTOR_TEST_DONE, None, Mode.HOLD)] and (out.rpm_port, out.rpm_stbd) == (0.0, 0.0)
    s.b.request(MotorTest(0.0, 0.0, 1.0, -0.5), s.t)  # the vertical thruster, half up
    out = s.tick()
    assert out.thrust_vert_n == pytest.approx(-0.5 * P["THR_V_MAX_N"])
    assert out.rpm_vert == pytest.approx(-P["THR_V_MAX_RPM"] * math.sqrt(0.5)) and out.rpm_port == 0.0
    s.b.request(MotorTest(0.25, 0.25, 5.0), s.t)
    assert s.tick().rpm_port > 0.0
    s.armed_in(Mode.HOLD)
    s.tick()
    assert s.b._motor_test is None


def test_a_condition_delay_holds_back_the_do_items_after_it():
    # wp 20 N; CONDITION_DELAY 2 s; DO_CHANGE_SPEED 0.6; wp 40 N; DO_CHANGE_SPEED 0.9 (not delayed); wp 60 N
    s = Sim(
        Mission(
            (
                wp(20.0, 0.0),
                MissionItem(112, 2, param1=2.0),
                MissionItem(178, 2, param2=0.6),
                wp(40.0, 0.0),
                MissionItem(178, 2, param2=0.9),
                wp(60.0, 0.0),
            )
        )
    ).armed_in(Mode.AUTO)
    s.tick()
    s.x = 19.5
    s.tick()  # item 0 reached: the delay starts
    g = s.b.pilot.guidance
    assert g.step(20.0, 0.0, 1.0, 0.0, H).speed_d == pytest.approx(P["WP_SPEED"])  # not yet
    for _ in range(int(2.0 / H) + 2):
        s.tick()
    assert g.step(25.0, 0.0, 1.0, 0.0, H).speed_d == pytest.approx(0.6)  # 2 s later, on the leg to 40 N
    # leg to 20 N at the cruise speed (NaN), to 40 N at the delayed 0.6, to 60 N at the later, undelayed 0.9
    assert list(s.b.runner.run.speed) == pytest.approx([math.nan, 0.6, 0.9], nan_ok=True)
