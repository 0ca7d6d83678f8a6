"""uuv-autopilot wired together: nav in, the vehicle's tick at a fixed rate, thrusters out, GCS alongside.

Wiring only. Per control tick (the injected clock, 50 Hz by default): the nav sample
(runtime.nav_input), the thrusters' health and the GCS heartbeat's age go into the vehicle's
behaviour (autopilot.core.vehicle.behaviour: modes, failsafes, the mission run); its RPM go to the
thrusters (every tick; zeros when disarmed or stopped), its events to STATUSTEXT, its items
reached to MISSION_ITEM_REACHED, its record (core.vehicle.record) to the telemetry snapshot and the
control log. The GCS service runs beside it (runtime.gcs; on the wall clock paced between the
ticks, runtime.gcs_pacing) and hands the endpoint's requests to the behaviour.
"""

from __future__ import annotations

import logging
import math
import time

from autopilot.config import ConfigError
from autopilot.core.pilot import Pilot
from autopilot.core.vehicle.behaviour import VehicleBehaviour
from autopilot.core.vehicle.events import Event, Kind
from autopilot.core.vehicle.requests import HomeSet, ParamsChanged
from autopilot.core.vehicle.tick import ItemReached, TickInput
from autopilot.protocol.endpoint import VehicleEndpoint
from autopilot.protocol.telemetry import Snapshot
from autopilot.runtime.control_log import ControlLog, CornerPathLog
from autopilot.runtime.gcs import GcsService
from autopilot.runtime.gcs_pacing import GcsPacing
from autopilot.runtime.log_files import DirectoryLogs
from autopilot.runtime.loop import Clock, FixedRateLoop
from autopilot.runtime.nav_input import NavInput
from autopilot.runtime.sdnotify import SystemdNotifier
from autopilot.runtime.settings import AppConfig
from autopilot.runtime.signing import load_key
from autopilot.runtime.storage import FileParamStore, file_fence_store, file_mission_store, load_mission_file
from autopilot.runtime.tlog import TlogWriter
from drivers.can_codec import ThrusterCodec
from drivers.can_thrusters import CanThrusterDriver, ThrusterDriver

LOG = logging.getLogger(__name__)


class Autopilot:
    def __init__(
        self,
        cfg: AppConfig,
        clock: Clock,
        thrusters: ThrusterDriver | None = None,
        mission_file: str | None = None,
        wall_clock=time.monotonic,
    ):
        self.cfg, self.clock, self.wall = cfg, clock, wall_clock
        self.key = load_key(cfg.signing_key) if cfg.signing_key else None
        self.params = FileParamStore(cfg.state_dir, cfg.params)
        self.missions = file_mission_store(cfg.state_dir, cfg.origin)
        if mission_file:
            home, mission = load_mission_file(mission_file)  # MissionFileError names the line
            self.missions.replace(mission)
            LOG.info("mission: %d items from %s", len(mission), mission_file)
        self.fence = file_fence_store(cfg.state_dir)
        p = self.params.params
        self.vehicle = VehicleBehaviour(
            p,
            self.missions,
            cfg.origin,
            h=1.0 / cfg.rate_hz,
            manual_timeout_s=cfg.manual_timeout_s,
            fence=self.fence,
            pilot=Pilot(p, cfg.hull, h=1.0 / cfg.rate_hz),
        )
        self.pilot = self.vehicle.pilot
        self.tlog = TlogWriter(cfg.log_dir, int(cfg.tlog_max_mb * 2**20), cfg.log_keep)
        self.control_log = ControlLog(
            cfg.log_dir,
            int(cfg.control_log_max_mb * 2**20),
            cfg.log_keep,
            state=lambda: (self.params.params, int(self.vehicle.vehicle.mode)),
            clock=clock.now,
        )
        self.corner_paths = CornerPathLog(cfg.log_dir)
        # the log files a GCS may download (MAVLink log protocol), all but the ones being written erasable
        logs = DirectoryLogs(cfg.log_dir, lambda: (self.tlog.file.path, *self.control_log.paths))
        self.endpoint = VehicleEndpoint(
            self.params, self.missions, cfg.sysid, cfg.compid, vehicle=self.vehicle.vehicle, fence=self.fence, logs=logs
        )
        self.snapshot = Snapshot(origin=cfg.origin, home=self.missions.home)
        self.gcs = GcsService(
            self.endpoint,
            list(cfg.gcs),
            self.key,
            snapshot=lambda: self.snapshot,
            on_event=self.on_event,
            clock=wall_clock,
            tap=self.tlog.write,
        )
        self.nav = NavInput(cfg, clock, p, self.pilot.hull)
        try:
            codec = ThrusterCodec.from_mapping(cfg.can, cfg.base_dir)
        except ConfigError as exc:  # the ESCs' keys, the DBC: named with the file they came from
            raise ConfigError(
                f"{cfg.source}: {exc}" if cfg.source and not str(exc).startswith(cfg.source) else str(exc)
            ) from None
        self.battery_monitored = codec.protocol.battery_monitor  # can.power.battery: its pre-arm checks apply
        self.thrusters = thrusters or CanThrusterDriver(
            codec, cfg.can_interface, cfg.can_channel, clock.now, p["FS_ESC_TOUT"], cfg.can_options
        )
        self.pacing = None if self.nav.sim_clock else GcsPacing(self.gcs, cfg.rate_hz, clock.now, wall_clock)
        self.loop = FixedRateLoop(
            clock,
            1.0 / cfg.rate_hz,
            self.step,
            quiet=self.pacing and self.pacing.quiet,
            busy=self.pacing and self.pacing.busy,
        )
        if self.pacing is not None:
            self.pacing.loop = self.loop
        self.systemd = SystemdNotifier()

    # -- life cycle --------------------------------------------------------------------
    async def start(self) -> None:
        await self.thrusters.start()
        await self.nav.start()
        await self.gcs.start(own_timer=self.pacing is None)
        self.systemd.ready(f"loop {self.cfg.rate_hz:g} Hz")

    async def run(self) -> None:
        await self.start()
        try:
            await self.loop.run()
        finally:
            await self.close()

    def stop(self) -> None:
        self.loop.stop()

    async def close(self) -> None:
        LOG.info("nav time: %s", self.nav.nav_clock.summary())
        self.systemd.stopping()
        self.loop.stop()
        await self.thrusters.close()  # zeros first
        await self.gcs.close()
        await self.nav.close()
        self.control_log.close()
        self.tlog.close()

    # -- events from the GCS side ----------------------------------------------------------
    def on_event(self, ev) -> None:
        if isinstance(ev, ParamsChanged):  # the drivers' timeouts; the vehicle takes the rest
            self.nav.set_params(ev.params)
            self.thrusters.set_params(ev.params)
            self.control_log.param(self.clock.now(), ev.name, ev.params[ev.name])
        elif isinstance(ev, HomeSet):
            self.snapshot.home = ev.home
        elif isinstance(ev, Event):  # an arming or mode command the endpoint carried out and announced
            self._told(ev)
            return
        self._announce(self.vehicle.request(ev, self.clock.now()))

    def _announce(self, events: list) -> None:
        for e in events:
            self._told(e)
        self.gcs.dispatch(self.endpoint.announce(events))

    def _told(self, ev: Event) -> None:
        """An event the GCS hears of: the log lines' and the DataFlash log's."""
        LOG.info("vehicle: %s", ev.text)
        self.control_log.event(self.clock.now(), ev)

    # -- the control tick -------------------------------------------------------------------
    def step(self, now: float) -> None:
        self.systemd.tick(self.wall())  # the watchdog hears from the loop itself: a stalled loop is restarted
        self.nav.poll(now)
        sample = self.nav.latest(now)
        th = self.thrusters.health(now)
        gcs_seen = max(self.endpoint.gcs_seen.values(), default=None)
        depth = self.nav.depth.state(now)
        inp = TickInput(
            now,
            sample.nav,
            sample.fresh,
            th.ok,
            th.reason,
            None if gcs_seen is None else self.wall() - gcs_seen,
            self.loop.stats.overruns_in_a_row,
            getattr(th, "voltage_v", None),
            getattr(th, "current_a", None),
            sample.sigma_m,
            self.nav.depth.sample(depth),
            self.nav.altitude(now, self.pilot.params["FS_DVL_TOUT"]),
            self.battery_monitored,
            self.control_log.problem(),
            self.nav.devices(now),
        )
        out = self.vehicle.tick(inp)
        self.endpoint.health = self.vehicle.health
        for ev in out.events:
            if isinstance(ev, ItemReached):
                self.gcs.dispatch(self.endpoint.item_reached(ev.index))
            else:
                self._announce([ev])
        self.thrusters.send(out.rpm_port, out.rpm_stbd, out.rpm_vert)
        self.nav.thrust(now, *self._thrust(th, out))
        self.corner_paths.update(self.pilot.guidance)
        rec = self.vehicle.record(inp, out)
        st = self.loop.stats
        rec.loop_period_ms, rec.loop_late_ms, rec.overruns = st.last_period_s * 1e3, st.last_late_s * 1e3, st.overruns
        rec.nav_age_ms = sample.age_s * 1e3 if math.isfinite(sample.age_s) else math.nan
        rec.esc_rpm_port, rec.esc_rpm_stbd, rec.esc_rpm_vert = (
            float(th.rpm.get(k, math.nan)) for k in ("port", "stbd", "vert")
        )
        estimator = self.nav.status(now)
        if estimator is not None:
            rec.pos_sigma_m, rec.fixes, rec.fixes_refused = (
                estimator.position_sigma_m,
                estimator.fixes,
                estimator.fixes_refused,
            )
            rec.current_n, rec.current_e = estimator.current_n_ms, estimator.current_e_ms
            rec.hdg_bias, rec.hdg_bias_sd = estimator.heading_bias_rad, estimator.heading_bias_sigma_rad
            refused = self.nav.refusal_news(now)
            if refused is not None:
                v = self.vehicle.vehicle
                self._announce([Event(Kind.FIX_REFUSED, v.armed, v.mode, detail=refused)])
        # the estimator's depth (carried to now by the DVL's vz) where there is one, else the sensor's last
        rec.depth = estimator.depth_m if estimator is not None and math.isfinite(estimator.depth_m) else depth.depth_m
        rec.altitude = inp.altitude_m
        self._update_snapshot(rec, sample, th, estimator, depth, inp.depth is not None)
        if (
            self.vehicle.vehicle.armed or self.pilot.params["LOG_DISARMED"]
        ):  # a vehicle sits disarmed for hours: no log by default
            self.control_log.write(rec)

    def _thrust(self, th, out) -> tuple[float, float]:
        """(tau_u N, tau_r N m) the thrusters give: from the RPM the ESCs report where both do
        (a thruster that lags its command or has stopped is seen as it is), else as commanded."""
        port, stbd = th.rpm.get("port"), th.rpm.get("stbd")
        if port is None or stbd is None or not th.ok:
            return out.tau_u_n, out.tau_r_nm
        return self.pilot.mixer.forces(port, stbd)

    def _update_snapshot(self, rec, sample, th, estimator, depth, depth_present: bool) -> None:
        """The telemetry's view of the tick (``depth``: the depth input's DepthState; its depth and
        the DVL's altitude come with the record)."""
        s, b = self.snapshot, self.vehicle
        s.take(rec)
        s.pressure_pa, s.water_temp_c, s.depth_present, s.depth_ok = (
            depth.pressure_pa,
            depth.temperature_c,
            depth_present,
            depth.fresh,
        )
        s.take_nav(sample.nav)
        s.home, s.nav_ok, s.thrusters_ok, s.estimator = (
            self.missions.home,
            sample.fresh,
            th.ok,
            estimator,
        )
        s.battery = b.battery.state
        h = b.health
        s.battery_monitored, s.devices, s.log_ok = self.battery_monitored, h.devices, not h.log_failure
        s.prearm_enabled, s.prearm_ok = h.arming_check != 0, not b.prearm_failures
        s.fence_present, s.fence_enabled, s.fence_breached = (
            not self.fence.fence.empty,
            b.fence_active,
            b.fence_breached,
        )
        s.max_rpm = self.pilot.params["THR_MAX_RPM"]
        s.failsafe_active = bool(b.failsafes.active)
        st = self.loop.stats
        s.loop_period_ms = st.last_period_s * 1e3
        s.load_permille = (
            int(min(1000, 1000 * st.last_step_s * self.cfg.rate_hz)) if math.isfinite(st.last_step_s) else 0
        )
        n, off = len(self.missions.mission), self.endpoint.missions.offset
        s.mission_total = n + off if n else 0
        s.mission_seq = self.missions.current + off if n else 0
        s.mission_state = int(self.missions.state)
