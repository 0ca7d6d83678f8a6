"""What the vehicle does each control tick: modes, routes, manual mixing, failsafes. Pure.

:class:`VehicleBehaviour` is the vehicle between its inputs and outputs. Every control tick the
runtime hands it the time, the latest navigation sample, the thrusters' health, the age of the
last GCS heartbeat and the loop's overrun count (:class:`TickInput`), and sends on what it
returns (:class:`TickOutput`): an RPM for each thruster (zeros when disarmed or stopped), and in
order the mode/arming transitions (STATUSTEXT, the log) and the mission items reached. Between
ticks the GCS side hands it requests (core.requests, via :meth:`request`): a new mission or
current item, parameters, a GUIDED target, a cruise speed, sticks.

One tick, in this order:
  1. one failsafe evaluation (core.vehicle.Vehicle.failsafes): stale navigation, ESC loss, GCS
     loss, an overrun burst, a non-finite controller output on the tick before;
  2. the route follows the mode: a route belongs to one mode (the mission run to AUTO, a
     target to GUIDED, the leg home to RTL, a loiter point to LOITER, and to HOLD while
     HOLD_KEEP_POS = 1) and ends when the vehicle leaves that mode or is disarmed; entering
     AUTO (armed, fresh navigation) starts a run from the current item -- or, after a pause,
     resumes the interrupted leg from where it began -- entering RTL a leg to home, a GUIDED
     target a leg to it, LOITER or HOLD station keeping (core.loiter) where the vehicle is;
  3. what the mode asks for: a route -> Pilot.step on it; MANUAL -> the sticks mixed straight
     to thrust (full stick = both thrusters' full surge force / the pair's full moment; sticks
     older than ``manual_timeout_s`` count as centred); HOLD with HOLD_KEEP_POS = 0, or
     disarmed -> zero.
     A finished mission switches to HOLD or LOITER (MIS_DONE_BEHAVE); RTL and GUIDED stay in
     their mode and keep station at home / the target once there (ArduPilot Rover's boats do
     both); a mission replaced while it runs switches to HOLD.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from autopilot.config import Params
from autopilot.types import NavState

from .battery import BatteryMonitor
from .geo import Home
from .geofence import FenceNE, FenceStore
from .mission import HomeChange, Legs, Stop
from .mission_store import MissionState, MissionStore
from .pilot import Pilot, PilotOutput
from .requests import (CurrentItemSet, GuidedTarget, ManualInput, MissionReplaced, MissionStart, MotorTest,
                       ParamsChanged, SpeedChange)
from .thruster_health import ThrusterHealth
from .vehicle import FailsafeInputs, FailsafeSettings, Health, Mode, Transition, Vehicle


@dataclass(frozen=True)
class TickInput:
    now: float  # the control loop's clock (s)
    nav: NavState | None  # the latest navigation sample
    nav_fresh: bool  # ... and it is recent enough to steer by (FS_NAV_TOUT)
    thrusters_ok: bool  # both ESCs answering, the bus working
    thrusters_reason: str = ""  # why not
    gcs_age_s: float | None = None  # since the last GCS heartbeat (None: none seen yet)
    overruns_in_a_row: int = 0
    battery_v: float | None = None  # pack voltage from the ESCs (None: not reported)
    battery_a: float | None = None  # pack current (A)


@dataclass(frozen=True)
class ItemReached:
    index: int  # the mission item passed (index into mission.items)
    next_index: int | None  # the item now current, None at the end of the run


@dataclass
class TickOutput:
    rpm_port: float = 0.0
    rpm_stbd: float = 0.0
    tau_u_n: float = 0.0  # the surge force the thrusters are commanded to give (N)
    tau_r_nm: float = 0.0  # ... and the yaw moment (N m)
    thrust_port_n: float = 0.0  # the thrust of each commanded RPM (N)
    thrust_stbd_n: float = 0.0
    pilot: PilotOutput | None = None  # the pilot's step, when a route was followed
    events: list = field(default_factory=list)  # Transition and ItemReached, in the order they happened


class Route(Enum):
    """What the pilot follows, and the mode it belongs to."""

    MISSION = Mode.AUTO
    GUIDED = Mode.GUIDED
    RTL = Mode.RTL
    LOITER = Mode.LOITER  # station keeping
    HOLD = Mode.HOLD  # station keeping where HOLD began (HOLD_KEEP_POS = 1)


@dataclass
class _MissionRun:
    """The mission run in progress: its legs, the segment of them the guidance follows (up to a
    waypoint with stops), and the stops being kept."""

    legs: Legs
    seg_first: int = 0  # first and last leg (0-based) of the segment being followed
    seg_last: int = 0
    stops: list = field(default_factory=list)  # Stop records left to keep, the first being kept
    stop_end_s: float = math.inf
    stop_at: tuple[float, float] = (0.0, 0.0)
    speed: np.ndarray | None = None  # the legs' speeds, with the delayed changes that have fired
    timers: list = field(default_factory=list)  # (due s, Delayed) of DO items behind a CONDITION_DELAY


_ROUTE_DONE = {Route.MISSION: "mission complete", Route.GUIDED: "guided target reached", Route.RTL: "home reached"}


class VehicleBehaviour:
    def __init__(self, params: Params, missions: MissionStore, origin: Home, h: float = 0.02,
                 manual_timeout_s: float = 0.5, vehicle: Vehicle | None = None, pilot: Pilot | None = None,
                 fence: FenceStore | None = None):
        self.vehicle = vehicle or Vehicle()
        self.missions = missions
        self.origin = origin  # the nav frame's origin: nav x, y are metres north/east of it
        self.h = h
        self.manual_timeout_s = manual_timeout_s
        self.params = params  # the latest accepted set, with a DO_CHANGE_SPEED applied
        self.pilot = pilot or Pilot(params, h=h)
        self.fs_settings = FailsafeSettings.from_params(params)
        self.thrust_health = ThrusterHealth(self.pilot.mixer.max_thrust_n, h)
        self.battery = BatteryMonitor(params)
        self.fence = fence if fence is not None else FenceStore()
        self.fence_breached = False  # as of the last tick with a position
        self._fence_cache: tuple | None = None  # (the Fence, it in the nav frame)
        self.route: Route | None = None
        self.health = Health()  # what the pre-arm and mode checks see, as of the last tick
        self._guided: GuidedTarget | None = None  # a target waiting for its leg to start
        self._loiter_at: tuple[float, float] | None = None  # where the next LOITER keeps station (None: where it is)
        self._route_end: tuple[float, float] = (0.0, 0.0)  # the last point of the route followed (m N, E)
        self._run: _MissionRun | None = None
        self._manual = ManualInput(0.0, 0.0, -math.inf)
        self._controller_ok = True  # the last pilot step's output was finite
        self._motor_test: tuple[MotorTest, float] | None = None  # the test and when it ends (control clock)
        self._vel_lost_since = math.inf  # when the nav samples began to come without velocity (control clock)

    # -- between ticks ------------------------------------------------------------------
    def request(self, req, now: float) -> list[Transition]:
        """Take a request from the GCS side (``now``: the control clock); returns transitions
        it caused at once (a mission replaced while running: HOLD)."""
        if isinstance(req, ParamsChanged):
            self.params = req.params
            self.pilot.set_params(req.params)
            self.fs_settings = FailsafeSettings.from_params(req.params)
            self.battery.set_params(req.params)
            if self.route is Route.HOLD and req.params["HOLD_KEEP_POS"] < 0.5:
                self._end_route()
        elif isinstance(req, MissionReplaced):
            if self.route is Route.MISSION:
                self._end_route()
                return self.vehicle.fall_back(Mode.HOLD, "mission replaced")
        elif isinstance(req, MissionStart) and req.first_index is None:
            pass  # the next AUTO tick starts, or resumes, from the current item
        elif isinstance(req, (MissionStart, CurrentItemSet)):
            # (re)start from that item at the next tick, once armed in AUTO with fresh navigation
            index = req.first_index if isinstance(req, MissionStart) else req.index
            if self.route is Route.MISSION:
                self._end_route()
            self.missions.set_current(index)
        elif isinstance(req, GuidedTarget):
            self._guided = req
            if self.route is Route.GUIDED:
                self._end_route()  # a new target: a new leg at the next tick
        elif isinstance(req, SpeedChange):  # on the latest set: one still pending for the pilot is kept
            self.params = self.params.replace(WP_SPEED=req.speed_ms)
            self.pilot.set_params(self.params)
        elif isinstance(req, ManualInput):
            self._manual = ManualInput(req.surge, req.yaw, now)
        elif isinstance(req, MotorTest):
            live = req.duration_s > 0.0 and not self.vehicle.armed
            self._motor_test = (req, now + req.duration_s) if live else None
        return []

    @property
    def fence_active(self) -> bool:
        """A fence with a zone is stored and FENCE_ENABLE is set."""
        return not self.fence.fence.empty and self.params["FENCE_ENABLE"] >= 0.5

    def _fence_ne(self) -> FenceNE:
        """The stored fence in the nav frame, converted once per fence (not every tick)."""
        fence = self.fence.fence
        if self._fence_cache is None or self._fence_cache[0] is not fence:
            self._fence_cache = (fence, fence.in_frame(self.origin))
        return self._fence_cache[1]

    # -- the tick -----------------------------------------------------------------------
    def tick(self, inp: TickInput) -> TickOutput:
        v, out = self.vehicle, TickOutput()
        if v.armed:
            self._motor_test = None  # arming ends a motor test
        mission, home = self.missions.mission, self.missions.home
        if not self.fence_active:
            self.fence_breached = False
        elif inp.nav is not None and inp.nav_fresh:
            self.fence_breached = not self._fence_ne().contains(float(inp.nav.x_m), float(inp.nav.y_m))
        self.health = Health(inp.nav_fresh, inp.thrusters_ok, mission.has_waypoints, home is not None,
                             not self.fence_breached)
        batt = self.battery.update(inp.now, inp.battery_v, inp.battery_a)
        if inp.nav is None or bool(inp.nav.vel_ok):
            self._vel_lost_since = math.inf
        elif self._vel_lost_since == math.inf:
            self._vel_lost_since = inp.now
        out.events += v.failsafes(FailsafeInputs(inp.nav_fresh, inp.thrusters_ok, inp.thrusters_reason, inp.gcs_age_s,
                                                 inp.overruns_in_a_row, self._controller_ok, home is not None, batt.level,
                                                 self.fence_breached, max(0.0, inp.now - self._vel_lost_since)),
                                  self.fs_settings)
        self._controller_ok = True
        self._follow_mode(inp, out)
        if self.route is not None and v.armed and not v.stop_thrusters and inp.nav_fresh:
            self._follow_route(inp, out)
        elif self._motor_test is not None and not v.armed:
            self._run_motor_test(inp.now, out)
        elif v.armed and not v.stop_thrusters and v.mode is Mode.MANUAL:
            fresh = inp.now - self._manual.time_s <= self.manual_timeout_s
            s, y = (self._manual.surge, self._manual.yaw) if fresh else (0.0, 0.0)
            mixer = self.pilot.mixer
            mix = mixer.mix(s * 2.0 * mixer.max_thrust_n, y * mixer.max_moment_nm)
            out.rpm_port, out.rpm_stbd, out.tau_u_n, out.tau_r_nm = mix.rpm_port, mix.rpm_stbd, mix.tau_u_n, mix.tau_r_nm
        mixer = self.pilot.mixer
        out.thrust_port_n, out.thrust_stbd_n = mixer.thrust_n(out.rpm_port), mixer.thrust_n(out.rpm_stbd)
        if v.armed:
            self.thrust_health.update(out.thrust_port_n, out.thrust_stbd_n)
        return out

    def _run_motor_test(self, now: float, out: TickOutput) -> None:
        """Disarmed, a motor test turns the thrusters at the asked share of full thrust until its
        time is up (or the vehicle is armed: the test ends)."""
        mt, until = self._motor_test
        if now >= until:
            self._motor_test = None
            v = self.vehicle
            out.events.append(Transition("Motor test finished", v.armed, v.mode))
            return
        m = self.pilot.mixer
        out.rpm_port, out.rpm_stbd = m.rpm(mt.port * m.max_thrust_n), m.rpm(mt.stbd * m.max_thrust_n)
        tp, ts = m.thrust_n(out.rpm_port), m.thrust_n(out.rpm_stbd)
        out.tau_u_n, out.tau_r_nm = tp + ts, m.arm_m * (tp - ts)

    def _follow_mode(self, inp: TickInput, out: TickOutput) -> None:
        v = self.vehicle
        if self.route is not None and (not v.armed or self.route.value is not v.mode):
            self._end_route()
        if v.mode is not Mode.GUIDED:
            self._guided = None  # a target is for the GUIDED it was sent in
        if v.mode is not Mode.LOITER:
            self._loiter_at = None
        if self.route is not None or not v.armed or not inp.nav_fresh or inp.nav is None:
            return
        if v.mode is Mode.AUTO:
            self._start_run(inp, out)
        elif v.mode is Mode.LOITER or (v.mode is Mode.HOLD and self.params["HOLD_KEEP_POS"] >= 0.5):
            n, e = self._loiter_at if self._loiter_at is not None and v.mode is Mode.LOITER else (inp.nav.x_m, inp.nav.y_m)
            self.pilot.start_loiter(inp.nav, n, e)
            self.route = Route.LOITER if v.mode is Mode.LOITER else Route.HOLD
        elif v.mode is Mode.RTL:
            home = self.missions.home or self.origin
            n, e = self.origin.to_ne(home.lat_deg, home.lon_deg)
            self._start_leg(inp.nav, Route.RTL, n, e, -1.0)
        elif v.mode is Mode.GUIDED and self._guided is not None:
            g, self._guided = self._guided, None
            self._start_leg(inp.nav, Route.GUIDED, g.north_m, g.east_m, g.speed_ms)

    # -- the mission run: segments of legs between stops ----------------------------------
    def _start_run(self, inp: TickInput, out: TickOutput) -> None:
        resume = self.missions.resume_leg_start
        if self.missions.state is MissionState.COMPLETE:
            self.missions.set_current(0)  # a finished mission starts again (ArduPilot's start_or_resume)
        legs = self.missions.start(self.origin)
        if len(legs) == 0:
            out.events += self.vehicle.fall_back(Mode.HOLD, "no waypoint to follow")
            return
        self._run = run = _MissionRun(legs, speed=np.array(legs.speed, float))
        self._schedule(-1, inp.now)
        self.route = Route.MISSION
        self._route_end = (float(legs.north[-1]), float(legs.east[-1]))
        self._change_home(legs.first_homes, inp.nav, out)
        start = resume if resume is not None else (float(inp.nav.x_m), float(inp.nav.y_m))
        if legs.first_stops:
            run.seg_last = -1
            self._keep_stops(list(legs.first_stops), start, inp)
        else:
            self._start_segment(0, start, inp.nav)

    def _start_segment(self, first: int, start: tuple[float, float], nav: NavState) -> None:
        """Follow legs ``first`` .. the next waypoint with stops (or the last), the first leg from ``start``."""
        run = self._run
        legs = run.legs
        last = next((j for j in range(first, len(legs)) if legs.stops[j]), len(legs) - 1)
        run.seg_first, run.seg_last, run.stops = first, last, []
        sl = slice(first, last + 1)
        self.pilot.start_legs(nav, start[0], start[1], legs.north[sl], legs.east[sl], legs.radius[sl], run.speed[sl])

    def _keep_stops(self, stops: list, at: tuple[float, float], inp: TickInput) -> None:
        run = self._run
        run.stops, run.stop_at = stops, at
        self.missions.hold_at(stops[0].item)
        run.stop_end_s = inp.now + stops[0].seconds
        self.pilot.start_loiter(inp.nav, *at)

    def _next_item(self) -> int | None:
        """The item after the stops being kept: the next stop's, or the next waypoint's."""
        run = self._run
        if len(run.stops) > 1:
            return run.stops[1].item
        nxt = run.seg_last + 1
        return run.legs.item_seq[nxt] if nxt < len(run.legs) else None

    def _change_home(self, changes: tuple[HomeChange, ...], nav: NavState, out: TickOutput) -> None:
        for c in changes:
            lat, lon = c.lat_lon if c.lat_lon is not None else self.origin.to_latlon(float(nav.x_m), float(nav.y_m))
            alt = self.missions.home.alt_m if self.missions.home is not None else 0.0
            self.missions.home = Home(lat, lon, alt)
            v = self.vehicle
            out.events.append(Transition(f"Home set to {lat:.7f}, {lon:.7f} (mission item {c.item})", v.armed, v.mode))

    def _schedule(self, after: int, now: float) -> None:
        """Waypoint ``after`` was reached (-1: the run began): start the delays of the DO items behind it."""
        run = self._run
        run.timers += [(now + d.delay_s, d) for d in run.legs.delayed if d.after == after]

    def _fire_timers(self, inp: TickInput, out: TickOutput) -> None:
        run = self._run
        due = [d for t, d in run.timers if t <= inp.now]
        if not due:
            return
        run.timers = [(t, d) for t, d in run.timers if t > inp.now]
        for d in due:
            if d.home is not None:
                self._change_home((d.home,), inp.nav, out)
            if d.speed_ms is not None:
                first = d.after + 1
                planned = run.legs.speed
                end = first
                while end < len(planned) and np.array_equal(planned[end], planned[first], equal_nan=True):
                    end += 1  # up to the next DO_CHANGE_SPEED that was not delayed
                run.speed[first:end] = d.speed_ms
                self.pilot.guidance.set_speeds(run.speed[run.seg_first:run.seg_last + 1])

    def _mission_step(self, inp: TickInput, out: TickOutput, k_before: int, g) -> bool:
        """The mission run's part of a tick after the pilot stepped; True when the run ended."""
        run = self._run
        self._fire_timers(inp, out)
        if run.stops:
            if inp.now < run.stop_end_s:
                return False
            stop: Stop = run.stops[0]
            nxt = self._next_item()
            waypoint_item = run.legs.item_seq[run.seg_last] if run.seg_last >= 0 else None
            if stop.item != waypoint_item:  # a NAV_DELAY is passed when it ends (a waypoint when it is reached)
                out.events.append(ItemReached(stop.item, nxt))
            if nxt is not None:
                self.missions.hold_at(nxt)
            if len(run.stops) > 1:
                self._keep_stops(run.stops[1:], run.stop_at, inp)
                return False
            if run.seg_last + 1 < len(run.legs):
                self._start_segment(run.seg_last + 1, run.stop_at, inp.nav)
                return False
            return True
        last_leg = run.seg_last == len(run.legs) - 1 and not run.legs.stops[run.seg_last]
        if g.switched:
            item, nxt = self.missions.advance(run.seg_first + k_before)
            out.events.append(ItemReached(item, None if g.complete and last_leg else nxt))
            self._change_home(run.legs.homes[run.seg_first + k_before - 1], inp.nav, out)
            self._schedule(run.seg_first + k_before - 1, inp.now)
        if not g.complete:
            return False
        j = run.seg_last
        at = (float(run.legs.north[j]), float(run.legs.east[j]))
        if run.legs.stops[j]:
            self._keep_stops(list(run.legs.stops[j]), at, inp)
            return False
        return True

    def _start_leg(self, nav: NavState, route: Route, north: float, east: float, speed: float) -> None:
        self.pilot.start_mission(nav, [north], [east], None, [speed if speed > 0 else math.nan])
        self.route = route
        self._route_end = (north, east)

    def _end_route(self, complete: bool = False) -> None:
        """The route is over: ``complete`` (it reached its end), else left or replaced; a
        mission left mid-run (another mode, disarmed) is paused, to resume its leg."""
        if self.route is Route.MISSION:
            if complete or not self.missions.running:
                self.missions.finish(complete)
            else:
                self.missions.pause(self.pilot.guidance.leg_start())
        self._run = None
        self.route = None

    def _follow_route(self, inp: TickInput, out: TickOutput) -> None:
        k_before = self.pilot.guidance.k
        p = self.pilot.step(inp.nav, inp.now)
        out.pilot = p
        g = p.guidance
        self._controller_ok = math.isfinite(p.tau_r_cmd) and math.isfinite(p.tau_u_cmd)
        done_now = self._mission_step(inp, out, k_before, g) if self.route is Route.MISSION else g.complete
        if done_now and self.route is Route.MISSION:  # MIS_DONE_BEHAVE, as ArduPilot Rover
            self._end_route(complete=True)
            self._loiter_at = self._route_end
            after = Mode.LOITER if self.params.choice("MIS_DONE_BEHAVE") == "loiter" else Mode.HOLD
            out.events += self.vehicle.fall_back(after, _ROUTE_DONE[Route.MISSION])
        elif done_now:  # RTL, GUIDED: stay in the mode and keep station there, as Rover's boats do
            self.pilot.start_loiter(inp.nav, *self._route_end)
            v = self.vehicle
            out.events.append(Transition(f"{v.mode.name}: {_ROUTE_DONE[self.route]}, keeping station there", v.armed, v.mode))
        elif p.active:
            out.rpm_port, out.rpm_stbd = p.command.rpm_port, p.command.rpm_stbd
            out.tau_u_n, out.tau_r_nm = p.mix.tau_u_n, p.mix.tau_r_nm
