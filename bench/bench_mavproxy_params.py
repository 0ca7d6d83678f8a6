"""MAVProxy's parameter download at connect: over MAVLink FTP (@PARAM/param.pck) against the
paced PARAM_VALUE list (the vehicle's FTP answering FileNotFound, as before it served files).

  python bench/bench_mavproxy_params.py [--runs 3] [--baseline REV]

Prints, per way, the time from MAVProxy seeing the vehicle ("online system 1") to "Received N
parameters" (median of runs), the ratio, and the whole start (process start to parameters: its
imports take ~1 s either way). Target: FTP >= 5x faster than the list.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

same_run.use_code()
sys.path.insert(0, str(ROOT / "tests" / "runtime"))

from helpers import VehicleThread, free_port  # noqa: E402

MAVPROXY = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent)) or shutil.which("mavproxy.py")


def one(ftp: bool) -> tuple[float, float, float]:
    tmp = Path(tempfile.mkdtemp(prefix="bench-mp-"))
    port = free_port(1)
    with VehicleThread([f"tcpin:127.0.0.1:{port}"], tmp / "state") as v:
        if not ftp:
            v.endpoint.ftp.files = lambda path: None
        seen: list[float] = []  # when the vehicle handled a request of the download (FTP or PARAM_*)
        handle = v.endpoint.handle

        def timed(msg, peer, now):
            kind = msg.get_type()
            if kind == ("FILE_TRANSFER_PROTOCOL" if ftp else "PARAM_REQUEST_LIST") or (
                not ftp and kind.startswith("PARAM_")
            ):
                seen.append(time.monotonic())
            return handle(msg, peer, now)

        v.endpoint.handle = timed
        t0 = time.monotonic()
        p = subprocess.Popen(
            [MAVPROXY, f"--master=tcp:127.0.0.1:{port}", "--source-system=250"],
            cwd=tmp,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        try:
            rx = re.compile(r"Received \d+ parameters")
            online = None
            for line in p.stdout:
                if online is None and "online system 1" in line:
                    online = time.monotonic()
                if rx.search(line):
                    now = time.monotonic()
                    return now - (online or t0), now - t0, now - (seen[0] if seen else now)
            raise RuntimeError("MAVProxy ended before the parameters arrived")
        finally:
            p.stdin.write("exit\n")
            p.stdin.flush()
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args(argv)
    runs = {way: [one(way) for _ in range(args.runs)] for way in (True, False)}
    ftp, listed = (statistics.median(r[0] for r in runs[w]) for w in (True, False))
    ftp_all, listed_all = (statistics.median(r[1] for r in runs[w]) for w in (True, False))
    same_run.figure("seen to all parameters, FTP", ftp, "s")
    same_run.figure("seen to all parameters, list", listed, "s")
    same_run.figure("FTP's speed-up over the list", listed / ftp, "x", "higher", 5)
    print(
        f"vehicle seen to all parameters: FTP {ftp:.3f} s, PARAM_VALUE list {listed:.3f} s (median of {args.runs}); "
        f"ratio {listed / ftp:.1f}x (target >= 5x: {'OK' if listed / ftp >= 5 else 'MISS'})"
    )
    print(f"MAVProxy's whole start (process to parameters): FTP {ftp_all:.2f} s, list {listed_all:.2f} s")
    ftp_own, list_own = (statistics.median(r[2] for r in runs[w]) for w in (True, False))
    print(
        f"from the first request of the download to the parameters: FTP {ftp_own:.3f} s, list {list_own:.3f} s "
        f"({list_own / ftp_own:.0f}x): the rest of the time above is MAVProxy's before it asks"
    )
    return 0


if __name__ == "__main__":
    same_run.main(main)
