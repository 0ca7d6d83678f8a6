"""Log download through MAVProxy while the real uuv-autopilot app flies its 50 Hz loop.

  python bench/bench_log_download.py [--mb 5] [--rt-priority 50]

A tlog of ``--mb`` MB is put in the app's log directory; the app runs on the wall clock with
ODOMETRY and emulated ESCs in another process (bench_loop's peripherals); MAVProxy connects over
TCP, lists the logs and downloads that tlog. Prints MAVProxy's own transfer figure, whether the
file came back byte for byte, and the control loop's lateness during the download. Targets:
>= 200 kB/s, byte for byte, p99 lateness <= 1 ms (under --rt-priority; <= 2 ms without).
"""

from __future__ import annotations

import argparse
import asyncio
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "tests" / "runtime"))

from bench_loop import app_config  # noqa: E402
from helpers import free_port  # noqa: E402

from autopilot.runtime.app import Autopilot  # noqa: E402
from autopilot.runtime.loop import WallClock  # noqa: E402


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


async def mavproxy(tcp: int, cwd: Path, spawned) -> tuple[str, float]:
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
    spawned()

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


async def run(args) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="bench-logs-"))
    (tmp / "logs").mkdir()
    src = write_tlog(tmp / "logs", args.mb)
    tcp, nav, can_port = free_port(1), free_port(), free_port()
    cfg = app_config(tmp, tcp, nav, can_port, args.rt_priority)
    clock = WallClock()
    app = Autopilot(cfg, clock)
    others = await asyncio.create_subprocess_exec(
        sys.executable, str(ROOT / "bench" / "bench_loop.py"), "--peripherals", str(nav), str(can_port), "600"
    )
    await app.start()
    loop_task = asyncio.create_task(app.loop.run())
    try:
        await asyncio.sleep(1.0)
        overruns0 = [0]

        def clear():
            app.loop.lateness.clear()
            overruns0[0] = app.loop.stats.overruns

        def spawned():  # the child's start-up in this process's loop held it once (5-15 ms, measured)
            asyncio.get_running_loop().call_later(0.5, clear)  # MAVProxy itself takes ~1 s to start

        line, wall = await mavproxy(tcp, tmp, spawned)
        late_ticks = [(i / 50.0, x * 1e3) for i, x in enumerate(app.loop.lateness) if x > 0.002]
        lat = sorted(app.loop.lateness)
        overruns = app.loop.stats.overruns - overruns0[0]
    finally:
        app.loop.stop()
        await loop_task
        await app.close()
        others.terminate()
        await others.wait()
    same = (tmp / "got.tlog").read_bytes() == src.read_bytes()
    size = src.stat().st_size
    rate = size / wall / 1e3
    p99 = lat[int(0.99 * (len(lat) - 1))] * 1e3
    target = 1.0 if args.rt_priority else 2.0
    print(f"MAVProxy: {line}")
    if args.verbose:
        print("ticks > 2 ms late (s into the run, ms):", [(round(t, 2), round(x, 1)) for t, x in late_ticks])
    print(
        f"{size / 1e6:.2f} MB in {wall:.1f} s from the command: {rate:.0f} kB/s (target >= 200: "
        f"{'OK' if rate >= 200 else 'MISS'}); byte for byte: {'yes' if same else 'NO'}"
    )
    print(
        f"control loop during the download: {len(lat)} ticks, lateness p99 {p99:.3f} ms (target <= {target:g} ms: "
        f"{'OK' if p99 <= target else 'MISS'}), max {lat[-1] * 1e3:.3f} ms, overruns {overruns}"
    )


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mb", type=float, default=5.0)
    ap.add_argument("--rt-priority", type=int, default=0)
    ap.add_argument("--verbose", action="store_true", help="list the ticks more than 2 ms late")
    asyncio.run(run(ap.parse_args()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
