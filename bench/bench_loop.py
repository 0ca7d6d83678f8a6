"""Control-loop timing of the real uuv-autopilot app at 50 Hz while a GCS loads it.

  python bench/bench_loop.py [--seconds 60] [--uvloop] [--no-load] [--baseline REV]

The app runs with the wall clock, a host-local udp_multicast CAN bus, and -- in another process,
so the CPU figure is the autopilot's own -- emulated ESCs and ODOMETRY at 50 Hz on its nav
link; unless --no-load a pymavlink GCS in a third process uploads a 100-item mission and lists
all parameters in a loop. Prints the lateness of each tick after its deadline (mean, p99, max),
overruns, and the autopilot process's CPU use. ``--sleep spin`` uses the old millisecond sleep
plus a 1.5 ms spin instead of the timerfd. Targets: p99 <= 1 ms under --rt-priority, <= 2 ms on
the default scheduler, no overrun; idle CPU <= 4 % of one core (--no-load).
"""

from __future__ import annotations

import argparse
import asyncio
import resource
import struct
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

same_run.use_code()
sys.path.insert(0, str(ROOT / "tests" / "runtime"))

import can  # noqa: E402
from helpers import HOME, free_port, gcs, hello, upload, wait  # noqa: E402

from autopilot.config import SPECS  # noqa: E402
from autopilot.runtime.app import Autopilot  # noqa: E402
from autopilot.runtime.loop import WallClock  # noqa: E402
from autopilot.runtime.settings import load_app_config, with_overrides  # noqa: E402
from drivers.nav import odometry_message  # noqa: E402


def gcs_load(url: str, seconds: float) -> None:
    """The GCS, in its own process: upload a 100-item mission and list all parameters, in a loop."""
    conn = gcs(url)
    hello(conn)
    pts = [HOME.to_latlon(5.0 * k, 0.0) for k in range(1, 101)]
    uploads = lists = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if upload(conn, pts) is not None:
            uploads += 1
        conn.mav.param_request_list_send(1, 1)
        seen = 0
        while seen < len(SPECS) and wait(conn, "PARAM_VALUE", 1.0) is not None:
            seen += 1
        lists += 1
    print(f"{uploads} {lists}", flush=True)
    conn.close()


def peripherals(nav_port: int, can_port: int, seconds: float) -> None:
    """The vehicle's other side, in its own process: ODOMETRY at 50 Hz, ESCs answering SET_RPM."""
    from pymavlink import mavutil

    link = mavutil.mavlink_connection(f"udpout:127.0.0.1:{nav_port}", source_system=1, source_component=197)
    escs = can.Bus(interface="udp_multicast", channel=CAN_GROUP, port=can_port, hop_limit=0)
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < seconds:
        link.mav.send(odometry_message(k * 0.02, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
        while (m := escs.recv(timeout=0.0)) is not None:
            if m.arbitration_id >> 8 == 3:
                escs.send(
                    can.Message(
                        arbitration_id=(9 << 8) | (m.arbitration_id & 0xFF),
                        is_extended_id=True,
                        data=struct.pack(">ihh", 0, 0, 0),
                    )
                )
        k += 1
        time.sleep(max(0.0, t0 + k * 0.02 - time.monotonic()))
    escs.shutdown()


CAN_GROUP = "239.74.163.2"


def app_config(tmp: Path, tcp: int, nav: int, can_port: int, rt_priority: int):
    """The app's config for a bench on loopback: GCS on TCP, nav on UDP, CAN on udp_multicast
    (host-local), state and logs in ``tmp``; under SCHED_FIFO at ``rt_priority`` if not 0 (said)."""
    cfg = with_overrides(
        load_app_config(),
        gcs=(f"tcpin:127.0.0.1:{tcp}",),
        nav=f"udpin:127.0.0.1:{nav}",
        can_interface="udp_multicast",
        can_channel=CAN_GROUP,
        can_options={"port": can_port, "hop_limit": 0},
        state_dir=tmp / "state",
        log_dir=tmp / "logs",
        rt_priority=rt_priority,
    )
    if rt_priority:
        from autopilot.runtime.realtime import use_fifo

        why_not = use_fifo(rt_priority)
        print(f"SCHED_FIFO {rt_priority}: {'on' if not why_not else 'not available (' + why_not + ')'}")
    return cfg


async def run(args) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="bench-loop-"))
    tcp, nav, can_port = free_port(1), free_port(), free_port()
    cfg = app_config(tmp, tcp, nav, can_port, args.rt_priority)
    clock = WallClock(precise="spin" if args.sleep == "spin" else "timerfd", timer_spin_s=args.timer_spin)
    app = Autopilot(cfg, clock)
    others = await asyncio.create_subprocess_exec(
        sys.executable, __file__, "--peripherals", str(nav), str(can_port), str(args.seconds + 60.0)
    )
    await app.start()

    proc = None
    if not args.no_load:
        proc = await asyncio.create_subprocess_exec(
            sys.executable,
            __file__,
            "--gcs-load",
            f"tcp:127.0.0.1:{tcp}",
            str(args.seconds + 2.0),
            stdout=asyncio.subprocess.PIPE,
        )
    await asyncio.sleep(1.0)  # settle
    app.loop.lateness.clear()
    st0 = app.loop.stats.ticks, app.loop.stats.overruns
    ru0, w0, th0 = resource.getrusage(resource.RUSAGE_SELF), time.monotonic(), time.thread_time()
    loop_task = asyncio.create_task(app.loop.run())
    await asyncio.sleep(args.seconds)
    app.loop.stop()
    await loop_task
    ru1, w1, th1 = resource.getrusage(resource.RUSAGE_SELF), time.monotonic(), time.thread_time()
    counts = {"uploads": 0, "param_lists": 0}
    if proc is not None:
        out, _ = await proc.communicate()
        u, p_ = (out.decode().split() + ["0", "0"])[:2]
        counts = {"uploads": int(u), "param_lists": int(p_)}
    await app.close()
    if others.returncode is None:
        try:
            others.terminate()
        except ProcessLookupError:
            pass
    await others.wait()
    lat = sorted(app.loop.lateness)
    cpu = (ru1.ru_utime + ru1.ru_stime - ru0.ru_utime - ru0.ru_stime) / (w1 - w0)
    target = 1.0 if args.rt_priority else 2.0
    p99 = same_run.figure("lateness p99", lat[int(0.99 * (len(lat) - 1))] * 1e3, "ms", target=target)
    same_run.figure("lateness mean", 1e3 * sum(lat) / len(lat), "ms")
    same_run.figure("lateness max", lat[-1] * 1e3, "ms")
    ticks, overruns = app.loop.stats.ticks - st0[0], app.loop.stats.overruns - st0[1]
    same_run.figure("overruns", overruns, "")
    same_run.figure("autopilot CPU", 100 * cpu, "% of a core", target=4.0 if args.no_load else None)
    load = "none" if args.no_load else f"{counts['uploads']} mission uploads, {counts['param_lists']} param lists"
    print(
        f"event loop: {'uvloop' if args.uvloop else 'asyncio'}; sleep {clock.method}; {args.seconds:g} s; "
        f"GCS load: {load}"
    )
    print(f"ticks {ticks} (expected {args.seconds * 50:.0f}), overruns {overruns}")
    print(
        f"lateness after deadline: mean {1e3 * sum(lat) / len(lat):.3f} ms, p99 {p99:.3f} ms "
        f"(target <= {target:g} ms: {'OK' if p99 <= target else 'MISS'}), max {lat[-1] * 1e3:.3f} ms"
    )
    idle = "idle, target <= 4 %: " + ("OK" if cpu <= 0.04 else "MISS") if args.no_load else "under GCS load"
    user = (ru1.ru_utime - ru0.ru_utime) / (w1 - w0)
    print(
        f"CPU of the autopilot process (ESCs, nav and GCS are other processes): {100 * cpu:.1f} % of one core ({idle}; "
        f"user {100 * user:.1f} %, kernel {100 * (cpu - user):.1f} %); "
        f"of it the event loop's thread {100 * (th1 - th0) / (w1 - w0):.1f} %, the rest its other threads (mission "
        "writes, CAN)"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--uvloop", action="store_true")
    ap.add_argument("--no-load", action="store_true")
    ap.add_argument("--rt-priority", type=int, default=0, help="run the app under SCHED_FIFO at this priority")
    ap.add_argument("--sleep", choices=("timerfd", "spin"), default="timerfd")
    ap.add_argument(
        "--timer-spin", type=float, default=0.0003, help="with timerfd: wake this early and yield the rest (s)"
    )
    ap.add_argument("--gcs-load", nargs=2, metavar=("URL", "SECONDS"), help=argparse.SUPPRESS)
    ap.add_argument("--peripherals", nargs=3, metavar=("NAV", "CAN", "SECONDS"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.peripherals:
        peripherals(int(args.peripherals[0]), int(args.peripherals[1]), float(args.peripherals[2]))
        return 0
    if args.gcs_load:
        gcs_load(args.gcs_load[0], float(args.gcs_load[1]))
        return 0
    if args.uvloop:
        import uvloop

        uvloop.install()
    asyncio.run(run(args))
    return 0


if __name__ == "__main__":
    same_run.main(main)
