"""The vehicle between its inputs and outputs: it routes each tick to the failsafes and the mode. Pure.

Every control tick the runtime hands :class:`VehicleBehaviour` the time, the latest navigation
sample, the thrusters' health, the age of the last GCS heartbeat and the loop's overrun count
(core.vehicle.tick.TickInput), and sends on what it returns (TickOutput): an RPM for each thruster
(zeros when disarmed or stopped), and in order the events (core.vehicle.events: STATUSTEXT, the log)
and the mission items reached. Between ticks the GCS side hands it requests (core.vehicle.requests, via
:meth:`VehicleBehaviour.request`, dispatched from a table by type).

One tick, in this order:
  1. the failsafe table, once (core.vehicle.failsafes): its mode changes run the modes' exit and enter
     at once, as a GCS's mode change does (core.vehicle.vehicle_state tells :meth:`mode_changed`);
  2. armed: the mode's update (core.vehicle.modes): it starts its route once navigation is fresh (the
     mission run, core.vehicle.mission_run, for AUTO) and follows it with the pilot; disarmed: a motor
     test, if one was asked for;
  3. the thrust of the commanded RPM, counted by the thruster health while armed.
"""

from __future__ import annotations

import math

from autopilot.config import Params
from autopilot.core.geometry.geo import Home
from autopilot.core.mission.geofence import FenceNE, FenceStore
from autopilot.core.mission.store import MissionStore
from autopilot.core.pilot import Pilot, PilotOutput
from autopilot.core.vehicle.arming import PreArmReport, parameter_problems
from autopilot.core.vehicle.battery import BatteryMonitor
from autopilot.core.vehicle.depth_keeping import DepthKeeping
from autopilot.core.vehicle.events import Cause, Event, Kind
from autopilot.core.vehicle.failsafes import FailsafeInputs, Failsafes, FailsafeSettings
from autopilot.core.vehicle.mission_run import MissionRunner
from autopilot.core.vehicle.modes import MODES, Mode, Route, VehicleMode
from autopilot.core.vehicle.record import TickRecord, tick_record
from autopilot.core.vehicle.requests import (
    CurrentItemSet,
    GuidedTarget,
    ManualInput,
    MissionReplaced,
    MissionStart,
    MotorTest,
    ParamsChanged,
    SpeedChange,
)
from autopilot.core.vehicle.thruster_health import ThrusterHealth
from autopilot.core.vehicle.tick import TickInput, TickOutput
from autopilot.core.vehicle.vehicle_state import Health, VehicleState


class VehicleBehaviour:
    def __init__(
        self,
        params: Params,
        missions: MissionStore,
        origin: Home,
        h: float = 0.02,
        manual_timeout_s: float = 0.5,
        vehicle: VehicleState | None = None,
        pilot: Pilot | None = None,
        fence: FenceStore | None = None,
    ):
        self.vehicle = vehicle or VehicleState()
        self.vehicle.listener = self
        self.missions = missions
        self.origin = origin  # the nav frame's origin: nav x, y are metres north/east of it
        self.h = h
        self.manual_timeout_s = manual_timeout_s  # sticks older than this count as centred (s)
        self.params = params  # the latest accepted set, with a DO_CHANGE_SPEED applied
        self.pilot = pilot or Pilot(params, h=h)
        self.failsafes = Failsafes()
        self.fs_settings = FailsafeSettings.from_params(params)
        self.thrust_health = ThrusterHealth(self.pilot.mixer.max_thrust_n, h)
        self.battery = BatteryMonitor(params)
        self.depth = DepthKeeping(params, h)
        self.fence = fence if fence is not None else FenceStore()
        self.fence_breached = False  # as of the last tick with a position
        self._fence_cache: tuple | None = None  # (the Fence, it in the nav frame)
        self.runner = MissionRunner(missions, origin, self.pilot, self.vehicle)
        self.modes: dict[Mode, VehicleMode] = {m: cls(self) for m, cls in MODES.items()}
        self.health = Health()  # what the pre-arm and mode checks see, as of the last tick
        self.prearm_report = PreArmReport()  # when to tell the failing pre-arm checks again
        self.prearm_failures: list = []  # the pre-arm checks failing as of the last tick (core.vehicle.arming.Failure)
        self._controller_ok = True  # the last pilot step's output was finite
        self._motor_test: tuple[MotorTest, float] | None = None  # the test and when it ends (control clock)

    @property
    def current(self) -> VehicleMode:
        """The mode the vehicle is in."""
        return self.modes[self.vehicle.mode]

    @property
    def route(self) -> Route | None:
        """What the pilot follows (None: no route started)."""
        m = self.current
        return m.route if m.running else None

    # -- the vehicle's changes (core.vehicle.vehicle_state.VehicleListener) -----------------------------
    def mode_changed(self, old: Mode, new: Mode, cause: Cause | None = None) -> None:
        self.modes[old].exit()
        self.depth.mode_began()
        self.modes[new].enter(cause)

    def disarmed(self) -> None:
        self.current.disarmed()
        self.depth.mode_began()

    # -- between ticks ------------------------------------------------------------------
    def request(self, req, now: float) -> list[Event]:
        """Take a request from the GCS side (``now``: the control clock); returns the events
        it caused at once (a mission replaced while running: HOLD)."""
        handler = self._HANDLERS.get(type(req))
        return (handler(self, req, now) or []) if handler is not None else []

    def _params_changed(self, req: ParamsChanged, now: float):
        self.params = req.params
        self.pilot.set_params(req.params)
        self.fs_settings = FailsafeSettings.from_params(req.params)
        self.battery.set_params(req.params)
        self.depth.set_params(req.params)
        self.current.params_changed(req.params)

    def _mission_replaced(self, req: MissionReplaced, now: float):
        if self.route is Route.MISSION:
            self.current.end()
            return self.vehicle.fall_back(Mode.HOLD, Cause.MISSION_REPLACED)

    def _mission_start(self, req: MissionStart, now: float):
        if req.first_index is not None:  # None: the next AUTO tick starts, or resumes, from the current item
            self._restart_at(req.first_index)

    def _current_item_set(self, req: CurrentItemSet, now: float):
        self._restart_at(req.index)

    def _restart_at(self, index: int) -> None:
        """(Re)start from item ``index`` at the next tick, once armed in AUTO with fresh navigation."""
        if self.route is Route.MISSION:
            self.current.end()
        self.missions.set_current(index)

    def _guided_target(self, req: GuidedTarget, now: float):
        if self.current.takes_target:  # a target is for the GUIDED it was sent in
            self.current.go_to(req)

    def _speed_change(self, req: SpeedChange, now: float):  # on the latest set, as every other change
        self.params = self.params.replace(WP_SPEED=req.speed_ms)
        self.pilot.set_params(self.params)

    def _manual_input(self, req: ManualInput, now: float):
        if self.current.manual_input:  # the endpoint passes sticks only in a mode that takes them
            self.current.sticks(req.surge, req.yaw, now)

    def _motor_test_asked(self, req: MotorTest, now: float):
        live = req.duration_s > 0.0 and not self.vehicle.armed
        self._motor_test = (req, now + req.duration_s) if live else None

    _HANDLERS = {
        ParamsChanged: _params_changed,
        MissionReplaced: _mission_replaced,
        MissionStart: _mission_start,
        CurrentItemSet: _current_item_set,
        GuidedTarget: _guided_target,
        SpeedChange: _speed_change,
        ManualInput: _manual_input,
        MotorTest: _motor_test_asked,
    }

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
        depth = self.depth
        depth_fresh = depth.observe(inp.depth, inp.now)
        batt = self.battery.update(inp.now, inp.battery_v, inp.battery_a)
        p = self.params
        self.health = Health(
            inp.nav_fresh,
            inp.thrusters_ok,
            mission.has_waypoints,
            home is not None,
            not self.fence_breached,
            not self.fs_settings.position_uncertain(inp.position_sigma_m),
            depth_fresh,
            mission.asks_depth,
            inp.thrusters_reason,
            int(p["ARMING_CHECK"]),
            self.battery.arming_failure(p["BATT_ARM_VOLT"], p["BATT_ARM_MAH"]) if inp.battery_monitored else None,
            inp.log_failure,
            parameter_problems(p),
            inp.devices,
        )
        self.prearm_failures = v.pre_arm_failures(self.health)
        if self.prearm_report.due(inp.now, bool(self.prearm_failures), v.armed):
            out.events += [Event(Kind.PRE_ARM, v.armed, v.mode, detail=f.reason) for f in self.prearm_failures]
        below = depth.below_surface
        self.pilot.observe_bottom_lock(inp.now, True if inp.nav is None else bool(inp.nav.vel_ok))
        lock = self.pilot.bottom_lock
        out.events += self.failsafes.evaluate(
            v,
            FailsafeInputs(
                inp.nav_fresh,
                inp.thrusters_ok,
                inp.thrusters_reason,
                inp.gcs_age_s,
                inp.overruns_in_a_row,
                self._controller_ok,
                home is not None,
                batt.level,
                self.fence_breached,
                lock.lost_s(inp.now),
                inp.position_sigma_m,
                inp.depth is not None and below and self.current.holds_depth and not depth_fresh,
                depth.last_depth,
                depth.error_s(inp.now),
                inp.altitude_m if below else math.nan,
            ),
            self.fs_settings,
        )
        self._controller_ok = True
        if v.armed:
            self.current.update(inp, out)
            self._keep_depth(inp, out)
        elif self._motor_test is not None:
            self._run_motor_test(inp.now, out)
        mixer = self.pilot.mixer
        out.thrust_port_n, out.thrust_stbd_n = mixer.thrust_n(out.rpm_port), mixer.thrust_n(out.rpm_stbd)
        if v.armed:
            self.thrust_health.update(out.thrust_port_n, out.thrust_stbd_n)
        return out

    def _keep_depth(self, inp: TickInput, out: TickOutput) -> None:
        """The vertical plane, apart from the horizontal one: the depth the mode asks, held."""
        d = self.depth  # (the tick's depth observed before the failsafes)
        mode = self.current
        cmd = d.step(mode.depth_target() if self.vehicle.armed else None, inp.depth, inp.now, mode.depth_force_n())
        out.rpm_vert, out.thrust_vert_n, out.vertical = cmd.rpm, cmd.thrust_n, cmd
        d.count(cmd)

    def record(self, inp: TickInput, out: TickOutput) -> TickRecord:
        """The tick's record (core.vehicle.record), as far as the vehicle knows it."""
        rec = tick_record(
            inp.now,
            inp.nav,
            out.pilot,
            out.tau_u_n,
            out.tau_r_nm,
            out.rpm_port,
            out.rpm_stbd,
            out.thrust_port_n,
            out.thrust_stbd_n,
        )
        rec.mode, rec.armed = self.vehicle.mode.name, int(self.vehicle.armed)
        rec.reversals_port, rec.reversals_stbd = (int(n) for n in self.thrust_health.reversals)
        rec.rpm_vert, rec.thrust_vert = float(out.rpm_vert), float(out.thrust_vert_n)
        rec.reversals_vert = int(self.depth.health.reversals[0])
        cmd = out.vertical
        if cmd is not None:
            rec.depth_d = cmd.target_m
            if cmd.loop is not None:
                info = cmd.loop.info
                rec.depth_v1, rec.eso_dep_z3, rec.tau_z_cmd = float(info.v1), float(info.z3), float(cmd.loop.tau_z_cmd)
        return rec

    def step_pilot(self, inp: TickInput, out: TickOutput, excitation=None) -> PilotOutput:
        """The pilot's step on the route the mode follows, or of the identification manoeuvre
        (``excitation``: a core.guidance.sysid.Excitation)."""
        p = self.pilot.step(inp.nav, inp.now) if excitation is None else self.pilot.excite(inp.nav, inp.now, excitation)
        out.pilot = p
        self._controller_ok = math.isfinite(p.tau_r_cmd) and math.isfinite(p.tau_u_cmd)
        return p

    def _run_motor_test(self, now: float, out: TickOutput) -> None:
        """Disarmed, a motor test turns the thrusters at the asked share of full thrust until its
        time is up (or the vehicle is armed: the test ends)."""
        mt, until = self._motor_test
        if now >= until:
            self._motor_test = None
            v = self.vehicle
            out.events.append(Event(Kind.MOTOR_TEST_DONE, v.armed, v.mode))
            return
        m = self.pilot.mixer
        out.rpm_port, out.rpm_stbd = m.rpm(mt.port * m.max_thrust_n), m.rpm(mt.stbd * m.max_thrust_n)
        tp, ts = m.thrust_n(out.rpm_port), m.thrust_n(out.rpm_stbd)
        out.tau_u_n, out.tau_r_nm = tp + ts, m.arm_m * (tp - ts)
        law = self.depth.loop.thruster
        out.rpm_vert, applied = law.command(mt.vert * law.max_n)
        out.thrust_vert_n = float(applied.tau_z_n)
