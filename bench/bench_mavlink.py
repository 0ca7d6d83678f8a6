"""MAVLink endpoint over loopback: 100-item mission upload and a full parameter list.

  python bench/bench_mavlink.py [--transport udp|tcp] [--repeat 5] [--baseline REV]

Targets (MAVLink issue): upload of 100 items < 1 s wall; the whole parameter list < 1 s.
Runs the real GcsService (asyncio links, file stores in a temp dir) in a thread and
pymavlink's mavutil as the GCS, as the loopback tests do.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

same_run.use_code()
sys.path.insert(0, str(ROOT / "tests" / "runtime"))

from helpers import HOME, VehicleThread, free_port, gcs, hello, mavutil, upload, wait  # noqa: E402

from autopilot.config import SPECS  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--transport", choices=("udp", "tcp"), default="udp")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    pts = [HOME.to_latlon(5.0 * k, 3.0 * math.sin(k)) for k in range(1, 101)]
    if args.transport == "udp":
        port = free_port()
        v_url, g_url = f"udpin:127.0.0.1:{port}", f"udpout:127.0.0.1:{port}"
    else:
        port = free_port(1)
        v_url, g_url = f"tcpin:127.0.0.1:{port}", f"tcp:127.0.0.1:{port}"
    ups, lists = [], []
    with tempfile.TemporaryDirectory() as d, VehicleThread([v_url], d):
        conn = gcs(g_url)
        hello(conn)
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            assert upload(conn, pts) == mavutil.mavlink.MAV_MISSION_ACCEPTED
            ups.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            conn.mav.param_request_list_send(1, 1)
            seen = set()
            while len(seen) < len(SPECS):
                m = wait(conn, "PARAM_VALUE", 2.0)
                if m is None:
                    break
                seen.add(m.param_id)
            lists.append(time.perf_counter() - t0)
        conn.close()
    up = same_run.figure(f"{args.transport}: 100-item upload", statistics.median(ups), "s", target=1.0)
    pl = same_run.figure(f"{args.transport}: parameter list", statistics.median(lists), "s", target=1.0)
    print(
        f"{args.transport}: 100-item mission upload median {up * 1000:.1f} ms (target < 1000 ms: "
        f"{'OK' if up < 1 else 'MISS'}), ratio {1 / up:.0f}x under target"
    )
    print(
        f"{args.transport}: parameter list ({len(SPECS)} values) median {pl * 1000:.1f} ms (target < 1000 ms: "
        f"{'OK' if pl < 1 else 'MISS'})"
    )
    return 0


if __name__ == "__main__":
    same_run.main(main)
