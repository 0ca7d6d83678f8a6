"""``uuv-autopilot``: the vehicle process (asyncio runtime, CAN thrusters, nav input, GCS links)."""

from __future__ import annotations

import argparse
import asyncio
import logging
import os
import signal
import sys
from pathlib import Path

from autopilot.config import ConfigError
from autopilot.core.mission.files import MissionFileError

LOG = logging.getLogger("uuv-autopilot")


CHECK_S = 10.0  # --check's default listening time (s)


def add_check_option(p: argparse.ArgumentParser, help: str) -> None:
    """--check [SECONDS]: the bring-up check (runtime.bringup), here or through uuv-sitl."""
    p.add_argument("--check", nargs="?", const=CHECK_S, type=float, metavar="SECONDS", help=help)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="uuv-autopilot", description=__doc__)
    p.add_argument(
        "--config",
        action="append",
        metavar="FILE",
        help="YAML configuration over config/autopilot.yaml; repeat it to lay files over each other in order "
        "(a vehicle's file, then uuv-tune's parameters: a later file wins a value)",
    )
    p.add_argument(
        "--show-config", action="store_true", help="print every value the files set and which file set it, then exit"
    )
    p.add_argument(
        "--gcs",
        action="append",
        metavar="URL",
        help="GCS link, pymavlink style (repeatable; replaces the config's list). "
        "Default udpout:127.0.0.1:14550 and tcpin:127.0.0.1:5760; append ,ro for read-only",
    )
    p.add_argument("--nav", metavar="URL", help="navigation (ODOMETRY) link, default udpin:127.0.0.1:14660")
    p.add_argument(
        "--can",
        metavar="INTERFACE:CHANNEL",
        help="python-can bus, e.g. socketcan:can0, virtual:test, udp_multicast:239.74.163.2",
    )
    p.add_argument("--mission", metavar="FILE", help="load this mission (.plan or .waypoints) at start-up")
    add_check_option(
        p,
        "bring-up check: open every configured device, listen SECONDS (default 10) without arming or "
        "thrust, print what arrived with a verdict and a fix for each, exit 1 if the vehicle would refuse to arm",
    )
    p.add_argument("--signing-key", metavar="KEY|FILE", help="MAVLink 2 signing key: 64 hex characters or a file")
    p.add_argument("--log-dir", metavar="DIR", help="control log and .tlog directory")
    p.add_argument("--state-dir", metavar="DIR", help="persisted mission and parameters")
    p.add_argument("--uvloop", action="store_true", help="run on uvloop if installed")
    p.add_argument(
        "--rt-priority",
        type=int,
        metavar="N",
        help="run under SCHED_FIFO at priority N (1-99; 0 = the OS default; overrides loop.rt_priority)",
    )
    p.add_argument(
        "--sim-clock",
        action="store_true",
        help="SITL: run the control loop on the simulator's clock (ODOMETRY/SYSTEM_TIME time stamps)",
    )
    p.add_argument(
        "--write-service",
        metavar="PATH|-",
        help="write a systemd unit for this installation (its real path) to PATH and exit; see docs/vehicle.md",
    )
    p.add_argument("--service-user", default="uuv", metavar="USER", help="with --write-service: the unit's User=")
    p.add_argument(
        "--service-can",
        default="can0:500000",
        metavar="IFACE:BITRATE",
        help="with --write-service: the CAN interface the unit brings up (default can0:500000)",
    )
    p.add_argument("-v", "--verbose", action="store_true")
    return p


def write_service(dest: str, user: str, can_spec: str) -> int:
    """The shipped unit (config/systemd) with this installation's uuv-autopilot in ExecStart."""
    import re
    import shutil

    from autopilot.resources import config_file

    iface, _, bitrate = can_spec.partition(":")
    if not re.fullmatch(r"[A-Za-z0-9_.-]{1,15}", iface) or not (bitrate or "500000").isdigit():
        raise ConfigError(f"--service-can {can_spec!r}: expected IFACE:BITRATE, e.g. can0:500000")
    if not re.fullmatch(r"[a-z_][a-z0-9_-]{0,31}", user):
        raise ConfigError(f"--service-user {user!r}: not a valid user name")
    exe = shutil.which("uuv-autopilot", path=os.path.dirname(sys.executable)) or shutil.which("uuv-autopilot")
    exe = os.path.abspath(exe) if exe else f"{os.path.abspath(sys.executable)} -m autopilot.runtime.cli"
    text = config_file("systemd", "uuv-autopilot.service").read_text()
    text = (
        text.replace("@EXEC@", exe)
        .replace("@USER@", user)
        .replace("@CAN@", iface)
        .replace("@BITRATE@", bitrate or "500000")
    )
    if dest == "-":
        sys.stdout.write(text)
    else:
        try:
            Path(dest).write_text(text)
        except OSError as exc:
            raise ConfigError(f"--write-service {dest}: cannot write ({exc.strerror or exc})") from None
        print(
            f"uuv-autopilot: wrote {dest} (ExecStart={exe}); install it with "
            f"`sudo cp {dest} /etc/systemd/system/ && sudo systemctl daemon-reload`"
        )
    return 0


def make_config(args):
    from pathlib import Path

    from autopilot.runtime.settings import load_app_config, with_overrides

    cfg = load_app_config(args.config)
    can_if = can_ch = None
    if args.can:
        can_if, sep, can_ch = args.can.partition(":")
        if not sep or not can_if or not can_ch:
            raise ConfigError(f"--can {args.can!r}: expected INTERFACE:CHANNEL, e.g. socketcan:can0")
    from autopilot.runtime.links import LinkSpec

    if args.rt_priority is not None and not 0 <= args.rt_priority <= 99:
        raise ConfigError(f"--rt-priority {args.rt_priority}: expected 0 (the OS default) to 99")
    for u in (args.gcs or []) + ([args.nav] if args.nav else []):
        LinkSpec.parse(u)
    return with_overrides(
        cfg,
        gcs=tuple(args.gcs) if args.gcs else None,
        nav=args.nav,
        can_interface=can_if,
        can_channel=can_ch,
        signing_key=args.signing_key,
        rt_priority=args.rt_priority,
        log_dir=Path(args.log_dir) if args.log_dir else None,
        state_dir=Path(args.state_dir) if args.state_dir else None,
    )


def navigation_line(cfg) -> str:
    """What navigates the vehicle, as configured: ODOMETRY from an external estimator, or the
    onboard estimator on the sensors named (their addresses), the depth's source, the origin."""
    origin = f"origin {cfg.origin.lat_deg:.6f}, {cfg.origin.lon_deg:.6f}"
    depth = (
        cfg.depth.source if cfg.depth.source != "mavlink" else f"SCALED_PRESSURE{cfg.depth.instance} on the nav link"
    )
    if cfg.nav_source != "sensors":
        return f"  navigation: ODOMETRY on {cfg.nav}; depth {depth}; {origin}"
    s = cfg.sensors
    parts = [f"AHRS (ATTITUDE) on {cfg.nav}", f"DVL {s.dvl_host}:{s.dvl_port}"]
    parts += [f"GPS {s.gps_link}"] if s.gps_link else []
    parts += [f"Underwater GPS {s.ugps_url}"] if s.ugps_url else []
    parts += [f"USBL {s.usbl_link}"] if s.usbl_link else []
    return f"  navigation: the onboard estimator on {', '.join(parts)}; depth {depth}; {origin}"


def config_sources(cfg, limit: int | None = 6) -> list[str]:
    """Per file, the values it set (dotted keys; at most ``limit`` named, None: all)."""
    by: dict[str, list[str]] = {}
    for key, f in cfg.set_by:
        by.setdefault(f, []).append(key)
    out = []
    for f, keys in by.items():
        named = keys if limit is None or len(keys) <= limit else keys[:limit] + [f"and {len(keys) - limit} more"]
        out.append(f"  {f} sets {len(keys)}: {', '.join(named)}")
    return out


def report(cfg, mission_file) -> str:
    lines = [
        f"uuv-autopilot: config {cfg.source}",
        *(config_sources(cfg) if len({f for _, f in cfg.set_by}) > 1 else []),
        f"  system {cfg.sysid} component {cfg.compid}; GCS links: {', '.join(cfg.gcs)}",
        navigation_line(cfg),
        f"  thrusters: CAN {cfg.can_interface}:{cfg.can_channel}",
        f"  loop {cfg.rate_hz:g} Hz{f' at SCHED_FIFO {cfg.rt_priority}' if cfg.rt_priority else ''}; logs in "
        f"{cfg.log_dir}; state in {cfg.state_dir}" + ("; MAVLink signing on" if cfg.signing_key else ""),
    ]
    if mission_file:
        lines.append(f"  mission file: {mission_file}")
    return "\n".join(lines)


async def _amain(cfg, args, clock=None) -> int:
    from autopilot.runtime.app import Autopilot
    from autopilot.runtime.loop import WallClock

    if clock is None:
        from autopilot.runtime.loop import SimClock

        clock = SimClock() if args.sim_clock else WallClock()
    app = Autopilot(cfg, clock, mission_file=args.mission)
    loop = asyncio.get_running_loop()
    got: list[int] = []

    def on_signal(sig: int) -> None:
        if got:  # a second Ctrl-C while stopping: go now
            os._exit(128 + sig)
        got.append(sig)
        app.stop()  # the loop ends even if its clock stopped moving; close() sends zero RPM

    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            loop.add_signal_handler(sig, on_signal, sig)
        except (NotImplementedError, RuntimeError):
            pass
    print(report(cfg, args.mission), flush=True)
    if args.check is not None:
        return await _check(app, args.check)
    await app.run()
    st = app.loop.stats
    print(f"uuv-autopilot: stopped after {st.ticks} ticks, {st.overruns} overruns; thrusters at zero", flush=True)
    return 128 + got[0] if got else 0  # 130 after SIGINT, 143 after SIGTERM, as a shell reports them


async def _check(app, seconds: float) -> int:
    """The bring-up check (runtime.bringup): the vehicle as it runs, locked (no arming, no motor
    test: zero RPM every tick), for ``seconds``; the table; 1 when it would refuse to arm."""
    from autopilot.runtime.bringup import BringUp, table

    app.vehicle.vehicle.locked = "uuv-autopilot --check is running"
    run = asyncio.ensure_future(app.run())
    await asyncio.sleep(min(2.0, seconds / 4))  # links up, first samples in
    window = BringUp(app)
    await asyncio.sleep(seconds)
    rows, failures = window.rows(app), list(app.vehicle.prearm_failures)
    app.stop()
    await run
    print(table(rows, failures), flush=True)
    return 1 if failures else 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.write_service:
        try:
            return write_service(args.write_service, args.service_user, args.service_can)
        except ConfigError as exc:
            print(f"uuv-autopilot: error: {exc}", file=sys.stderr)
            return 2
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )
    try:
        cfg = make_config(args)
        if args.show_config:
            print("\n".join([f"uuv-autopilot: config {cfg.source}", *config_sources(cfg, None)]))
            for key, f in cfg.set_by:
                print(f"  {key}: {f}")
            return 0
        from autopilot.runtime.realtime import use_fifo
        from autopilot.runtime.settings import with_overrides

        why_not = use_fifo(cfg.rt_priority)  # before asyncio starts threads: they inherit it
        if why_not:
            print(f"uuv-autopilot: warning: {why_not}; running on the default scheduler", file=sys.stderr)
            cfg = with_overrides(cfg, rt_priority=0)
        if args.uvloop:
            try:
                import uvloop

                uvloop.install()
            except ImportError:
                print("uuv-autopilot: --uvloop: uvloop is not installed; using asyncio's loop", file=sys.stderr)
        return asyncio.run(_amain(cfg, args))
    except (ConfigError, MissionFileError) as exc:
        print(f"uuv-autopilot: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
