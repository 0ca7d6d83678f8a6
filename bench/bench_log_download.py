"""Log download by a real ground station while the real uuv-autopilot app flies its 50 Hz loop:
what a bulk transfer costs the control loop, against the same run's idle loop.

  python bench/bench_log_download.py [--client mavproxy|mavsdk] [--mb 5] [--busy 1] [--rt-priority 50]
      [--baseline REV]

A tlog of ``--mb`` MB is put in the app's log directory; the app runs in this process on the wall
clock with ODOMETRY and emulated ESCs in another (bench_loop's peripherals); the client (MAVProxy
over TCP, or MAVSDK's LogFiles plugin over UDP, each in its own process) connects, then the loop
is measured ``--idle-s`` with the GCS connected and idle, then while the client lists the logs and
downloads that tlog. ``--busy N`` keeps N other processes spinning (the other core busy). Prints
the transfer figure, whether the file came back byte for byte, and the loop's lateness p99 and
overruns idle and during the download. Targets: >= 200 kB/s, byte for byte, p99 during the
download within 1 ms of the idle p99, no overrun.
"""

from __future__ import annotations

import argparse
import asyncio
import math
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

same_run.use_code()
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "tests" / "runtime"))

from bench_loop import app_config  # noqa: E402
from helpers import free_port  # noqa: E402

from autopilot.runtime.app import Autopilot  # noqa: E402
from autopilot.runtime.loop import WallClock  # noqa: E402
from autopilot.runtime.settings import with_overrides  # noqa: E402


def write_tlog(directory: Path, mb: float) -> Path:
    from pymavlink.dialects.v20 import common as m

    from autopilot.runtime.tlog import TlogWriter

    w = TlogWriter(directory, max_bytes=1 << 40)
    mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
    frame = bytes(m.MAVLink_attitude_message(0, 0.1, 0.2, 0.3, 0, 0, 0).pack(mav))
    for i in range(int(mb * 1e6 / (len(frame) + 8))):
        w.write(frame, 1.7e9 + i * 0.02)
    w.close()
    (f,) = directory.glob("*.tlog")
    old = time.time() - 3600.0  # older than the app's own logs: log 1
    import os

    os.utime(f, (old, old))
    return f


async def mavproxy(tcp: int, cwd: Path, connected) -> tuple[str, float]:
    exe = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent)) or shutil.which("mavproxy.py")
    p = await asyncio.create_subprocess_exec(
        exe,
        f"--master=tcp:127.0.0.1:{tcp}",
        "--source-system=250",
        cwd=cwd,
        stdin=asyncio.subprocess.PIPE,
        stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.STDOUT,
    )

    async def until(pattern: str, timeout: float) -> str:
        rx = re.compile(pattern)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            line = (await asyncio.wait_for(p.stdout.readline(), end - time.monotonic())).decode(errors="replace")
            if rx.search(line):
                return line.strip()
        raise TimeoutError(pattern)

    try:
        await until(r"online system 1", 30.0)
        await until(r"Received \d+ parameters", 60.0)  # its connect-time parameter fetch done
        await connected()
        p.stdin.write(b"log list\n")
        await until(r"Log 1 ", 10.0)
        t0 = time.monotonic()
        p.stdin.write(b"log download 1 got.tlog\n")
        line = await until(r"Finished downloading", 300.0)
        return line, time.monotonic() - t0
    finally:
        p.stdin.write(b"exit\n")
        try:
            await asyncio.wait_for(p.wait(), 5.0)
        except TimeoutError:
            p.kill()
            await p.wait()


def mavsdk_client(udp: int, out: str) -> None:
    """In its own process: MAVSDK's LogFiles plugin downloads log 1 (the tlog), after the bench
    has measured the idle loop (it waits for a line on stdin)."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.log_files import LogFilesAsync

    async def go():
        async with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as m:
            await m.add_any_connection(f"udpin://127.0.0.1:{udp}")
            system = await m.first_autopilot(timeout_s=30.0)
            print("connected", flush=True)
            await asyncio.get_running_loop().run_in_executor(None, sys.stdin.readline)
            from mavsdk.asyncio.plugins.log_files import LogFilesError

            t0 = time.monotonic()
            logs = LogFilesAsync(system)
            for attempt in range(3):  # MAVSDK 4.1 now and then refuses its own entry (INVALID_ARGUMENT)
                entries = await logs.get_entries()
                entry = min(entries, key=lambda e: e.id)
                try:
                    async for _ in logs.download_log_file(entry, out):
                        pass
                    break
                except LogFilesError as exc:
                    print(f"retry {attempt + 1}: {exc} (entries {[(e.id, e.size_bytes) for e in entries]})", flush=True)
            else:
                print("MAVSDK LogFiles: FAILED", flush=True)
                return
            wall = time.monotonic() - t0
            print(f"MAVSDK LogFiles: {entry.size_bytes} bytes in {wall:.1f} s", flush=True)

    asyncio.run(go())


def spin(seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass


def p99(xs) -> float:
    xs = sorted(xs)
    return xs[int(0.99 * (len(xs) - 1))] * 1e3 if xs else math.nan


async def run(args) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="bench-logs-"))
    (tmp / "logs").mkdir()
    src = write_tlog(tmp / "logs", args.mb)
    tcp, nav, can_port, udp = free_port(1), free_port(), free_port(), free_port()
    cfg = app_config(tmp, tcp, nav, can_port, args.rt_priority)
    if args.client == "mavsdk":
        cfg = with_overrides(cfg, gcs=(f"udpout:127.0.0.1:{udp}",))
    clock = WallClock()
    app = Autopilot(cfg, clock)
    others = await asyncio.create_subprocess_exec(
        sys.executable, str(ROOT / "bench" / "bench_loop.py"), "--peripherals", str(nav), str(can_port), "900"
    )
    spinners = [
        await asyncio.create_subprocess_exec(sys.executable, __file__, "--spin", "900") for _ in range(args.busy)
    ]
    await app.start()
    loop_task = asyncio.create_task(app.loop.run())
    phases = {}

    def mark(name):
        phases[name] = (len(app.loop.lateness), app.loop.stats.overruns)
        app.loop.lateness.clear()

    async def connected():  # the client is up and idle: measure the idle loop, then let it download
        await asyncio.sleep(1.0)
        mark("start")
        await asyncio.sleep(args.idle_s)
        phases["idle"] = (sorted(app.loop.lateness), app.loop.stats.overruns - phases["start"][1])
        app.loop.lateness.clear()
        phases["t_download"] = app.loop.stats.overruns

    try:
        await asyncio.sleep(1.0)
        client = mavproxy if args.client == "mavproxy" else mavsdk_with_go
        line, wall = await client(tcp if args.client == "mavproxy" else udp, tmp, connected)
        during = sorted(app.loop.lateness)
        overruns = app.loop.stats.overruns - phases["t_download"]
    finally:
        app.loop.stop()
        await loop_task
        await app.close()
        for p in [others, *spinners]:
            p.terminate()
            await p.wait()
    same = (tmp / "got.tlog").read_bytes() == src.read_bytes()
    size = src.stat().st_size
    rate = size / wall / 1e3
    idle, idle_overruns = phases["idle"]
    p_idle, p_during = p99(idle), p99(during)
    ok = p_during <= p_idle + 1.0 and overruns == 0
    same_run.figure(f"{args.client} download", rate, "kB/s", "higher", 200)
    same_run.figure("byte for byte", float(same), "", "higher", 1)
    same_run.figure("loop lateness p99, idle", p_idle, "ms")
    same_run.figure("loop lateness p99, downloading", p_during, "ms")
    same_run.figure("loop overruns, downloading", overruns, "", target=0)
    print(f"{args.client}: {line}")
    print(
        f"{size / 1e6:.2f} MB in {wall:.1f} s from the command: {rate:.0f} kB/s (target >= 200: "
        f"{'OK' if rate >= 200 else 'MISS'}); byte for byte: {'yes' if same else 'NO'}; other cores busy: {args.busy}"
    )
    print(
        f"control loop idle ({len(idle)} ticks): lateness p99 {p_idle:.3f} ms, max {idle[-1] * 1e3:.3f} ms, "
        f"overruns {idle_overruns}"
    )
    print(
        f"control loop during the download ({len(during)} ticks): lateness p99 {p_during:.3f} ms "
        f"({p_during - p_idle:+.3f} ms on idle; target <= +1 ms, no overrun: {'OK' if ok else 'MISS'}), "
        f"max {during[-1] * 1e3:.3f} ms, overruns {overruns}"
    )


async def mavsdk_with_go(udp: int, cwd: Path, connected) -> tuple[str, float]:
    p = await asyncio.create_subprocess_exec(
        sys.executable,
        __file__,
        "--mavsdk-client",
        str(udp),
        str(cwd / "got.tlog"),
        stdin=asyncio.subprocess.PIPE,
        stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.STDOUT,
    )
    said = []
    try:
        while True:
            line = (await asyncio.wait_for(p.stdout.readline(), 60.0)).decode()
            if not line:
                raise RuntimeError("the MAVSDK client exited before it saw the vehicle:\n" + "".join(said))
            said.append(line)
            if line.strip() == "connected":
                break
        await connected()
        t0 = time.monotonic()
        p.stdin.write(b"go\n")
        await p.stdin.drain()
        while True:
            line = (await asyncio.wait_for(p.stdout.readline(), 300.0)).decode()
            if not line:
                raise RuntimeError("the MAVSDK client exited before the download ended:\n" + "".join(said))
            said.append(line)
            if line.startswith("MAVSDK LogFiles: FAILED"):
                raise RuntimeError("MAVSDK's download failed:\n" + "".join(said))
            if line.startswith("MAVSDK LogFiles:"):
                retries = "".join(x for x in said if x.startswith("retry"))
                return retries + line.strip(), time.monotonic() - t0
    finally:
        if p.returncode is None:
            p.kill()
        await p.wait()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--client", choices=("mavproxy", "mavsdk"), default="mavproxy")
    ap.add_argument("--mb", type=float, default=5.0)
    ap.add_argument("--idle-s", type=float, default=10.0, help="the idle loop measured first (s)")
    ap.add_argument("--busy", type=int, default=0, metavar="N", help="N processes spinning meanwhile")
    ap.add_argument("--rt-priority", type=int, default=0)
    ap.add_argument("--mavsdk-client", nargs=2, metavar=("UDP", "OUT"), help=argparse.SUPPRESS)
    ap.add_argument("--spin", type=float, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.mavsdk_client:
        mavsdk_client(int(args.mavsdk_client[0]), args.mavsdk_client[1])
        return 0
    if args.spin:
        spin(args.spin)
        return 0
    asyncio.run(run(args))
    return 0


if __name__ == "__main__":
    same_run.main(main)
