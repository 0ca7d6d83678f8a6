"""``uuv-sitl``: the MkII as hardware for the real uuv-autopilot, faster than real time if asked.

  uuv-sitl [--scenario NAME|FILE] [--speedup X] [--instance N] [--autopilot [--auto]] ...

Instance N offsets every port like ArduPilot's -I: CAN bus udp_multicast 239.74.163.2 port
43113+N (hop_limit 0: never leaves the host), nav (ODOMETRY) udp 14665+10N (not 14660+10N: that
is instance N+11's GCS port, whose ATTITUDE would be taken for the AHRS), with --sensors the DVL
A50 tcp 16171+10N and the GPS (NMEA) udp 10110+10N, and with --autopilot the autopilot's GCS
links tcpin:127.0.0.1:5760+10N and udpout:127.0.0.1:14550+10N.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

from autopilot.config import ConfigError
from autopilot.core.geometry.geo import DEFAULT_HOME, Home
from autopilot.core.mission.files import MissionFileError
from autopilot.runtime.cli import add_check_option
from autopilot.runtime.storage import load_mission_file
from sitl.cli.options import add_nav_set
from sitl.devices.clocks import SHARED, SensorClocks
from sitl.devices.server import SCENARIO_CLOCKS, Faults, SitlServer, can_bus_for_instance, sensor_ports_for_instance
from sitl.plant.battery import PackSpec
from sitl.plant.environment import Current, YawDisturbance
from sitl.plant.sensors import load_nav, with_overrides
from sitl.scenarios.scenario import load_scenario, scenario_names

PROGRESS_EVERY_S = 5.0  # wall seconds between progress lines when stdout is not a terminal


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="uuv-sitl", description=__doc__.split("\n\n")[0], epilog=f"scenarios: {', '.join(scenario_names())}"
    )
    p.add_argument("--scenario", default="calm", metavar="NAME|FILE", help="environment and start state (default calm)")
    p.add_argument(
        "--current",
        nargs=2,
        type=float,
        metavar=("SPEED", "DIR_DEG"),
        help="constant current (replaces the scenario's)",
    )
    p.add_argument("--disturbance", nargs=2, type=float, metavar=("AMP_NM", "PERIOD_S"), help="sinusoidal yaw moment")
    p.add_argument("--speedup", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    p.add_argument("--instance", "-I", type=int, default=0, help="instance number: offsets every port")
    p.add_argument(
        "--home",
        nargs=2,
        type=float,
        metavar=("LAT", "LON"),
        help=f"origin (default {DEFAULT_HOME.lat_deg} {DEFAULT_HOME.lon_deg})",
    )
    p.add_argument("--autopilot", action="store_true", help="also start uuv-autopilot wired to this SITL")
    p.add_argument(
        "--auto",
        action="store_true",
        help="with --autopilot: arm, start the mission, follow it, exit 0 when it completes",
    )
    p.add_argument("--mission", metavar="FILE", help="mission for the autopilot (.plan or .waypoints)")
    p.add_argument("--gcs", action="append", metavar="URL", help="extra GCS link for the autopilot (repeatable)")
    p.add_argument("--signing-key", metavar="KEY|FILE", help="passed to the autopilot")
    add_check_option(
        p,
        "run the autopilot's bring-up check (uuv-autopilot --check) against this simulator and its "
        "faults instead of a mission; print its table; exit with its status",
    )
    p.add_argument(
        "--sysid",
        action="store_true",
        help="with --autopilot: arm, fly SYSID mode's identification manoeuvre (6 min), exit 0 when it "
        "completes; the autopilot's control log (--log-dir) is then uuv-identify's input",
    )
    p.add_argument(
        "--vehicle",
        metavar="NAME|FILE",
        help="the simulated vehicle's hull and thrusters (config/vehicle/, or a file uuv-identify "
        "wrote; default: the MkII); the autopilot is not told",
    )
    p.add_argument(
        "--autopilot-vehicle",
        metavar="NAME|FILE",
        help="with --autopilot: the vehicle file the autopilot is given (its configuration's vehicle:, "
        "as on a vehicle brought up with uuv-identify: its DSC's terms and its estimator's water "
        "model; default: none, the MkII's)",
    )
    p.add_argument(
        "--autopilot-config",
        action="append",
        default=[],
        metavar="FILE",
        help="with --autopilot or --check: a configuration file merged over the one SITL writes (a later "
        "file wins a value; repeatable): your vehicle's settings, or a fault (a DVL port nothing listens on)",
    )
    p.add_argument("--summary-json", metavar="PATH", help="with --auto or --sysid: write the run's summary")
    p.add_argument("--state-dir", metavar="DIR", help="autopilot state directory (default: a fresh temporary one)")
    p.add_argument("--log-dir", metavar="DIR", help="autopilot log directory (default: a temporary one)")
    p.add_argument(
        "--nav",
        metavar="PRESET|FILE",
        help="how navigation reaches the autopilot: ideal, ins, dvl, or a YAML nav mapping "
        "(rate, latency, noise, bottom-lock loss; default: the scenario's, ideal)",
    )
    p.add_argument(
        "--sensors",
        action="store_true",
        help="emulate the vehicle's sensors instead of sending ODOMETRY: the AHRS as ATTITUDE on the nav "
        "link, a DVL A50 on TCP 16171+10N, a GPS as NMEA on UDP 10110+10N (fixes only inside the "
        "nav conditions' surfaced windows), and with acoustic_rate_hz > 0 (--nav-set) a Water Linked "
        "Underwater GPS's HTTP API on 16175+10N; with --autopilot it navigates with its drivers and "
        "onboard estimator",
    )
    p.add_argument(
        "--depth-sensor",
        action="store_true",
        help="the nav peer also sends the vessel's depth as SCALED_PRESSURE2 at 10 Hz, as a flight "
        "controller sends its Bar30 (the autopilot's navigation.depth.source: mavlink)",
    )
    p.add_argument(
        "--truth-log",
        metavar="CSV",
        help="write the true state (t, x, y, psi, u, v, r, depth) at 10 Hz, to "
        "compare with the autopilot's control log (its estimate)",
    )
    add_nav_set(p)
    p.add_argument(
        "--nav-dropout",
        nargs=2,
        type=float,
        action="append",
        metavar=("START_S", "DURATION_S"),
        help="fault: no ODOMETRY for DURATION_S from START_S (the scenario's clock, below)",
    )
    p.add_argument(
        "--depth-dropout",
        nargs=2,
        type=float,
        action="append",
        metavar=("START_S", "DURATION_S"),
        help="fault: no SCALED_PRESSURE2 (--depth-sensor) for DURATION_S from START_S (the scenario's clock)",
    )
    p.add_argument("--esc-dead", nargs=2, action="append", metavar=("port|stbd", "FROM_S"), help="fault: an ESC dies")
    p.add_argument(
        "--can-drop", type=float, default=0.0, metavar="RATE", help="fault: CAN frames lost at this rate (0-1)"
    )
    p.add_argument(
        "--no-power-frames",
        action="store_true",
        help="fault: the ESCs send their STATUS_1 only, not the STATUS_4/5 with the battery's current and voltage",
    )
    p.add_argument(
        "--current-step",
        nargs=3,
        type=float,
        action="append",
        metavar=("AT_S", "SPEED", "DIR_DEG"),
        help="fault: an extra current from AT_S",
    )
    p.add_argument(
        "--scenario-clock",
        choices=SCENARIO_CLOCKS,
        default="thrust",
        help="what the scenario's times (current steps, disturbance, nav windows, faults) count from: "
        "thrust (default) the first step the thrusters are asked to turn, the mission's start as "
        "t = 0 is in uuv-sim, the scenario standing at t = 0 before it; sitl the simulator's start",
    )
    p.add_argument(
        "--battery",
        nargs=2,
        type=float,
        metavar=("CAPACITY_AH", "CHARGE"),
        help="the emulated 4S pack: capacity (Ah) and state of charge at the start (0-1); default 18 1",
    )
    p.add_argument(
        "--wall-clock",
        action="store_true",
        help="with --autopilot: the autopilot keeps its own wall clock and SITL free-runs at 1x, as on "
        "hardware (default: both on sim time, in lockstep)",
    )
    p.add_argument(
        "--sensor-clock",
        nargs=2,
        type=float,
        metavar=("OFFSET_S", "DRIFT_PPM"),
        default=(1000.0, 50.0),
        help="the emulated devices' clocks: the nav peer (ODOMETRY, ATTITUDE, TIMESYNC) OFFSET_S ahead of "
        "the simulator and DRIFT_PPM fast, the DVL on Unix time as far off the other way (default "
        "1000 50; 0 0 puts every device on the simulator's clock)",
    )
    p.add_argument("--uvloop", action="store_true", help="with --autopilot: run the autopilot on uvloop")
    p.add_argument(
        "--rt-priority",
        type=int,
        metavar="N",
        help="with --autopilot: run the autopilot under SCHED_FIFO at priority N (as a vehicle's systemd unit does)",
    )
    p.add_argument("--quiet", action="store_true")
    return p


def ports(instance: int) -> dict:
    """The autopilot's links for instance N: ArduPilot's GCS ports (TCP 5760+10N, UDP 14550+10N) and the
    nav link's UDP port, ending in 5 so that it is no instance's GCS port."""
    return {"tcp": 5760 + 10 * instance, "udp": 14550 + 10 * instance, "nav": 14665 + 10 * instance}


def _scenario(args):
    sc = load_scenario(args.scenario)
    if args.vehicle:
        from sitl.scenarios.vehicle import load_vehicle

        sc = load_vehicle(args.vehicle).fly_in(sc)
    env = sc.environment
    if args.current:
        env = replace(env, currents=(Current(args.current[0], math.radians(args.current[1])),))
    if args.disturbance:
        env = replace(env, disturbances=(YawDisturbance(args.disturbance[0], args.disturbance[1]),))
    for at, speed, d in args.current_step or []:
        env = replace(env, currents=env.currents + (Current(speed, math.radians(d), start_s=at),))
    return replace(sc, environment=env)


def _faults(args, scenario) -> Faults:
    """The scenario's faults, plus the command line's."""
    sf = scenario.faults or {}
    dead = dict(sf.get("esc_dead", {}))
    for side, at in args.esc_dead or []:
        if side not in ("port", "stbd"):
            raise ConfigError(f"--esc-dead {side}: expected port or stbd")
        dead[side] = float(at)
    if not 0.0 <= args.can_drop <= 1.0:
        raise ConfigError("--can-drop: expected a rate in [0, 1]")
    drops = list(sf.get("nav_dropout", [])) + [tuple(x) for x in args.nav_dropout or []]
    depth = [tuple(x) for x in args.depth_dropout or []]
    return Faults(drops, dead, max(args.can_drop, sf.get("can_drop", 0.0)), depth, args.no_power_frames)


def _clocks(args) -> SensorClocks:
    offset, drift = args.sensor_clock
    if not (math.isfinite(offset) and 0.0 <= offset <= 4e6 and abs(drift) <= 1000.0):
        raise ConfigError(
            "--sensor-clock: expected an offset in [0, 4e6] s (time_boot_ms is 32-bit) and a drift within +-1000 ppm"
        )
    return SHARED if (offset, drift) == (0.0, 0.0) else SensorClocks.own(offset, drift)


def _autopilot_cmd(args, home: Home, tmp: Path, server=None) -> list[str]:
    p = ports(args.instance)
    _, group, opts = can_bus_for_instance(args.instance)
    cfg = tmp / "autopilot-sitl.yaml"
    text = "origin: {lat: %r, lon: %r, alt: 0.0}\n" % (
        home.lat_deg,
        home.lon_deg,
    ) + "can: {interface: udp_multicast, channel: '%s', options: {port: %d, hop_limit: 0}}\n" % (group, opts["port"])
    if args.autopilot_vehicle:
        named = Path(args.autopilot_vehicle)
        text += "vehicle: %s\n" % json.dumps(str(named.resolve()) if named.exists() else args.autopilot_vehicle)
    if args.sensors:
        sp = server.sensors if server is not None else sensor_ports_for_instance(args.instance)
        # the Underwater GPS (when the nav conditions have acoustic fixes): polled on the wall clock,
        # so as often per simulated second as a vehicle's 4 Hz (at most 50 Hz of wall time); the
        # autopilot is told its latency, as a user states a system's delay
        ugps = (
            ""
            if server is None or server.ugps is None
            else ", ugps: {url: 'http://127.0.0.1:%d', rate_hz: %g, latency_s: %g}"
            % (sp.ugps_port, min(50.0, 4.0 * args.speedup), server.nav.acoustic_latency_s)
        )
        text += (
            "navigation: {source: sensors, dvl: {host: 127.0.0.1, port: %d}, gps: {link: 'udp:127.0.0.1:%d'}%s}\n"
            % (sp.dvl_port, sp.gps_port, ugps)
        )
    cfg.write_text(text)
    cmd = [
        sys.executable,
        "-m",
        "autopilot.runtime.cli",
        "--config",
        str(cfg),
        *(a for f in args.autopilot_config for a in ("--config", f)),
        *([] if args.wall_clock else ["--sim-clock"]),
        *(["--uvloop"] if args.uvloop else []),
        *(["--rt-priority", str(args.rt_priority)] if args.rt_priority is not None else []),
        "--nav",
        f"udpin:127.0.0.1:{p['nav']}",
        "--gcs",
        f"tcpin:127.0.0.1:{p['tcp']}",
        "--gcs",
        f"udpout:127.0.0.1:{p['udp']}",
        "--state-dir",
        args.state_dir or str(tmp / "state"),
        "--log-dir",
        args.log_dir or str(tmp / "logs"),
    ]
    for g in args.gcs or []:
        cmd += ["--gcs", g]
    if args.mission:
        cmd += ["--mission", args.mission]
    if args.signing_key:
        cmd += ["--signing-key", args.signing_key]
    if args.check is not None:
        cmd += ["--check", f"{args.check:g}"]
    return cmd


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return asyncio.run(_amain(args))
    except (ConfigError, MissionFileError) as exc:
        print(f"uuv-sitl: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


async def _amain(args) -> int:

    from drivers.can_thrusters import open_bus

    _check_args(args)
    sc = _scenario(args)
    nav = with_overrides(load_nav(args.nav) if args.nav else sc.nav, args.nav_set)
    faults = _faults(args, sc)
    home = Home(*args.home) if args.home else DEFAULT_HOME
    mission = None
    if args.mission:
        file_home, mission = load_mission_file(args.mission)
        if file_home is not None and not args.home:
            home = file_home  # the plan's home is where the vehicle starts
    p = ports(args.instance)
    iface, group, opts = can_bus_for_instance(args.instance)
    bus = open_bus(iface, group, opts)
    server = _server(args, sc, nav, faults, home, bus)
    loop = asyncio.get_running_loop()
    tmp = Path(tempfile.mkdtemp(prefix=f"uuv-sitl-{args.instance}-"))
    ap = None
    rc = 0
    got: list[int] = []  # the signal that stopped us
    stopping = threading.Event()  # tells the mission runner's thread

    def on_signal(sig: int) -> None:
        if got:  # a second Ctrl-C while stopping: kill at once
            if ap is not None and ap.poll() is None:
                ap.kill()
            os._exit(128 + sig)
        got.append(sig)
        stopping.set()
        server.stop()
        if ap is not None and ap.poll() is None:
            ap.send_signal(sig)  # the autopilot runs in its own process group: it hears it from us, once

    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            loop.add_signal_handler(sig, on_signal, sig)
        except (NotImplementedError, RuntimeError):
            pass
    try:
        await server.start()
        if args.autopilot or args.check is not None:
            ap = subprocess.Popen(
                _autopilot_cmd(args, home, tmp, server),
                stdout=None if not args.quiet or args.check is not None else subprocess.DEVNULL,
                stderr=None if not args.quiet else subprocess.DEVNULL,
                process_group=0,
                preexec_fn=_die_with_parent,
            )
        if not args.quiet:
            _print_banner(args, p, sc, group, opts, server)
        sim = asyncio.create_task(server.run())
        if args.check is not None:  # the check ends itself: its exit status is ours
            rc = await asyncio.to_thread(ap.wait)
            server.stop()
        if args.sysid:
            rc = await _fly_sysid(args, p, server, stopping, nav, ap)
            server.stop()
        if args.auto:
            if mission is None:
                raise ConfigError("--auto needs --mission")
            rc = await _fly_mission(args, p, server, stopping, nav, ap, mission, home, sc.max_time_s)
            server.stop()
        await sim
    finally:
        if ap is not None:
            if ap.poll() is None and not got:
                ap.send_signal(signal.SIGINT)  # the mission is over: stop it (it sends zero RPM)
            try:
                await asyncio.to_thread(ap.wait, 1.5)
            except subprocess.TimeoutExpired:
                ap.kill()
                ap.wait()
        await server.close()
        bus.shutdown()
    return 128 + got[0] if got else rc  # 130 after SIGINT, 143 after SIGTERM


def _server(args, sc, nav, faults, home: Home, bus) -> SitlServer:
    """The simulated vehicle the options describe, its ESCs on ``bus``."""
    p = ports(args.instance)
    pack = PackSpec(capacity_ah=args.battery[0], soc=args.battery[1]) if args.battery else None
    return SitlServer(
        sc,
        bus,
        f"udpout:127.0.0.1:{p['nav']}",
        args.speedup,
        faults=faults,
        lockstep=not args.wall_clock,
        nav=nav,
        pack=pack,
        sensors=sensor_ports_for_instance(args.instance) if args.sensors else None,
        home=home,
        truth_log=args.truth_log,
        clocks=_clocks(args),
        scenario_clock=args.scenario_clock,
        depth_sensor=args.depth_sensor,
    )


def _check_args(args) -> None:
    """ConfigError for a combination of options that cannot run."""
    if (args.auto or args.sysid) and not args.autopilot:
        raise ConfigError("--auto and --sysid need --autopilot")
    if sum(bool(x) for x in (args.auto, args.sysid, args.check is not None)) > 1:
        raise ConfigError("--auto flies the mission, --sysid the identification manoeuvre, --check checks: one of them")
    if args.check is not None and not args.check > 0:
        raise ConfigError("--check: expected a positive number of seconds")
    if args.speedup <= 0 or not math.isfinite(args.speedup):
        raise ConfigError("--speedup: expected a positive number")
    if args.wall_clock and args.speedup != 1.0:
        raise ConfigError("--wall-clock runs the autopilot in real time: it needs --speedup 1")
    if args.battery and not (args.battery[0] > 0 and 0.0 <= args.battery[1] <= 1.0):
        raise ConfigError("--battery: capacity must be > 0 Ah and the charge within 0-1")


def _print_banner(args, p: dict, sc, group: str, opts: dict, server) -> None:
    """Where everything listens, and how each ground station connects."""
    print(
        f"uuv-sitl: instance {args.instance}, scenario {sc.name}, speedup {args.speedup:g}; "
        f"CAN udp_multicast {group}:{opts['port']}; "
        + (
            f"ATTITUDE -> udp 127.0.0.1:{p['nav']}, DVL A50 tcp 127.0.0.1:{server.sensors.dvl_port}, "
            f"GPS NMEA -> udp 127.0.0.1:{server.sensors.gps_port}"
            + (f", Underwater GPS http://127.0.0.1:{server.sensors.ugps_port}" if server.ugps else "")
            if args.sensors
            else f"ODOMETRY -> udp 127.0.0.1:{p['nav']}"
        )
    )
    if args.autopilot:
        qgc = (
            "UDP: it listens on 14550 by default"
            if p["udp"] == 14550
            else f"add a UDP link listening on port {p['udp']} (QGC's default 14550 is instance 0's)"
        )
        print(
            f"  connect QGroundControl: {qgc}, or TCP 127.0.0.1:{p['tcp']}\n"
            f"  MAVProxy: mavproxy.py --master=tcp:127.0.0.1:{p['tcp']}\n"
            f"  MAVSDK:   add_any_connection('tcpout://127.0.0.1:{p['tcp']}')",
            flush=True,
        )


async def _fly_mission(args, p: dict, server, stopping, nav, ap, mission, home: Home, max_time_s: float) -> int:
    """uuv-sitl --auto: the mission flown by a small GCS over the autopilot's TCP port, the summary
    printed; 0 when the mission completed, 1 when it failed."""
    from sitl.ground_station import run_mission

    tty = sys.stdout.isatty()
    last_line = [-math.inf]

    def show(k, n, xt, dist, t):
        if args.quiet:
            return
        text = f"  leg {k} of {n}  xtrack {xt:+7.3f} m  to go {dist:6.1f} m  t {t:6.1f} s "
        if tty:
            print(f"\r{text}", end="", flush=True)
        elif time.monotonic() - last_line[0] >= PROGRESS_EVERY_S:  # piped, or under systemd
            last_line[0] = time.monotonic()
            print(text.strip(), flush=True)

    from autopilot.runtime.signing import load_key

    key = load_key(args.signing_key) if args.signing_key else None
    summary = await asyncio.to_thread(
        run_mission,
        f"tcp:127.0.0.1:{p['tcp']}",
        mission,
        home,
        max_time_s,
        show,
        key=key,
        stop=stopping,
        truth=lambda: server.nav_state()[:2],
        alive=lambda: ap is None or ap.poll() is None,
    )
    if not args.quiet:
        print(
            f"\nuuv-sitl: mission {'complete' if summary.mission_complete else 'FAILED: ' + summary.reason}: "
            f"{summary.items_reached} waypoints, xtrack RMS {summary.xtrack_rms_m:.3f} m max "
            f"{summary.xtrack_max_m:.3f} m, steady {summary.xtrack_ss_m:.3f} m (true position: RMS "
            f"{summary.true_xtrack_rms_m:.3f} m, steady {summary.true_xtrack_ss_m:.3f} m), "
            f"{summary.duration_sim_s:.0f} s sim in {summary.wall_s:.1f} s wall"
        )
    if args.quiet and not summary.mission_complete:
        print(f"uuv-sitl: mission FAILED: {summary.reason}", file=sys.stderr)
    _report(args, summary, server.health.figures(), nav, server.counters, server.health_vert.figures())
    return 0 if summary.mission_complete else 1


async def _fly_sysid(args, p, server, stopping, nav, ap) -> int:
    from autopilot.runtime.signing import load_key
    from sitl.ground_station import run_sysid

    tty = sys.stdout.isatty()

    def show(t, total):
        if not args.quiet and tty:
            print(f"\r  SYSID  t {t:6.1f} s of {total:.0f} s ", end="", flush=True)

    key = load_key(args.signing_key) if args.signing_key else None
    summary = await asyncio.to_thread(
        run_sysid,
        f"tcp:127.0.0.1:{p['tcp']}",
        key=key,
        stop=stopping,
        progress=show,
        alive=lambda: ap is None or ap.poll() is None,
    )
    if not args.quiet:
        print(
            f"\nuuv-sitl: identification manoeuvre {'complete' if summary.complete else 'FAILED: ' + summary.reason}: "
            f"{summary.duration_sim_s:.0f} s sim in {summary.wall_s:.1f} s wall"
        )
    if args.quiet and not summary.complete:
        print(f"uuv-sitl: identification manoeuvre FAILED: {summary.reason}", file=sys.stderr)
    _report(args, summary, server.health.figures(), nav, server.counters, server.health_vert.figures())
    if not args.quiet and args.log_dir:
        print(f"  fit it: uuv-identify {args.log_dir}/control_*.csv")
    return 0 if summary.complete else 1


def _vertical(f) -> dict | None:
    """The vertical thruster's health as its ESC saw the commands (counted as ThrusterHealth's "port")."""
    if f is None:
        return None
    return {
        "reversals_per_min": round(f.reversals_per_min[0], 3),
        "reversals": f.reversals[0],
        "thrust_step_rms_n": round(f.step_rms_n[0], 4),
        "saturation_fraction": round(f.saturation_fraction, 6),
    }


def _report(args, summary, health, nav, counters: dict, vertical=None) -> None:
    """A run's thruster health as the ESCs saw it (printed), and its summary (--summary-json)."""
    if not args.quiet:
        print(
            f"  thrusters (from the SET_RPM frames received): {health.reversals_per_min[0]:.1f} / "
            f"{health.reversals_per_min[1]:.1f} hard reversals per minute (port / stbd), "
            f"{health.saturation_fraction:.1%} of steps at a limit, step RMS "
            f"{max(health.step_rms_n):.2f} N; nav {nav.name}"
        )
        rms = getattr(summary, "depth_rms_m", math.nan)
        if vertical is not None and math.isfinite(rms):
            print(
                f"  depth: RMS {rms:.3f} m from its reference, deepest {summary.depth_max_m:.2f} m; vertical "
                f"thruster {vertical.reversals_per_min[0]:.1f} hard reversals per minute, "
                f"step RMS {vertical.step_rms_n[0]:.2f} N"
            )
    if args.summary_json:
        Path(args.summary_json).write_text(
            json.dumps(
                {
                    **summary.as_dict(),
                    "nav": nav.name,
                    "sensors": bool(args.sensors),
                    "statustexts": summary.statustexts,
                    "thrusters": health.as_dict(),
                    "vertical_thruster": _vertical(vertical),
                    "sitl": dict(counters),
                },
                indent=2,
            )
            + "\n"
        )


def _die_with_parent() -> None:
    """In the autopilot child: SIGTERM when uuv-sitl dies, however it dies (Linux prctl)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


if __name__ == "__main__":
    raise SystemExit(main())
