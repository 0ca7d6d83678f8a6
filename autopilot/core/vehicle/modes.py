"""The vehicle's modes, one class each: what a mode requires, what it flies, how it begins and ends. Pure.

Modes carry ArduPilot Rover's custom_mode numbers and meanings (docs/mavlink.md says why: the
ground stations read a MAV_TYPE_SURFACE_BOAT's modes from Rover's table, and these are the
modes of an underactuated vehicle steering in the horizontal plane). As in Rover's mode
classes, each mode is an object of the vehicle (core.vehicle.behaviour.VehicleBehaviour, ``b`` here):

- :meth:`VehicleMode.enter` / :meth:`VehicleMode.exit` run at once when the mode changes
  (core.vehicle.vehicle_state.VehicleState.set_mode and fall_back call the behaviour, which calls them); exit
  ends the mode's route, so a mission left mid-leg is paused there;
- :meth:`VehicleMode.update` runs every armed control tick: it starts the mode's route once it
  can (navigation fresh) and follows it; a route also ends on disarming.

:data:`MODES` is the registry the protocol (mode numbers, HEARTBEAT flags), the telemetry and
the documentation (:func:`mode_table`) read.
"""

from __future__ import annotations

import math
from collections import deque
from enum import Enum, IntEnum

from autopilot.core.guidance.sysid import Manoeuvre, SysidSettings
from autopilot.core.vehicle.events import Cause, Event, Kind
from autopilot.core.vehicle.thruster_health import ThrusterHealth


class Mode(IntEnum):
    """A mode's number: ArduPilot Rover's custom_mode."""

    MANUAL = 0
    ALT_HOLD = 2  # not Rover's (Rover has no 2): ArduSub's ALT_HOLD number
    HOLD = 4
    LOITER = 5
    AUTO = 10
    RTL = 11
    SURFACE = 14  # not Rover's (Rover has no 14; ArduSub's SURFACE is 9, Rover's CIRCLE)
    GUIDED = 15
    SYSID = 25  # not Rover's: ArduPilot Copter's System ID mode number (Rover has none)


class Route(Enum):
    """What the pilot follows, and the mode it belongs to."""

    MISSION = Mode.AUTO
    GUIDED = Mode.GUIDED
    RTL = Mode.RTL
    LOITER = Mode.LOITER  # station keeping
    HOLD = Mode.HOLD  # station keeping where HOLD began (HOLD_KEEP_POS = 1)


class VehicleMode:
    """One mode of the vehicle ``b`` (a VehicleBehaviour: its pilot, mission runner and vehicle)."""

    number: Mode
    summary: str = ""  # one line for the documentation
    requires_position = False  # navigation fresh to enter it: it steers by position
    requires_mission = False  # a mission with a waypoint
    requires_home = False
    manual_input = False  # HEARTBEAT base_mode: MANUAL_INPUT_ENABLED
    auto = False  # ... AUTO_ENABLED
    guided = False  # ... GUIDED_ENABLED
    takes_target = False  # go-to points (SET_POSITION_TARGET, guided MISSION_ITEM, DO_REPOSITION) are for it
    route: Route | None = None  # what it follows once started
    holds_depth = True  # the depth loop runs (core.vehicle.depth_keeping); False: the vertical thruster is off
    requires_depth = False  # a measured depth to enter it

    def __init__(self, b):
        self.b = b
        self.running = False  # its route is started

    @property
    def name(self) -> str:
        return self.number.name

    @classmethod
    def refusal(cls, health) -> str | None:
        """Why the mode cannot be entered now (core.vehicle.vehicle_state.Health), or None."""
        if cls.requires_mission and not health.mission_ready:
            return "no mission with a waypoint"
        if cls.requires_home and not health.home_set:
            return "no home position"
        if cls.requires_position and not health.nav_fresh:
            return "navigation not fresh"
        if cls.requires_depth and not health.depth_ok:
            return "depth sensor not connected or stale"
        return None

    @classmethod
    def failsafes(cls) -> list:
        """The failsafes whose action can take effect in this mode (from core.vehicle.failsafes' table)."""
        from autopilot.core.vehicle.failsafes import acting_in  # the table names the modes; the modes do not import it

        return acting_in(cls.number)

    @classmethod
    def pre_arm_failure(cls, health) -> str | None:
        """What arming in this mode needs beyond the vehicle's own checks (its mission, its home)."""
        if cls.requires_mission and not health.mission_ready:
            return f"no mission with a waypoint for {cls.number.name}"
        if cls.requires_home and not health.home_set:
            return f"no home position for {cls.number.name}"
        if cls.requires_depth and not health.depth_ok:
            return f"depth sensor not connected or stale, {cls.number.name} needs it"
        return None

    def enter(self, cause: Cause | None = None) -> None:
        """The mode begins, for ``cause`` (None: a command); the route starts at the first armed
        tick with fresh navigation."""

    def exit(self) -> None:
        """The mode ends: so does its route."""
        self.end()

    def update(self, inp, out) -> None:
        """One armed control tick (core.vehicle.tick.TickInput in, TickOutput filled)."""
        b = self.b
        if not self.running and inp.nav_fresh and inp.nav is not None:
            self.start(inp, out)
            if b.current is not self:
                return  # it could not start and fell back: the new mode begins next tick
        if self.running and not b.failsafes.stop_thrusters and inp.nav_fresh:
            self.follow(inp, out)

    def start(self, inp, out) -> None:
        """Start the route (only modes with one)."""

    def follow(self, inp, out) -> None:
        p = self.b.step_pilot(inp, out)
        if p.guidance.complete:
            self.arrived(inp, out)
        elif p.active:
            out.command(p)

    def arrived(self, inp, out) -> None:
        """The route's end was reached this tick."""

    def depth_target(self) -> float | None:
        """The depth (m, down; 0: the surface) to hold this tick; None: the vertical thruster off.
        By default the depth where the mode began (core.vehicle.depth_keeping.DepthKeeping.held)."""
        return self.b.depth.held if self.holds_depth else None

    def depth_force_n(self) -> float:
        """A vertical force (N, down) added open loop to the depth loop's (the SYSID heave segment's)."""
        return 0.0

    def end(self, complete: bool = False) -> None:
        """End the route (``complete``: it reached its end)."""
        self.running = False

    def disarmed(self) -> None:
        self.end()

    def params_changed(self, params) -> None:
        """A new parameter set was accepted while this mode is on (default: nothing to do)."""


class ManualMode(VehicleMode):
    number = Mode.MANUAL
    summary = (
        "surge and yaw from the sticks (MANUAL_CONTROL, RC_CHANNELS_OVERRIDE), mixed straight to thrust: "
        "full stick is both thrusters' full surge force / the pair's full moment"
    )
    manual_input = True
    holds_depth = False

    def __init__(self, b):
        super().__init__(b)
        self.surge = self.yaw = 0.0
        self.time_s = -math.inf  # when the sticks came (control clock)

    def sticks(self, surge: float, yaw: float, now: float) -> None:
        self.surge, self.yaw, self.time_s = surge, yaw, now

    def update(self, inp, out) -> None:
        b = self.b
        if b.failsafes.stop_thrusters:
            return
        fresh = inp.now - self.time_s <= b.manual_timeout_s  # older sticks count as centred
        s, y = (self.surge, self.yaw) if fresh else (0.0, 0.0)
        mixer = b.pilot.mixer
        mix = mixer.mix(s * 2.0 * mixer.max_thrust_n, y * mixer.max_moment_nm)
        out.rpm_port, out.rpm_stbd, out.tau_u_n, out.tau_r_nm = mix.rpm_port, mix.rpm_stbd, mix.tau_u_n, mix.tau_r_nm


class AltHoldMode(ManualMode):
    number = Mode.ALT_HOLD
    summary = "the sticks as MANUAL, and the depth where the mode began held by the depth loop (ArduSub's ALT_HOLD)"
    holds_depth = requires_depth = True


class SurfaceMode(VehicleMode):
    number = Mode.SURFACE
    summary = (
        "climb to the surface at DEPTH_SPD_UP, the horizontal thrusters off (ArduSub's SURFACE); without a "
        "depth (the sensor stale), the vertical thruster pushes up open loop; it stays at the surface"
    )

    def update(self, inp, out) -> None:
        """No horizontal route: only the vertical thruster works (core.vehicle.behaviour)."""

    def depth_target(self) -> float | None:
        return 0.0


class StationMode(VehicleMode):
    """Keep station (core.guidance.station_keeping) at a point: where the mode began, unless told otherwise."""

    def start(self, inp, out) -> None:
        n, e = self.point(inp)
        self.b.pilot.start_loiter(inp.nav, n, e)
        self.running = True

    def point(self, inp) -> tuple[float, float]:
        return float(inp.nav.x_m), float(inp.nav.y_m)


class HoldMode(StationMode):
    number = Mode.HOLD
    summary = (
        "stop where it is: with HOLD_KEEP_POS = 1 (default) keep station where HOLD began (as LOITER); "
        "0: thrusters stopped, the vehicle drifts (Rover's Hold)"
    )
    route = Route.HOLD

    def update(self, inp, out) -> None:
        if self.b.params["HOLD_KEEP_POS"] >= 0.5:
            super().update(inp, out)

    def params_changed(self, params) -> None:
        if params["HOLD_KEEP_POS"] < 0.5:
            self.end()


class LoiterMode(StationMode):
    number = Mode.LOITER
    summary = (
        "keep station at a point (where it began, or a finished mission's last waypoint): "
        "approach it when pushed outside LOIT_RADIUS"
    )
    requires_position = True
    auto = guided = True
    route = Route.LOITER

    def __init__(self, b):
        super().__init__(b)
        self.at: tuple[float, float] | None = None  # where to keep station (None: where the mode began)

    def enter(self, cause: Cause | None = None) -> None:
        # after a mission (MIS_DONE_BEHAVE = loiter, as Rover): at its last waypoint, not where it stopped
        self.at = self.b.runner.end_point if cause is Cause.MISSION_COMPLETE else None

    def point(self, inp) -> tuple[float, float]:
        return self.at if self.at is not None else super().point(inp)

    def exit(self) -> None:
        super().exit()
        self.at = None


class LegMode(VehicleMode):
    """One leg to a point, then keep station there (RTL, GUIDED: as Rover's boats do)."""

    done_cause: Cause

    def __init__(self, b):
        super().__init__(b)
        self.end_point = (0.0, 0.0)  # m N, E

    def start_leg(self, inp, north: float, east: float, speed: float) -> None:
        self.b.pilot.start_mission(inp.nav, [north], [east], None, [speed if speed > 0 else math.nan])
        self.end_point = (north, east)
        self.running = True

    def arrived(self, inp, out) -> None:
        b = self.b
        b.pilot.start_loiter(inp.nav, *self.end_point)
        v = b.vehicle
        out.events.append(Event(Kind.ARRIVED, v.armed, v.mode, self.done_cause))


class RtlMode(LegMode):
    number = Mode.RTL
    summary = "a leg straight to home, then keep station there (still RTL, as Rover's boats)"
    requires_position = requires_home = True
    auto = guided = True
    route = Route.RTL
    done_cause = Cause.HOME_REACHED

    def start(self, inp, out) -> None:
        b = self.b
        home = b.missions.home or b.origin
        n, e = b.origin.to_ne(home.lat_deg, home.lon_deg)
        self.start_leg(inp, n, e, -1.0)

    def depth_target(self) -> float | None:
        return 0.0  # home on the surface: seen, and with GPS


class GuidedMode(LegMode):
    number = Mode.GUIDED
    summary = "go to a DO_REPOSITION / SET_POSITION_TARGET / guided MISSION_ITEM point, then keep station there"
    requires_position = True
    guided = takes_target = True
    route = Route.GUIDED
    done_cause = Cause.GUIDED_TARGET_REACHED

    def __init__(self, b):
        super().__init__(b)
        self.target = None  # a GuidedTarget waiting for its leg
        self.depth_m: float | None = None  # the target's depth (None: the depth where GUIDED began)

    def go_to(self, target) -> None:
        """A new target: its leg starts at the next tick."""
        self.target = target
        self.end()

    def start(self, inp, out) -> None:
        if self.target is not None:
            g, self.target = self.target, None
            if g.depth_m is not None:
                self.depth_m = g.depth_m
            self.start_leg(inp, g.north_m, g.east_m, g.speed_ms)

    def depth_target(self) -> float | None:
        return self.depth_m if self.depth_m is not None else super().depth_target()

    def exit(self) -> None:
        super().exit()
        self.target = None  # a target is for the GUIDED it was sent in
        self.depth_m = None


class AutoMode(VehicleMode):
    number = Mode.AUTO
    summary = (
        "follow the mission (core.vehicle.mission_run); then HOLD or LOITER (MIS_DONE_BEHAVE); left mid-leg, "
        "the mission is paused and resumes that leg"
    )
    requires_position = requires_mission = True
    auto = guided = True
    route = Route.MISSION

    @classmethod
    def pre_arm_failure(cls, health) -> str | None:
        why = super().pre_arm_failure(health)
        if why is None and health.mission_depth and not health.depth_ok:
            return "depth sensor not connected or stale, the mission has depths"
        return why

    def start(self, inp, out) -> None:
        b = self.b
        if b.runner.start(inp, out):
            self.running = True
        else:
            out.events += b.vehicle.fall_back(Mode.HOLD, Cause.NO_WAYPOINT)

    def follow(self, inp, out) -> None:
        b = self.b
        k_before = b.pilot.guidance.k
        p = b.step_pilot(inp, out)
        if not b.runner.update(inp, out, k_before, p.guidance):
            if p.active:
                out.command(p)
            return
        self.end(complete=True)  # MIS_DONE_BEHAVE, as ArduPilot Rover (and ArduSub's SURFACE)
        done = {"loiter": Mode.LOITER, "surface": Mode.SURFACE}.get(b.params.choice("MIS_DONE_BEHAVE"), Mode.HOLD)
        out.events += b.vehicle.fall_back(done, Cause.MISSION_COMPLETE)

    def depth_target(self) -> float | None:
        """The depth of the leg being flown (core.vehicle.mission_run), or the one held where AUTO began."""
        d = self.b.runner.depth_target() if self.running else None
        return d if d is not None else super().depth_target()

    def end(self, complete: bool = False) -> None:
        if self.running:
            self.b.runner.end(complete)
        self.running = False


class SysidRun:
    """The identification manoeuvre as a pilot flies it, on the vehicle (SysidMode) and in process
    (sitl.bringup.sysid_flight): begun at a nav sample, each tick's excitation given the surge
    force the thrusters were given the tick before (the observers' input)."""

    WINDOW_S = 30.0  # SID_REV_MAX's window

    def __init__(self, pilot, params, nav, now: float, heave: bool = False):
        """``heave``: a depth is measured, so the heave segments are flown too. The pilot's
        controllers take b0 x SID_B0_SCALE for the manoeuvre (``finish`` gives it ``params`` back)."""
        self.manoeuvre = Manoeuvre(SysidSettings.from_params(params), now, float(nav.psi_rad), heave)
        self.origin = (float(nav.x_m), float(nav.y_m))  # where it began (m N, E)
        self._tau_u = 0.0  # the surge force given on the tick before (N)
        self.pilot, self.params = pilot, params
        k = params["SID_B0_SCALE"]
        pilot.set_params(params.replace(ADH_B0=k * params["ADH_B0"], ADS_B0=k * params["ADS_B0"]))
        pilot.start_excite(nav)
        self.health = ThrusterHealth(params["THR_MAX_N"], pilot.h)
        self._reversals: deque[tuple[float, int]] = deque()  # (t, the more reversing thruster's count)
        self.max_per_min = params["SID_REV_MAX"]

    def excitation(self, now: float, psi_rad: float):
        """This tick's excitation (core.guidance.sysid.Excitation)."""
        return self.manoeuvre.step(now, psi_rad, self._tau_u)

    def outside(self, nav) -> bool:
        """Farther than SID_RADIUS from where it began: the manoeuvre ends (on the vehicle and in process)."""
        x0, y0 = self.origin
        return math.hypot(float(nav.x_m) - x0, float(nav.y_m) - y0) > self.manoeuvre.s.radius_m

    def flown(self, out, now: float) -> None:
        """The pilot's step (core.pilot.PilotOutput) that flew it, at ``now``."""
        self._tau_u = float(out.mix.tau_u_n)
        self.health.update(out.mix.thrust_port_n, out.mix.thrust_stbd_n)
        self._reversals.append((now, int(max(self.health.reversals))))
        while self._reversals[0][0] < now - self.WINDOW_S:
            self._reversals.popleft()

    def reversals_per_min(self) -> float:
        """Hard reversals a minute of the more reversing thruster over the last WINDOW_S."""
        (t0, n0), (t1, n1) = self._reversals[0], self._reversals[-1]
        return (n1 - n0) * 60.0 / self.WINDOW_S if t1 - t0 >= self.WINDOW_S - 1.0 else 0.0

    def stop_cause(self, nav) -> Cause | None:
        """Why the manoeuvre must end now (None: it goes on): beyond SID_RADIUS, or the thrusters
        reversing more than SID_REV_MAX a minute. The same on the vehicle and in process."""
        if self.outside(nav):
            return Cause.SYSID_RADIUS
        if self.max_per_min > 0 and self._reversals and self.reversals_per_min() > self.max_per_min:
            return Cause.SYSID_THRUSTERS
        return None

    def finish(self) -> None:
        """The pilot gets its own parameters back."""
        self.pilot.set_params(self.params)


class SysidMode(VehicleMode):
    number = Mode.SYSID
    summary = (
        "fly the identification manoeuvre where the vehicle is (core.guidance.sysid: surge steps, yaw PRBS at two "
        "speeds, a 10/10 zigzag, a spin; 6 min; its holds at b0 x SID_B0_SCALE) for uuv-identify, then HOLD; any "
        "failsafe in force, leaving SID_RADIUS, or a thruster reversing beyond SID_REV_MAX ends it in HOLD"
    )
    requires_position = True
    auto = True

    @classmethod
    def failsafes(cls) -> list:
        from autopilot.core.vehicle.failsafes import Failsafe

        return list(Failsafe)  # it ends itself in HOLD on any of them (follow), whatever the table's action

    def __init__(self, b):
        super().__init__(b)
        self.run: SysidRun | None = None
        self.excitation = None  # this tick's (core.guidance.sysid.Excitation)

    def start(self, inp, out) -> None:
        heave = self.b.depth.fresh(inp.depth, inp.now)
        self.run = SysidRun(self.b.pilot, self.b.params, inp.nav, inp.now, heave)
        self.running = True

    def depth_target(self) -> float | None:
        ex = self.excitation
        return ex.depth_d if ex is not None and ex.depth_d is not None else super().depth_target()

    def depth_force_n(self) -> float:
        ex = self.excitation
        return ex.tau_z if ex is not None and ex.depth_d is not None else 0.0

    def end(self, complete: bool = False) -> None:
        self.excitation = None
        if self.run is not None:
            self.run.finish()
            self.run = None
        super().end(complete)

    def follow(self, inp, out) -> None:
        b, run = self.b, self.run
        if b.failsafes.active:  # even one that only reports: an excitation is no time to fly on regardless
            out.events += b.vehicle.fall_back(Mode.HOLD, failsafe=min(b.failsafes.active, key=lambda f: f.value))
            return
        nav = inp.nav
        cause = run.stop_cause(nav)
        if cause is not None:
            out.events += b.vehicle.fall_back(Mode.HOLD, cause)
            return
        ex = self.excitation = run.excitation(inp.now, float(nav.psi_rad))
        if ex.done:
            self.end(complete=True)
            out.events += b.vehicle.fall_back(Mode.HOLD, Cause.SYSID_COMPLETE)
            return
        p = b.step_pilot(inp, out, ex)
        run.flown(p, inp.now)
        if p.active:
            out.command(p)


MODES: dict[Mode, type[VehicleMode]] = {
    cls.number: cls
    for cls in (ManualMode, AltHoldMode, HoldMode, LoiterMode, AutoMode, RtlMode, GuidedMode, SurfaceMode, SysidMode)
}


def _the_one(flag: str) -> Mode:
    """The one mode whose class sets ``flag`` (a registry with none or two is a programming error)."""
    found = [m for m, cls in MODES.items() if getattr(cls, flag)]
    if len(found) != 1:
        raise RuntimeError(f"exactly one mode may set {flag}, found {[m.name for m in found]}")
    return found[0]


STICK_MODES = frozenset(m for m, cls in MODES.items() if cls.manual_input)  # the modes the sticks fly
TARGET_MODE = _the_one("takes_target")  # the mode a go-to point is for (DO_REPOSITION enters it)


def mode_table() -> str:
    """The modes section of docs/vehicle.md, made from :data:`MODES` and the failsafe table."""
    lines = ["| mode | number | what it does | needs | failsafes that change it |", "|---|---|---|---|---|"]
    for number, cls in sorted(MODES.items()):
        needs = [
            w
            for w, on in (
                ("position", cls.requires_position),
                ("mission", cls.requires_mission),
                ("home", cls.requires_home),
                ("depth", cls.requires_depth),
            )
            if on
        ]
        lines.append(
            f"| {number.name} | {int(number)} | {cls.summary} | {', '.join(needs) or '-'} | "
            f"{', '.join(f.value for f in cls.failsafes()) or '-'} |"
        )
    return "\n".join(lines) + "\n"
