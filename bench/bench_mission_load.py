"""Loop jitter on the wall clock while SITL flies the paper mission and GCS links flood the vehicle.

  python bench/bench_mission_load.py [--links 2] [--rt-priority N] [--uvloop] [--no-load] [--trace]
      [--baseline REV]

``uuv-sitl --autopilot --wall-clock`` (SITL free-running at 1x, the autopilot on its own clock,
as on the vehicle), the paper mission flown by the --auto runner, and each of ``--links`` extra
TCP links flooded by its own process (parameter list, mission list, REQUEST_MESSAGE and
PARAM_REQUEST_READ, ~3 400 requests/s each). Prints from the autopilot's control log the
lateness of each tick after its deadline (p50, p99, max) and overruns, the flood's rate, the
heartbeat gaps each flooding GCS saw, and the mission's outcome. Targets (runtime issue):
p99 <= 1 ms, no overrun; the mission completes; heartbeats at 1 Hz.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

CODE = same_run.use_code()  # the code under test (cwd of its -m children)
os.environ.setdefault("MAVLINK20", "1")

INSTANCE = 40
TCP = 5760 + 10 * INSTANCE


def flood(port: int, seconds: float) -> None:
    """One flooding GCS (run as its own process): prints requests sent and heartbeat times."""
    sys.path.insert(0, str(ROOT / "tests" / "e2e"))
    from test_load import flood_round, mavutil  # the load test's flood, so the two measure the same thing

    conn = mavutil.mavlink_connection(
        f"tcp:127.0.0.1:{port}", source_system=200, source_component=190, dialect="common", autoreconnect=True
    )
    sent, beats = 0, []
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < seconds:
            sent += flood_round(conn, beats)
            time.sleep(0.02)
    except (KeyboardInterrupt, OSError):  # stopped by the parent, or the vehicle went away
        pass
    print(json.dumps({"sent": sent, "seconds": time.monotonic() - t0, "beats": beats}), flush=True)


def wait_port(port: int, timeout_s: float = 60.0) -> None:
    import socket

    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
            return
        except OSError:
            time.sleep(0.5)
    raise SystemExit(f"no autopilot on tcp 127.0.0.1:{port}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--links", type=int, default=2, help="flooding GCS links (default 2)")
    ap.add_argument("--uvloop", action="store_true", help="run the autopilot on uvloop")
    ap.add_argument("--no-load", action="store_true", help="no flood: the baseline")
    ap.add_argument(
        "--nice-load",
        type=int,
        default=0,
        metavar="N",
        help="run the flooding GCS processes at nice N (they share this machine's cores with the autopilot)",
    )
    ap.add_argument(
        "--rt-priority",
        type=int,
        default=0,
        metavar="N",
        help="run the autopilot under SCHED_FIFO at N, as the vehicle's systemd unit does (default 0: not)",
    )
    ap.add_argument(
        "--trace",
        action="store_true",
        help="time every event-loop callback and epoll wait in the autopilot (bench/trace/) and print "
        "where the late ticks' time went (bench/trace_lateness.py)",
    )
    ap.add_argument("--flood-child", type=int, metavar="PORT", help=argparse.SUPPRESS)
    ap.add_argument("--seconds", type=float, default=0.0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.flood_child:
        flood(args.flood_child, args.seconds)
        return 0
    tmp = Path(tempfile.mkdtemp(prefix="bench-mission-load-"))
    links = 0 if args.no_load else args.links
    extra = []
    for k in range(1, links + 1):
        extra += ["--gcs", f"tcpin:127.0.0.1:{TCP + k}"]
    summary = tmp / "summary.json"
    env = dict(os.environ)
    if args.trace:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(ROOT / "bench" / "trace")] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
        )
        env["UUV_TRACE_DIR"] = str(tmp)
    sitl = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--auto",
            "--wall-clock",
            "--instance",
            str(INSTANCE),
            "--mission",
            str(ROOT / "config" / "missions" / "paper.plan"),
            "--summary-json",
            str(summary),
            "--state-dir",
            str(tmp / "state"),
            "--log-dir",
            str(tmp / "logs"),
            "--quiet",
            *(["--uvloop"] if args.uvloop else []),
            "--rt-priority",
            str(args.rt_priority),
            *extra,
        ],
        cwd=CODE,
        env=env,
    )
    floods = []
    try:
        wait_port(TCP)
        t0 = time.monotonic()
        floods = [
            subprocess.Popen(
                [sys.executable, __file__, "--flood-child", str(TCP + k), "--seconds", "100000"],
                stdout=subprocess.PIPE,
                text=True,
                preexec_fn=lambda: os.nice(args.nice_load),
            )
            for k in range(1, links + 1)
        ]
        rc = sitl.wait()
        wall = time.monotonic() - t0
    finally:
        for f in floods:
            f.send_signal(signal.SIGINT)
        if sitl.poll() is None:
            sitl.send_signal(signal.SIGINT)
            sitl.wait(30)
    stats = [
        json.loads(([ln for ln in f.communicate(timeout=30)[0].splitlines() if ln.startswith("{")] or ["{}"])[-1])
        for f in floods
    ]  # pymavlink prints its own lines too
    outcome = json.loads(summary.read_text()) if summary.exists() else {"mission_complete": False, "reason": f"rc {rc}"}
    late, over = [], 0
    for f in sorted(glob.glob(str(tmp / "logs" / "control_*.csv"))):
        log = np.genfromtxt(f, delimiter=",", names=True, usecols=(7, 8, 22, 24), dtype=None, encoding="ascii")
        armed = log["armed"] == 1
        late.append(log["loop_late_ms"][armed])
        over = max(over, int(np.max(log["overruns"])))
    late = np.concatenate(late) if late else np.array([np.nan])
    same_run.figure("tick lateness p50", np.percentile(late, 50), "ms")
    same_run.figure("tick lateness p99", np.percentile(late, 99), "ms", target=1.0)
    same_run.figure("tick lateness max", np.max(late), "ms")
    same_run.figure("overruns", over, "")
    print(
        f"mission-load: paper mission in SITL at 1x, autopilot on the wall clock{' (uvloop)' if args.uvloop else ''}"
        f"{f' at SCHED_FIFO {args.rt_priority}' if args.rt_priority else ' on the default scheduler'}, "
        f"{links} flooding link(s) at nice {args.nice_load}, {wall:.0f} s wall, {os.cpu_count()} CPUs"
    )
    print(
        f"mission: {'complete' if outcome.get('mission_complete') else 'NOT complete: ' + str(outcome.get('reason'))}; "
        f"xtrack RMS {outcome.get('xtrack_rms_m')} m"
    )
    print(
        f"tick lateness while armed ({late.size} ticks): p50 {np.percentile(late, 50):.3f} ms, "
        f"p99 {np.percentile(late, 99):.3f} ms, max {np.max(late):.3f} ms; overruns {over}  (target p99 <= 1 ms)"
    )
    for k, st in enumerate(stats, 1):
        gaps = np.diff(st.get("beats", []))
        print(
            f"flood link {k}: {st.get('sent', 0) / max(st.get('seconds', 1), 1e-9):.0f} requests/s; heartbeats "
            f"{len(st.get('beats', []))}, max gap {np.max(gaps) if gaps.size else float('nan'):.2f} s"
        )
    if args.trace:
        for trace in glob.glob(str(tmp / "trace-*.npz")):
            for log in sorted(glob.glob(str(tmp / "logs" / "control_*.csv"))):
                subprocess.run([sys.executable, str(ROOT / "bench" / "trace_lateness.py"), trace, log], check=False)
    return 0 if outcome.get("mission_complete") else 1


if __name__ == "__main__":
    same_run.main(main)
