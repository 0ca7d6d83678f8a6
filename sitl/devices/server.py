"""uuv-sitl's simulator: the MkII as hardware. ESCs on CAN, ODOMETRY on MAVLink, a sim clock.

Each step of h = 0.02 s of simulated time (run every h / speedup of wall time):
- the emulated ESCs take the last SET_RPM of each thruster (decoded with the same DBC as the
  autopilot); a thruster whose commands stop for ``command_timeout_s`` (0.5 s, sim time) is
  stopped, as a real ESC does; each live ESC sends STATUS_1 (ERPM from the lagged motor RPM);
- the thruster model and the hull (sitl.plant.model, RK4) advance one step in the scenario's
  environment (current, yaw disturbance);
- SYSTEM_TIME (the sim clock, sent even during a nav dropout so the autopilot's loop keeps its
  clock) and navigation go out on the nav link. Navigation passes through
  :class:`sitl.plant.sensors.NavSensor` with the scenario's nav conditions: an ODOMETRY (frame
  LOCAL_NED / BODY_FRD) for each new position/velocity sample, stamped (time_usec) with the
  instant it was *measured* (on the nav peer's clock, below), and -- when heading has its own rate or
  latency (an AHRS beside a DVL) -- an ATTITUDE for each new heading sample, time_boot_ms its measurement instant. With
  ``ideal`` nav: one ODOMETRY of the true state every step, as before.
- Thruster health (autopilot.core.vehicle.thruster_health) is counted from the SET_RPM commands the
  simulator really received, once per step from the first command on.

Lockstep (default): after sending step k's navigation the simulator waits for a fresh command
to both thrusters before it integrates step k+1, as PX4's lockstep SITL does, so at any speedup
the autopilot's 50 Hz loop sees every step (a free-running simulator at 20x delivered two steps
in one event-loop pass a quarter of the time, and the loop skipped them). Once the autopilot
answers, the wait is ``lockstep_patience_s`` of wall time, long enough for a machine busy with
other work: how fast the machine runs does not change what is simulated. Until it answers (no
autopilot on the bus yet, or one that stopped answering for that long) each step waits at
most ``lockstep_timeout_s``. A command frame the faults drop still counts as the autopilot's
answer: its content is lost, not the step. ``lockstep=False`` free-runs.

Sensors instead of ODOMETRY (``sensors``, ``uuv-sitl --sensors``): the vehicle's own sensors at
protocol level, for the autopilot's drivers and onboard estimator. Each new heading sample is an
ATTITUDE on the nav link (the AHRS / flight controller); each new velocity sample a Water Linked
DVL A50 velocity report on a loopback TCP port (sitl.devices.dvl_emulator; velocity in the DVL's axes,
its figure of merit the velocity sigma, ``velocity_valid`` False while bottom lock is lost,
``time_of_validity`` the DVL clock's time of the measurement, ``time_of_transmission`` of sending);
once a second an NMEA GGA on UDP
(sitl.devices.gps_emulator): a fix of the true position plus noise while ``surfaced``, no fix otherwise.
No ODOMETRY is sent; SYSTEM_TIME still carries the sim clock.

Clocks: the emulated devices keep clocks of their own (sitl.devices.clocks; ``clocks``, by default the
nav peer 1000 s ahead of the simulator and 50 ppm fast, the DVL on Unix time as far off the
other way), as on a vehicle: ODOMETRY's time_usec and ATTITUDE's time_boot_ms are the nav
peer's clock at the measurement, a DVL report's time_of_validity / time_of_transmission the
DVL's at the ping and at sending. The nav peer answers TIMESYNC requests on the nav link with its
clock, as a flight controller does. Only SYSTEM_TIME carries the simulator's own time (it
drives ``uuv-autopilot --sim-clock``); the autopilot is told nothing else about the clocks.

Faults (scenario ``faults:`` or the CLI): nav dropout [start, duration] s, an ESC dead from a
time, CAN frames dropped at a rate (both directions), a current step at a time.

The scenario's clock: every time a scenario gives (the environment's current steps and yaw
disturbance, the nav conditions' windows, the faults) counts from the step the thrusters are
first commanded to turn -- the mission's (or manoeuvre's) start, t = 0 as in uuv-sim -- and
before it the scenario stands at t = 0 (``scenario_clock="thrust"``, the default). How long
after the simulator's start a ground station arms a vehicle is wall time, so SITL's own clock
(``scenario_clock="sitl"``) puts a fault at a different point of the mission in every run.
"""

from __future__ import annotations

import asyncio
import logging
import math
import random
import time
from collections import deque
from dataclasses import dataclass, field, replace

import can
import numpy as np

from autopilot.config import ConfigError
from autopilot.core.geometry.angles import ne_to_body
from autopilot.core.model.hull import Hull
from autopilot.core.vehicle.thruster_health import ThrusterHealth
from autopilot.runtime.links import LinkManager
from autopilot.runtime.loop import WallClock
from drivers.can_codec import MKII_CHANNELS, CodecError, ThrusterCodec
from drivers.nav import attitude_message, odometry_message
from sitl.devices.clocks import SensorClocks
from sitl.devices.dvl_emulator import DvlEmulator, velocity_report
from sitl.devices.estimated_nav import MIN_FOM_MS
from sitl.devices.gps_emulator import UERE_M, GpsEmulator, gga
from sitl.devices.pressure import PressureStream
from sitl.devices.ugps_emulator import UgpsEmulator
from sitl.plant.battery import PackSpec
from sitl.plant.scenario_clock import ScenarioClock
from sitl.plant.sensors import NavConditions, NavSensor, _inside
from sitl.plant.thrusters import ThrusterSpec, thrust_n
from sitl.plant.vessel import THRUSTERS, Vessel
from sitl.scenarios.scenario import Scenario

LOG = logging.getLogger(__name__)
# wall s a lockstep step waits for an autopilot that has been answering: a loaded machine stalls a
# process for tenths of a second; a dead autopilot freezes the simulation this long, then it runs on
LOCKSTEP_PATIENCE_S = 2.0
H = 0.02


@dataclass(frozen=True)
class SensorPorts:
    """Where the emulated sensors are served (loopback): the DVL's TCP port, the GPS's UDP target."""

    dvl_port: int
    gps_port: int
    mount_yaw_rad: float = 0.0  # the DVL's x axis from the hull's (the autopilot must be told the same)
    ugps_port: int = 0  # the emulated Underwater GPS's HTTP port (0: any free one)


def sensor_ports_for_instance(instance: int) -> SensorPorts:
    """Water Linked's DVL port 16171, NMEA's 10110 and the Underwater GPS's HTTP 16175, offset by 10 per instance."""
    return SensorPorts(16171 + 10 * instance, 10110 + 10 * instance, ugps_port=16175 + 10 * instance)


CAN_GROUP = "239.74.163.2"
CAN_PORT = 43113


@dataclass
class Faults:
    nav_dropouts: list = field(default_factory=list)  # [(start_s, duration_s)]
    esc_dead: dict = field(default_factory=dict)  # {"port"|"stbd": from_s}
    can_drop_rate: float = 0.0  # probability a frame is lost, each direction
    depth_dropouts: list = field(default_factory=list)  # [(start_s, duration_s)]: no SCALED_PRESSURE2
    no_power_frames: bool = False  # the ESCs send STATUS_1 only (set up without STATUS_4/5): no battery data

    def nav_out(self, t: float) -> bool:
        return _in_window(self.nav_dropouts, t)

    def depth_out(self, t: float) -> bool:
        return _in_window(self.depth_dropouts, t)

    def esc_alive(self, name: str, t: float) -> bool:
        return t < self.esc_dead.get(name, math.inf)


def _in_window(windows: list, t: float) -> bool:
    """``t`` inside one of the [(start_s, duration_s)] windows."""
    return any(s <= t < s + d for s, d in windows)


def can_bus_for_instance(instance: int) -> tuple[str, str, dict]:
    return "udp_multicast", CAN_GROUP, {"port": CAN_PORT + instance, "hop_limit": 0}


SCENARIO_CLOCKS = ("thrust", "sitl")  # the scenario's t = 0: the first thrust command, or the simulator's start
DEFAULT_CLOCKS = SensorClocks.own(1000.0, 50.0)  # the nav peer 1000 s ahead and 50 ppm fast; the DVL on Unix time
POWER_EVERY_STEPS = 5  # the ESCs' supply frames (STATUS_4, STATUS_5) every 5 steps: 10 Hz


class SitlServer:
    def __init__(
        self,
        scenario: Scenario,
        bus: can.BusABC,
        nav_url: str,
        speedup: float = 1.0,
        codec: ThrusterCodec | None = None,
        hull: Hull | None = None,
        thrusters: ThrusterSpec | None = None,
        faults: Faults | None = None,
        arm_m: float = 0.2,
        seed: int = 1,
        lockstep: bool = True,
        lockstep_timeout_s: float = 0.02,
        lockstep_patience_s: float = LOCKSTEP_PATIENCE_S,
        nav: NavConditions | None = None,
        pack: PackSpec | None = None,
        sensors: SensorPorts | None = None,
        home=None,
        truth_log: str | None = None,
        clocks: SensorClocks = DEFAULT_CLOCKS,
        scenario_clock: str = "thrust",
        depth_sensor: bool = False,
    ):
        if scenario_clock not in SCENARIO_CLOCKS:
            raise ConfigError(f"scenario clock {scenario_clock!r}: expected one of {', '.join(SCENARIO_CLOCKS)}")
        self.scenario = scenario
        self.bus = bus
        self.codec = codec or ThrusterCodec(channels=MKII_CHANNELS)
        self.spec = thrusters or scenario.thrusters
        hull = hull or scenario.make_hull()
        self.vessel = Vessel(
            hull,
            self.spec,
            scenario.environment,
            scenario.start,
            pack or PackSpec(),
            arm_m,
            replace(scenario.heave, m=float(hull.m)),
            scenario.vertical_thruster,
            scenario.start_depth_m,
        )
        self.faults = faults or Faults()
        # the flight controller's external depth sensor, as ArduSub sends its Bar30 (water of
        # specific gravity 1.0: the autopilot's BARO_SPEC_GRAV default)
        self.pressure = PressureStream(density_kgm3=1000.0, seed=seed + 2) if depth_sensor else None
        self.speedup = speedup
        self.lockstep, self.lockstep_timeout_s, self.lockstep_patience_s = (
            lockstep,
            lockstep_timeout_s,
            lockstep_patience_s,
        )
        self._answering = False  # the autopilot answered the last step (lockstep waits patiently)
        self._fresh: set[str] = set()  # thrusters commanded since the last step
        self._both = asyncio.Event()
        self.rng = random.Random(seed)
        self.clocks = clocks
        self.links = LinkManager([nav_url], 250, 1, self._on_nav_link)
        self._step_wall = time.monotonic()  # when the last step was taken (wall clock)
        self.t = 0.0
        self.cmd = {"port": 0.0, "stbd": 0.0, "vert": 0.0}
        self.cmd_time = {"port": -math.inf, "stbd": -math.inf, "vert": -math.inf}
        self.counters = {
            "steps": 0,
            "cmd_rx": 0,
            "cmd_dropped": 0,
            "status_tx": 0,
            "status_dropped": 0,
            "odometry": 0,
            "late_steps": 0,
            "lockstep_timeouts": 0,
            "lockstep_gave_up": 0,
        }  # steps the answering autopilot was not waited for (wall time decided them)
        self.nav = scenario.nav if nav is None else nav
        self.sensors = sensors
        self.sensor = None if self.nav.is_ideal and sensors is None else NavSensor(self.nav, H)
        self.scenario_clock = ScenarioClock(None if scenario_clock == "thrust" else 0.0)
        if self.sensor is not None:
            self.sensor.clock = self.scenario_clock  # the nav windows count from the same t = 0
        self.home = home
        self._truth = open(truth_log, "w", buffering=1 << 16) if truth_log else None  # noqa: SIM115 - closed in close()
        if self._truth is not None:
            self._truth.write("t,x,y,psi,u,v,r,depth\n")
        self.dvl = None
        self._dvl_out: list[dict] = []  # reports made this step, sent by _send_dvl
        self.gps = None
        self.ugps: UgpsEmulator | None = None
        self._gps_rng = random.Random(seed + 1)
        self._vz_rng = random.Random(seed + 2)
        self._w_hist: deque[tuple[float, float]] = deque([(0.0, self.vessel.w)], maxlen=100)  # (t, heave m/s), 2 s
        self._next_fix = 0.0
        n = self.nav
        self._split = (n.rate_hz, n.latency_s) != (n.velocity_rate_hz, n.velocity_latency_s)
        self.health = ThrusterHealth(self.spec.max_thrust_n, H)
        self.health_vert = ThrusterHealth(self.vessel.vertical.spec.max_thrust_n, H, thrusters=1)
        self._commanded = False
        self._notifier: can.Notifier | None = None
        self._stop = False
        self._loop: asyncio.AbstractEventLoop | None = None

    # -- CAN side ---------------------------------------------------------------------------
    def _on_frame(self, msg: can.Message) -> None:
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._handle_frame, msg)

    def _handle_frame(self, msg: can.Message) -> None:
        if msg.is_error_frame:
            return
        try:
            got = self.codec.decode_command(msg.arbitration_id, msg.data)
        except CodecError:
            return
        if got is None:
            return
        name, rpm = got
        self._fresh.add(name)  # the autopilot answered, whether or not the frame survives the faults
        if {"port", "stbd"} <= self._fresh:  # (the vertical's command comes before these)
            self._both.set()
        if self.faults.can_drop_rate and self.rng.random() < self.faults.can_drop_rate:
            self.counters["cmd_dropped"] += 1
            return
        self.cmd[name] = rpm
        self.cmd_time[name] = self.t
        self.counters["cmd_rx"] += 1

    def _send_status(self) -> None:
        vessel = self.vessel
        for name in self.codec.channels:
            rpm = vessel.rpm(name)
            if not self.faults.esc_alive(name, self.scenario_t(self.t)):
                continue
            if self.faults.can_drop_rate and self.rng.random() < self.faults.can_drop_rate:
                self.counters["status_dropped"] += 1
                continue
            max_rpm = vessel.vertical.spec.max_rpm if name == "vert" else self.spec.max_rpm
            frames = [self.codec.encode_status(name, rpm, abs(rpm) * 0.005, rpm / max_rpm)]
            if self.counters["steps"] % POWER_EVERY_STEPS == 0 and not self.faults.no_power_frames:
                # STATUS_4/5 at 10 Hz, as a VESC is usually set
                frames += self.codec.encode_power(name, vessel.pack.voltage_v(), vessel.esc_current[name])
            for arb, data, ext in frames:
                try:
                    self.bus.send(can.Message(arbitration_id=arb, data=data, is_extended_id=ext), timeout=0.0)
                    self.counters["status_tx"] += 1
                except can.CanError as exc:
                    LOG.debug("sitl: status send failed (%s)", exc)

    # -- the nav link: TIMESYNC as a flight controller answers it ------------------------------
    def sim_now(self) -> float:
        """The simulator's time now: the last step's in lockstep (the autopilot's clock is that
        step), else the last step's plus the wall time since, as a free-running device's clock."""
        if self.lockstep:
            return self.t
        return self.t + min(H, (time.monotonic() - self._step_wall) * self.speedup)

    def _on_nav_link(self, msg, peer) -> None:
        if msg.get_type() == "TIMESYNC" and msg.tc1 == 0:  # a request: our (the nav peer's) clock, ts1 mirrored
            from pymavlink.dialects.v20 import common as mavlink

            self.links.send(
                mavlink.MAVLink_timesync_message(int(round(self.clocks.nav.at(self.sim_now()) * 1e9)), msg.ts1)
            )
            self.counters["timesync"] = self.counters.get("timesync", 0) + 1

    # -- one simulation step ----------------------------------------------------------------
    def scenario_t(self, t: float) -> float:
        """Sim time t (s) on the scenario's clock (sitl.plant.scenario_clock)."""
        return self.scenario_clock.at(t)

    def step(self) -> None:
        t, f = self.t, self.faults
        if not self.scenario_clock.started and (self.cmd["port"] or self.cmd["stbd"]):
            self.scenario_clock.start(t)  # the thrusters are asked to turn: the scenario starts
        t_sc = self.scenario_t(t)
        alive = {name: f.esc_alive(name, t_sc) for name in (*THRUSTERS, "vert")}
        # an ESC stops a thruster whose commands stop arriving (command_timeout_s)
        cmds = {
            name: self.cmd[name] if alive[name] and t - self.cmd_time[name] < self.spec.command_timeout_s else 0.0
            for name in (*THRUSTERS, "vert")
        }
        if self._commanded or self.counters["cmd_rx"]:
            self._commanded = True
            self.health.update(thrust_n(self.spec, self.cmd["port"]), thrust_n(self.spec, self.cmd["stbd"]))
            self.health_vert.update(thrust_n(self.vessel.vertical.spec, self.cmd["vert"]), 0.0)
        self.vessel.step(cmds, alive, t_sc, self.scenario_t(t + 0.5 * H), H)
        self.t = t = (self.counters["steps"] + 1) * H
        self._w_hist.append((t, self.vessel.w))
        self._step_wall = time.monotonic()
        self.counters["steps"] += 1
        self._send_status()
        self._send_nav()
        if self._truth is not None and self.counters["steps"] % 5 == 0:  # 10 Hz
            self._truth.write(
                "%.2f,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f,%.4f\n" % (self.t, *self.nav_state(), self.vessel.depth_m)
            )

    def nav_state(self) -> tuple[float, float, float, float, float, float]:
        """The true (x, y, psi, u, v, r) over ground now (sitl.plant.vessel.Vessel.over_ground)."""
        return self.vessel.over_ground(self.scenario_t(self.t))

    def _send_nav(self) -> None:
        from pymavlink.dialects.v20 import common as mavlink

        self.links.send(mavlink.MAVLink_system_time_message(int(time.time() * 1e6), int(round(self.t * 1e3))))
        if self.faults.nav_out(self.scenario_t(self.t)):
            return
        self._send_nav_samples()
        # the flight controller's depth sensor (--depth-sensor), after the samples the control step waits for
        pressure = self.pressure.due(self.t, self.vessel.depth_m, self.clocks.nav) if self.pressure else None
        if pressure is not None and not self.faults.depth_out(self.scenario_t(self.t)):
            self.links.send(pressure)

    def _send_nav_samples(self) -> None:
        x, y, psi, u, v, r = self.nav_state()
        if self.sensors is not None:
            self._send_sensors(x, y, psi, u, v, r)
            return
        stamp = self.clocks.nav.at
        if self.sensor is None:
            self.links.send(odometry_message(stamp(self.t), x, y, math.remainder(psi, 2 * math.pi), u, v, r))
            self.counters["odometry"] += 1
            return
        sensor = self.sensor
        before = dict(sensor.delivered)
        got = sensor.observe(self.t, x, y, psi, u, v, r)
        if self._split and sensor.delivered["attitude"] > before["attitude"]:
            self.links.send(attitude_message(stamp(got.att_t_s), got.psi_rad, got.r_rads))
            self.counters["attitude"] = self.counters.get("attitude", 0) + 1
        if sensor.delivered["velocity"] > before["velocity"]:
            # without bottom lock a DVL has no velocity: NaN, which the autopilot refuses (nav goes stale)
            u_s, v_s = (got.u_ms, got.v_ms) if got.vel_ok else (math.nan, math.nan)
            self.links.send(odometry_message(stamp(got.t_s), got.x_m, got.y_m, got.psi_rad, u_s, v_s, got.r_rads))
            self.counters["odometry"] += 1

    def _send_sensors(self, x: float, y: float, psi: float, u: float, v: float, r: float) -> None:
        sensor = self.sensor
        before = dict(sensor.delivered)
        got = sensor.observe(self.t, x, y, psi, u, v, r)
        if sensor.delivered["attitude"] > before["attitude"]:
            self.links.send(attitude_message(self.clocks.nav.at(got.att_t_s), got.psi_rad, got.r_rads))
            self.counters["attitude"] = self.counters.get("attitude", 0) + 1
        if sensor.delivered["velocity"] > before["velocity"] and self.dvl is not None:
            a = self.sensors.mount_yaw_rad
            vx, vy = ne_to_body(got.u_ms, got.v_ms, a)
            fom = max(self.nav.velocity_sigma_ms, MIN_FOM_MS)
            dvl_clock = self.clocks.dvl.at  # validity: the ping's centre; transmission: now
            w = next((w for tw, w in reversed(self._w_hist) if tw <= got.t_s + 1e-9), self._w_hist[0][1])
            self._dvl_out.append(
                velocity_report(
                    dvl_clock(got.t_s),
                    dvl_clock(self.t),
                    vx,
                    vy,
                    w + self._vz_rng.gauss(0.0, self.nav.velocity_sigma_ms),  # the heave at the ping, as measured
                    fom,
                    bool(got.vel_ok),
                    self.scenario.environment.water_depth_m - self.vessel.depth_m,  # altitude over the seabed
                    1e3 / self.nav.velocity_rate_hz,
                )
            )
            self.counters["dvl"] = self.counters.get("dvl", 0) + 1
        if self.gps is not None and self.t >= self._next_fix - 1e-9:
            self._next_fix = self.t + 1.0 / self.nav.gps_rate_hz
            sigma = self.nav.gps_sigma_m
            if _inside(np.array([self.scenario_t(self.t)]), self.nav.surfaced)[0] and self.home is not None:
                lat, lon = self.home.to_latlon(x + self._gps_rng.gauss(0.0, sigma), y + self._gps_rng.gauss(0.0, sigma))
                self.gps.send(gga(self.t, lat, lon, max(sigma, 0.01) / UERE_M))
            else:
                self.gps.send(gga(self.t, None, None, 0.0))
        if self.ugps is not None:
            self.ugps.update(self.t, x, y)

    def _send_dvl(self) -> None:
        """Send the step's DVL reports. In lockstep only once the autopilot has answered the step
        (its clock is then the step's time): sent with SYSTEM_TIME on another socket, a report could
        be read before the clock moved and arrive, on the autopilot's clock, a step before it left."""
        for report in self._dvl_out:
            self.dvl.publish(report)
        self._dvl_out.clear()

    # -- running ----------------------------------------------------------------------------
    async def start(self) -> None:
        self._loop = asyncio.get_running_loop()
        await self.links.start()
        if self.sensors is not None:
            self.dvl = DvlEmulator("127.0.0.1", self.sensors.dvl_port)
            try:
                self.sensors = replace(self.sensors, dvl_port=await self.dvl.start())
            except OSError as exc:
                self.dvl = None
                raise ConfigError(
                    f"the emulated DVL cannot listen on 127.0.0.1:{self.sensors.dvl_port} "
                    f"({exc.strerror}): another SITL instance? (--instance N moves every port)"
                ) from None
            self.gps = GpsEmulator("127.0.0.1", self.sensors.gps_port)
            if self.nav.acoustic_rate_hz > 0 and self.home is not None:
                c = self.nav
                self.ugps = UgpsEmulator(
                    self.home,
                    c.acoustic_rate_hz,
                    c.acoustic_latency_s,
                    c.acoustic_sigma_m,
                    c.acoustic_outlier_rate,
                    c.seed,
                )
                try:
                    self.sensors = replace(
                        self.sensors, ugps_port=await self.ugps.start("127.0.0.1", self.sensors.ugps_port)
                    )
                except OSError as exc:
                    self.ugps = None
                    raise ConfigError(
                        f"the emulated Underwater GPS cannot listen on 127.0.0.1:{self.sensors.ugps_port} "
                        f"({exc.strerror}): another SITL instance? (--instance N moves every port)"
                    ) from None
        self._notifier = can.Notifier(self.bus, [self._on_frame], loop=self._loop)

    def stop(self) -> None:
        self._stop = True

    async def run(self, until_s: float | None = None) -> None:
        clock = WallClock()
        period = H / self.speedup
        t0 = clock.now()
        k = 0
        while not self._stop and (until_s is None or self.t < until_s):
            await clock.sleep_until(t0 + k * period)
            if clock.now() - (t0 + k * period) > period:
                self.counters["late_steps"] += 1
                t0 = clock.now() - k * period  # behind: carry on from here, no catch-up burst
            self._fresh.clear()
            self._both.clear()
            self.step()
            k += 1
            if self.lockstep:
                try:
                    await asyncio.wait_for(
                        self._both.wait(), self.lockstep_patience_s if self._answering else self.lockstep_timeout_s
                    )
                    self._answering = True
                except TimeoutError:
                    if self._stop:  # stopped while waiting (the autopilot's --check ended): no news
                        break
                    self.counters["lockstep_timeouts"] += 1
                    if self._answering:
                        self.counters["lockstep_gave_up"] += 1
                        LOG.warning(
                            "sitl: the autopilot did not answer step %d in %.1f s of wall time; not "
                            "waiting for it until it answers again",
                            k,
                            self.lockstep_patience_s,
                        )
                    self._answering = False
            self._send_dvl()

    async def close(self) -> None:
        if self._notifier is not None:
            self._notifier.stop(timeout=1.0)
        await self.links.close()
        if self.dvl is not None:
            await self.dvl.close()
        if self.gps is not None:
            self.gps.close()
        if self.ugps is not None:
            await self.ugps.close()
        if self._truth is not None:
            self._truth.close()
            self._truth = None
