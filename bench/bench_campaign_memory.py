"""A whole campaign as a user runs it, with the resident memory of every process it starts.

    python bench/bench_campaign_memory.py [--campaign config/campaigns/paper-100k.yaml] [--n N]
                                          [--workers 2 | --dask ADDRESS] [--chunk RUNS]
                                          [--baseline REV]

Starts ``uuv-sim --campaign FILE`` (a subprocess, results in a temporary directory) and samples the
resident set of it and all its descendants (psutil) twice a second; prints the wall time, runs per
second and the peak of the summed RSS beside the target (100 000 runs of the paper mission within
2 GiB). With --dask the scheduler's workers are not descendants: their memory is not counted.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil
import same_run

ROOT = Path(__file__).resolve().parents[1]
CODE = same_run.use_code()  # the code under test (cwd of the uuv-sim child)


def tree_rss(p: psutil.Process) -> tuple[int, int]:
    """(summed RSS in bytes, process count) of p and its descendants."""
    procs = [p]
    try:
        procs += p.children(recursive=True)
    except psutil.NoSuchProcess:
        return 0, 0
    total = 0
    for q in procs:
        try:
            total += q.memory_info().rss
        except psutil.NoSuchProcess:
            pass
    return total, len(procs)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--campaign", default=str(ROOT / "config" / "campaigns" / "paper-100k.yaml"))
    ap.add_argument("--n", type=int)
    ap.add_argument("--chunk", type=int)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dask")
    args = ap.parse_args(argv)
    out = Path(tempfile.mkdtemp(prefix="bench-campaign-memory-"))
    cmd = [sys.executable, "-m", "sitl.cli.uuv_sim", "--campaign", args.campaign, "--out", str(out / "c"), "--quiet"]
    cmd += ["--n", str(args.n)] if args.n else []
    cmd += ["--chunk", str(args.chunk)] if args.chunk else []
    cmd += ["--dask", args.dask] if args.dask else (["--workers", str(args.workers)] if args.workers > 1 else [])
    print("running:", " ".join(cmd[2:]))
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=CODE)
    peak, peak_n, ps = 0, 0, psutil.Process(proc.pid)
    try:
        while proc.poll() is None:
            rss, count = tree_rss(ps)
            if rss > peak:
                peak, peak_n = rss, count
            time.sleep(0.5)
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(30)
    wall = time.perf_counter() - t0
    runs = sum(1 for _ in open(out / "c" / "runs.csv")) - 1 if (out / "c" / "runs.csv").exists() else 0
    same_run.figure("campaign", runs / wall, "runs/s", "higher")
    same_run.figure("peak RSS, all processes", peak / 2**20, "MiB", target=2048)
    print(f"  exit {proc.returncode}; {runs} runs in {wall:.0f} s wall = {runs / wall:.1f} runs/s")
    print(
        f"  peak resident memory, all processes together: {peak / 2**20:.0f} MiB ({peak_n} processes) "
        f"(target: 100 000 runs of the paper mission within 2048 MiB)"
    )
    shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    same_run.main(main)
