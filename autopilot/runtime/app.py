"""uuv-autopilot wired together: nav in, the pilot at a fixed rate, thrusters out, GCS alongside.

Per control tick (the injected clock, 50 Hz by default):
  nav sample -> health -> failsafes -> what the mode asks for -> Pilot.step or manual mix
  -> thruster command (every tick; zeros when disarmed or stopped) -> telemetry snapshot, log.
The GCS service runs beside it on wall time (heartbeats, protocol timeouts) and hands the
endpoint's events here (new mission, parameters, mode changes, guided target, manual input).

Modes: AUTO follows the mission from its current item; GUIDED one leg to the DO_REPOSITION
target; RTL one leg to home; each ends in HOLD. MANUAL mixes the sticks straight to thrust
(full stick = both thrusters' full surge force / the pair's full moment); sticks older than
``manual.timeout_s`` count as centred. HOLD and disarmed: zero thrust. A mission replaced
while in AUTO stops the vehicle in HOLD (start it again to follow the new one).
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from dataclasses import dataclass

from autopilot.core.mission import plan_legs
from autopilot.core.mission_files import load_mission_file
from autopilot.core.pilot import Pilot
from autopilot.core.thruster_health import ThrusterHealth
from autopilot.core.vehicle import FailsafeInputs, FailsafeSettings, Health, Mode, Transition
from autopilot.protocol.common import MAV
from autopilot.protocol.endpoint import GuidedTarget, HomeSet, ManualInput, MissionStart, SpeedChange, VehicleEndpoint
from autopilot.protocol.mission import CurrentItemSet, MissionReplaced
from autopilot.protocol.params import ParamsChanged
from autopilot.protocol.telemetry import Snapshot
from drivers.can_codec import ThrusterCodec
from drivers.can_thrusters import CanThrusterDriver, ThrusterDriver
from drivers.nav import NavSource

from .control_log import ControlLog
from .sdnotify import SystemdNotifier
from .gcs import TICK_S as GCS_TICK_S
from .gcs import GcsService
from .links import LinkManager
from .loop import Clock, FixedRateLoop
from .settings import AppConfig
from .signing import load_key
from .storage import FileMissionStore, FileParamStore
from .tlog import TlogWriter

LOG = logging.getLogger(__name__)


@dataclass
class _Route:
    """What the pilot is following: mission legs, or one leg (GUIDED / RTL)."""

    kind: str  # "mission" | "guided" | "rtl"
    item_seq: tuple = ()


class Autopilot:
    def __init__(self, cfg: AppConfig, clock: Clock, thrusters: ThrusterDriver | None = None,
                 mission_file: str | None = None, wall_clock=time.monotonic):
        self.cfg = cfg
        self.clock = clock
        self.wall = wall_clock
        self.key = load_key(cfg.signing_key) if cfg.signing_key else None
        self.params = FileParamStore(cfg.state_dir, cfg.params)
        self.missions = FileMissionStore(cfg.state_dir, cfg.origin)
        if mission_file:
            home, mission = load_mission_file(mission_file)  # MissionFileError names the line
            self.missions.replace(mission)
            LOG.info("mission: %d items from %s", len(mission), mission_file)
        self.endpoint = VehicleEndpoint(self.params, self.missions, cfg.sysid, cfg.compid)
        self.tlog = TlogWriter(cfg.log_dir, int(cfg.tlog_max_mb * 2**20), cfg.log_keep)
        self.gcs = GcsService(self.endpoint, list(cfg.gcs), self.key, snapshot=lambda: self.snapshot,
                              on_event=self.on_event, clock=wall_clock, tap=self.tlog.write)
        self.nav = NavSource(self.params.params["FS_NAV_TOUT"], same_clock=hasattr(self.clock, "advance"))
        self.nav_links = LinkManager([cfg.nav], cfg.sysid, cfg.compid, self._on_nav)
        codec = ThrusterCodec.from_mapping(cfg.can, cfg.base_dir)
        self.thrusters = thrusters or CanThrusterDriver(codec, cfg.can_interface, cfg.can_channel, clock.now,
                                                        self.params.params["FS_ESC_TOUT"], cfg.can_options)
        self.pilot = Pilot(self.params.params, h=1.0 / cfg.rate_hz)
        # On the wall clock the GCS gets the time between control ticks, as in ArduPilot's
        # scheduler: its links pause just before each tick and its own tick (telemetry, parameter
        # bursts) runs right after one, so a flood cannot delay the control step. On SITL's clock
        # the step waits for the simulator's time anyway and the GCS keeps its own wall-time timer.
        self._gcs_paced = not hasattr(clock, "advance")
        if self._gcs_paced:
            self.gcs.links.clock = clock.now  # the links hold reads from the loop's next quiet window on
        self._gcs_last_tick = -math.inf
        self.loop = FixedRateLoop(clock, 1.0 / cfg.rate_hz, self.step,
                                  quiet=self._gcs_quiet if self._gcs_paced else None)
        self.control_log = ControlLog(cfg.log_dir, int(cfg.control_log_max_mb * 2**20), cfg.log_keep)
        self.systemd = SystemdNotifier()
        self.health = ThrusterHealth(self.pilot.mixer.max_thrust_n, 1.0 / cfg.rate_hz)
        self.snapshot = Snapshot(origin=cfg.origin, home=self.missions.home)
        self.route: _Route | None = None
        self.manual = ManualInput(0.0, 0.0, -math.inf)
        self.fs_settings = FailsafeSettings.from_params(self.params.params)
        self._started = False

    # -- life cycle --------------------------------------------------------------------
    async def start(self) -> None:
        await self.thrusters.start()
        await self.nav_links.start()
        await self.gcs.start(own_timer=not self._gcs_paced)
        self._started = True
        self.systemd.ready(f"loop {self.cfg.rate_hz:g} Hz")

    def _gcs_quiet(self, quiet: bool) -> None:
        links = self.gcs.links
        if not quiet:
            links.hold_from = self.loop.next_quiet  # reads pause themselves from the next window on
        links.pause_reading(quiet)
        # every second control tick at 50 Hz: GCS_TICK_S (50 ms) rounded down to whole ticks
        now = self.wall()
        if not quiet and now - self._gcs_last_tick >= GCS_TICK_S - 0.5 / self.cfg.rate_hz:
            self._gcs_last_tick = now
            asyncio.get_running_loop().call_soon(self.gcs.tick)  # after this step, well before the next

    async def run(self) -> None:
        await self.start()
        try:
            await self.loop.run()
        finally:
            await self.close()

    def stop(self) -> None:
        self.loop.stop()

    async def close(self) -> None:
        self.systemd.stopping()
        self.loop.stop()
        await self.thrusters.close()  # zeros first
        await self.gcs.close()
        await self.nav_links.close()
        self.control_log.close()
        self.tlog.close()

    def _on_nav(self, msg, peer) -> None:
        advance = getattr(self.clock, "advance", None)
        if advance is not None:  # SITL: the simulator's time drives the loop
            kind = msg.get_type()
            if kind == "ODOMETRY":
                advance(msg.time_usec * 1e-6)
            elif kind == "SYSTEM_TIME":
                advance(msg.time_boot_ms * 1e-3)
        self.nav.on_message(msg, peer, self.clock.now())

    # -- events from the GCS side ----------------------------------------------------------
    def on_event(self, ev) -> None:
        v = self.endpoint.vehicle
        if isinstance(ev, ParamsChanged):
            self.pilot.set_params(ev.params)
            self.nav.timeout_s = ev.params["FS_NAV_TOUT"]
            if isinstance(self.thrusters, CanThrusterDriver):
                self.thrusters.status_timeout_s = ev.params["FS_ESC_TOUT"]
            self.fs_settings = FailsafeSettings.from_params(ev.params)
        elif isinstance(ev, MissionReplaced):
            if self.route is not None and self.route.kind == "mission":
                self.route = None
                self._announce(v.fall_back(Mode.HOLD, "mission replaced"))
        elif isinstance(ev, (MissionStart, CurrentItemSet)):
            # (re)start from that item at the next tick, once armed in AUTO with fresh navigation
            self.missions.current = ev.first_index if isinstance(ev, MissionStart) else ev.index
            if self.route is not None and self.route.kind == "mission":
                self.route = None
        elif isinstance(ev, GuidedTarget):
            self._start_leg("guided", ev.north_m, ev.east_m, ev.speed_ms)
        elif isinstance(ev, Transition):
            if not ev.armed:
                self.route = None
            elif ev.mode is Mode.RTL and (self.route is None or self.route.kind != "rtl"):
                home = self.missions.home or self.cfg.origin
                n, e = self.cfg.origin.to_ne(home.lat_deg, home.lon_deg)
                self._start_leg("rtl", n, e, -1.0)
            elif ev.mode not in (Mode.AUTO, Mode.GUIDED, Mode.RTL):
                self.route = None
        elif isinstance(ev, HomeSet):
            self.snapshot.home = ev.home
        elif isinstance(ev, SpeedChange):
            self.pilot.set_params(self.pilot.params.replace(WP_SPEED=ev.speed_ms))
        elif isinstance(ev, ManualInput):
            self.manual = ManualInput(ev.surge, ev.yaw, self.clock.now())

    def _announce(self, transitions: list) -> None:
        for t in transitions:
            LOG.info("vehicle: %s", t.text)
        self.gcs.dispatch(self.endpoint.announce(transitions))

    def _start_mission(self, first_index: int) -> None:
        nav = self.nav.nav
        legs = plan_legs(self.missions.mission, self.cfg.origin, first_index)
        if nav is None or len(legs) == 0:
            self._announce(self.endpoint.vehicle.fall_back(Mode.HOLD, "no waypoint to follow"))
            return
        self.pilot.start_mission(nav, legs.north, legs.east, legs.radius, legs.speed)
        self.route = _Route("mission", legs.item_seq)
        self.missions.current = legs.item_seq[0]

    def _start_leg(self, kind: str, north: float, east: float, speed: float) -> None:
        nav = self.nav.nav
        if nav is None:
            return
        self.pilot.start_mission(nav, [north], [east], None, [speed if speed > 0 else math.nan])
        self.route = _Route(kind)

    # -- the control tick -------------------------------------------------------------------
    def step(self, now: float) -> None:
        self.systemd.tick(self.wall())  # the watchdog hears from the loop itself: a stalled loop is restarted
        v = self.endpoint.vehicle
        sample = self.nav.latest(now)
        th = self.thrusters.health(now)
        mission = self.missions.mission
        self.endpoint.health = Health(sample.fresh, th.ok, mission.has_waypoints, self.missions.home is not None)
        gcs_seen = max(self.endpoint.gcs_seen.values(), default=None)
        fs_in = FailsafeInputs(sample.fresh, th.ok, th.reason, None if gcs_seen is None else self.wall() - gcs_seen,
                               self.loop.stats.overruns_in_a_row, True, self.missions.home is not None)
        self._announce(v.failsafes(fs_in, self.fs_settings))
        if v.mode is Mode.AUTO and self.route is None and v.armed and sample.fresh:
            self._start_mission(self.missions.current)
        out = None
        tau_u = tau_r = 0.0
        rpm_p = rpm_s = 0.0
        following = v.armed and not v.stop_thrusters and self.route is not None and sample.fresh \
            and v.mode in (Mode.AUTO, Mode.GUIDED, Mode.RTL)
        if following:
            k_before = self.pilot.guidance.k
            out = self.pilot.step(sample.nav, now)
            g = out.guidance
            if not math.isfinite(out.tau_r_cmd) or not math.isfinite(out.tau_u_cmd):
                self._announce(v.failsafes(FailsafeInputs(True, True, controller_ok=False), self.fs_settings))
            if g.switched and self.route.kind == "mission":
                seqs = self.route.item_seq
                nxt = seqs[self.pilot.guidance.k - 1] if not g.complete else None
                self.gcs.dispatch(self.endpoint.item_reached(seqs[k_before - 1], nxt))
            if g.complete:
                what = {"mission": "mission complete", "guided": "guided target reached", "rtl": "home reached"}
                self._announce(v.fall_back(Mode.HOLD, what[self.route.kind]))
                self.route = None
            elif out.active:
                rpm_p, rpm_s = out.command.rpm_port, out.command.rpm_stbd
                tau_u, tau_r = out.mix.tau_u_n, out.mix.tau_r_nm
        elif v.armed and not v.stop_thrusters and v.mode is Mode.MANUAL:
            fresh = now - self.manual.time_s <= self.cfg.manual_timeout_s
            s, y = (self.manual.surge, self.manual.yaw) if fresh else (0.0, 0.0)
            mixer = self.pilot.mixer
            mix = mixer.mix(s * 2.0 * mixer.max_thrust_n, y * mixer.max_moment_nm)
            rpm_p, rpm_s, tau_u, tau_r = mix.rpm_port, mix.rpm_stbd, mix.tau_u_n, mix.tau_r_nm
        self.thrusters.send(rpm_p, rpm_s)
        self._update_snapshot(now, sample, th, out, rpm_p, rpm_s, tau_u, tau_r)
        thrust_p, thrust_s = self.pilot.mixer.thrust_n(rpm_p), self.pilot.mixer.thrust_n(rpm_s)
        if v.armed:
            self.health.update(thrust_p, thrust_s)
        self._log(now, sample, out, rpm_p, rpm_s, tau_u, tau_r, thrust_p, thrust_s)

    def _update_snapshot(self, now, sample, th, out, rpm_p, rpm_s, tau_u, tau_r) -> None:
        s = self.snapshot
        v = self.endpoint.vehicle
        s.time_s = now
        s.nav = sample.nav
        s.home = self.missions.home
        s.nav_ok, s.thrusters_ok = sample.fresh, th.ok
        s.rpm_port, s.rpm_stbd, s.tau_u_n, s.tau_r_nm = rpm_p, rpm_s, tau_u, tau_r
        s.max_rpm = self.pilot.params["THR_MAX_RPM"]
        s.system_status = (MAV.MAV_STATE_CRITICAL if v.active else MAV.MAV_STATE_ACTIVE if v.armed
                           else MAV.MAV_STATE_STANDBY)
        st = self.loop.stats
        s.loop_period_ms = st.last_period_s * 1e3
        s.load_permille = int(min(1000, 1000 * st.last_step_s * self.cfg.rate_hz)) if math.isfinite(st.last_step_s) else 0
        n = len(self.missions.mission)
        off = self.endpoint.missions.offset
        s.mission_total = n + off if n else 0
        s.mission_seq = self.missions.current + off if n else 0
        s.mission_state = (MAV.MISSION_STATE_NO_MISSION if not n else MAV.MISSION_STATE_ACTIVE
                           if self.route is not None and self.route.kind == "mission" else MAV.MISSION_STATE_NOT_STARTED)
        if out is not None:
            g = out.guidance
            s.psi_d_rad, s.xtrack_m, s.wp_dist_m = g.psi_d, g.xtrack_m, g.dist_m
            s.target_bearing_rad = g.beta_i
            s.eso_heading, s.eso_surge = out.heading.z3, out.surge.z2
        else:
            s.psi_d_rad = s.xtrack_m = s.wp_dist_m = s.target_bearing_rad = math.nan

    def _log(self, now, sample, out, rpm_p, rpm_s, tau_u, tau_r, thrust_p, thrust_s) -> None:
        n = sample.nav
        nan = math.nan
        g = out.guidance if out is not None else None
        st = self.loop.stats
        v = self.endpoint.vehicle
        self.control_log.write((
            now, *(tuple(float(x) for x in (n.x_m, n.y_m, n.psi_rad, n.u_ms, n.v_ms, n.r_rads)) if n else (nan,) * 6),
            v.mode.name, int(v.armed), int(g.wp_index) if g else -1,
            float(g.psi_d) if g else nan, float(g.speed_d) if g else nan, float(g.xtrack_m) if g else nan,
            float(out.heading.z3) if out else nan, float(out.surge.z2) if out else nan,
            float(out.tau_u_cmd) if out else 0.0, float(out.tau_r_cmd) if out else 0.0, float(tau_u), float(tau_r),
            float(rpm_p), float(rpm_s), st.last_period_s * 1e3, st.last_late_s * 1e3, sample.age_s * 1e3 if math.isfinite(sample.age_s) else nan,
            st.overruns, (now - n.t_s) * 1e3 if n else nan, thrust_p, thrust_s, int(self.health.reversals[0]),
            int(self.health.reversals[1])))
