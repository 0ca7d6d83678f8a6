"""Soak: SITL missions back to back for a given time, with random currents and faults.

  python bench/soak.py [--minutes 10] [--speedup 20] [--seed 1] [--baseline REV]

One long-lived uuv-sitl --autopilot (so memory growth is the autopilot's over the whole soak),
a current that steps to a random speed (0-0.5 m/s) and direction every ~200 s of sim time, and
navigation dropouts of 1-3 s every ~300 s. A pymavlink GCS arms and starts the paper mission,
waits for it to complete, and starts it again; after a failsafe (nav dropout -> HOLD) it
re-arms and restarts. Prints missions completed, failsafes survived, the autopilot's RSS at
start and end, and from its control logs the share of ticks exactly 20 ms of sim time apart.
"""

from __future__ import annotations

import argparse
import glob
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

same_run.use_code()
os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

mavutil.set_dialect("common")
M = mavutil.mavlink


def rss_kib(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        pass
    return -1


def child_pid(parent: int) -> int | None:
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text().split()
                if int(stat[3]) == parent and b"autopilot.runtime.cli" in (p / "cmdline").read_bytes():
                    return int(p.name)
            except (OSError, IndexError, ValueError):
                continue
    return None


def soak_scenario(rng: random.Random, sim_total_s: float, path: Path) -> tuple[Path, int]:
    """The calm scenario with a current that steps to a new random speed (0-0.5 m/s) and
    direction every 150-250 s, and a 1-3 s navigation dropout every 250-350 s (sim time)."""
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "calm.yaml").read_text())
    currents, t = [], 50.0
    while t < sim_total_s:
        nxt = t + rng.uniform(150, 250)
        currents.append(
            {
                "speed_ms": round(rng.uniform(0, 0.5), 2),
                "direction_deg": round(rng.uniform(0, 360)),
                "start_s": round(t),
                "end_s": round(nxt),
            }
        )
        t = nxt
    drops, t = [], 120.0
    while t < sim_total_s:
        drops.append([round(t), round(rng.uniform(1, 3), 1)])
        t += rng.uniform(250, 350)
    sc.update(
        name="soak",
        description="soak: random current steps and nav dropouts",
        max_time_s=sim_total_s,
        environment={"current": currents},
        faults={"nav_dropout": drops},
    )
    path.write_text(yaml.safe_dump(sc, sort_keys=False))
    return path, len(drops)


def wait_for_autopilot(sitl: subprocess.Popen, port: int, timeout_s: float = 60.0):
    """The autopilot's TCP link and pid, once it listens (start-up takes seconds on a loaded machine)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if sitl.poll() is not None:
            raise SystemExit(f"soak: uuv-sitl exited with {sitl.returncode} before the autopilot came up")
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
        except OSError:
            time.sleep(0.5)
            continue
        conn = mavutil.mavlink_connection(
            f"tcp:127.0.0.1:{port}", source_system=255, source_component=190, dialect="common", autoreconnect=True
        )
        return conn, child_pid(sitl.pid)
    raise SystemExit(f"soak: no autopilot on tcp 127.0.0.1:{port} after {timeout_s:g} s")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--speedup", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--instance", type=int, default=30)
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    sim_total = args.minutes * 60 * args.speedup
    tmp = Path(tempfile.mkdtemp(prefix="soak-"))
    scenario, drops = soak_scenario(rng, sim_total, tmp / "soak-scenario.yaml")
    port = 5760 + 10 * args.instance
    sitl = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--instance",
            str(args.instance),
            "--mission",
            str(ROOT / "config" / "missions" / "paper.plan"),
            "--speedup",
            str(args.speedup),
            "--scenario",
            str(scenario),
            "--state-dir",
            str(tmp / "state"),
            "--log-dir",
            str(tmp / "logs"),
            "--quiet",
        ]
    )
    completed = failsafes = 0
    rss = []
    try:
        conn, pid = wait_for_autopilot(sitl, port)
        end = time.monotonic() + args.minutes * 60
        last_beat = last_rss = last_try = 0.0
        need_start, resume = True, False
        while time.monotonic() < end:
            now = time.monotonic()
            if now - last_beat > 0.5:
                conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                last_beat = now
            if pid and now - last_rss > 10:
                rss.append(rss_kib(pid))
                last_rss = now
            if need_start and now - last_try > 1.0:  # retry once a second until accepted
                last_try = now
                conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
                if resume:  # after a failsafe: AUTO again, from the item it was on
                    conn.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 3, 0, 0, 0, 0, 0)
                else:
                    conn.mav.command_long_send(1, 1, M.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
            msg = conn.recv_match(type=["STATUSTEXT", "COMMAND_ACK"], blocking=True, timeout=0.5)
            if msg is None:
                continue
            if msg.get_type() == "COMMAND_ACK" and msg.command in (M.MAV_CMD_MISSION_START, M.MAV_CMD_DO_SET_MODE):
                need_start = msg.result != M.MAV_RESULT_ACCEPTED
            elif msg.get_type() == "STATUSTEXT":
                if "mission complete" in msg.text:
                    completed += 1
                    need_start, resume = True, False
                elif msg.text.startswith("Failsafe:"):
                    failsafes += 1
                    need_start, resume = True, True
        conn.close()
    finally:
        sitl.send_signal(signal.SIGINT)
        try:
            sitl.wait(30)
        except subprocess.TimeoutExpired:
            sitl.kill()
    held, late = [], []
    for f in sorted(glob.glob(str(tmp / "logs" / "control_*.csv"))):
        log = np.genfromtxt(f, delimiter=",", names=True, usecols=(0, 22))
        tt = log["t"][np.isfinite(log["t"])]
        held.append(np.abs(np.diff(tt) - 0.02) < 1e-6)
        late.append(log["loop_late_ms"][np.isfinite(log["loop_late_ms"])])
    held_share = float(np.mean(np.concatenate(held))) if held else float("nan")
    late = np.concatenate(late) if late else np.array([np.nan])
    same_run.figure("missions completed", completed, "", "higher")
    same_run.figure("failsafes survived", failsafes, "", "higher")
    same_run.figure("ticks 20 ms of sim time apart", 100 * held_share, "%", "higher")
    same_run.figure("ticks started late", int(np.sum(late > 1e-3)), "")
    if rss:
        same_run.figure("autopilot RSS, second-half growth", (rss[-1] - rss[len(rss) // 2]) / 1024, "MiB")
    print(f"soak: {args.minutes:g} min wall at {args.speedup:g}x ({sim_total:.0f} s sim planned), seed {args.seed}")
    print(
        f"missions completed: {completed}; failsafes survived (mission restarted after): {failsafes} "
        f"of {drops} nav dropouts scheduled"
    )
    if rss:
        half = rss[len(rss) // 2]
        print(
            f"autopilot RSS: start {rss[0] / 1024:.1f} MiB, half-way {half / 1024:.1f} MiB, end {rss[-1] / 1024:.1f} "
            "MiB "
            f"(second-half growth {(rss[-1] - half) / 1024:+.1f} MiB; {len(rss)} samples, every 10 s)"
        )
    print(
        f"control ticks exactly 20 ms of sim time apart: {held_share:.2%}; ticks started late: "
        f"{int(np.sum(late > 1e-3))} "
        f"of {late.size}, max {np.nanmax(late):.2f} ms (sim time: how far behind its deadline a tick started)"
    )
    return 0


if __name__ == "__main__":
    same_run.main(main)
