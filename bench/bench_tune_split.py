"""Where ``uuv-tune``'s wall time goes: start-up, compilation, set-up, lanes, the per-step fixed
cost, gathering, and how they add up to the campaign's wall time.

  python bench/bench_tune_split.py [--vehicle survey-pod] [--scenario S] [--nav N] [--runs 2000] [--workers 2] [--full]

Measured here, one piece at a time, on the campaign uuv-tune builds (sitl.bringup.tune's
tune_campaign: every candidate a chunk of runs/candidates lanes):

- start-up: a fresh interpreter importing what a worker imports (sitl.sim.campaign and the
  closed loop), and loading the compiled kernels from numba's cache (the first batch of one lane
  for 1 s of simulated time, in that interpreter);
- set-up: run_chunk's work before the batch (draws, scenario, vehicle, parameters), per chunk;
- a chunk's batch, once with its lanes and once with one lane: the one-lane run is the per-step
  fixed cost (Python and numpy call overhead a step pays whatever the lanes), the difference is
  what the lanes themselves cost;
- gathering: every chunk's table saved as the runner saves it, then the summary
  (sitl.sim.campaign_runner).

Then the sum as the campaign would pay it on ``--workers`` processes (chunks shared evenly) beside
the target (60 s for 2000 runs on 2 workers), and with ``--full`` the real ``uuv-tune`` wall time
in the same run (minutes), so the split is checked against the whole.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sitl.bringup.tune import tune_campaign  # noqa: E402
from sitl.cli.uuv_tune import build_parser  # noqa: E402
from sitl.plant.sensors import load_nav  # noqa: E402
from sitl.scenarios.vehicle import load_vehicle  # noqa: E402
from sitl.sim.campaign import chunks, run_chunk  # noqa: E402
from sitl.sim.campaign_runner import _save, summarise  # noqa: E402

TARGET_S = 60.0  # 2000 runs, 2 workers

_STARTUP = """
import time
t0 = time.perf_counter()
import sitl.sim.campaign, sitl.sim.closed_loop, sitl.sim.compiled_pilot  # noqa
t1 = time.perf_counter()
print(t1 - t0)
"""


def startup_s() -> float:
    """A fresh interpreter's imports (s), best of three."""
    best = math.inf
    for _ in range(3):
        r = subprocess.run([sys.executable, "-c", _STARTUP], capture_output=True, text=True, cwd=ROOT, check=True)
        best = min(best, float(r.stdout.split()[-1]))
    return best


def compile_s(camp, chunk) -> float:
    """The first batch in a fresh interpreter (the kernels loaded from numba's cache, or compiled)
    less the same batch again: s."""
    code = f"""
import pickle, sys, time
from sitl.sim.campaign import run_chunk
camp, chunk = pickle.loads({__import__("pickle").dumps((camp, chunk))!r})
t0 = time.perf_counter(); run_chunk(camp, chunk); t1 = time.perf_counter(); run_chunk(camp, chunk)
print((t1 - t0) - (time.perf_counter() - t1))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    return max(0.0, float(r.stdout.split()[-1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    tune_defaults = build_parser().parse_args(["survey-pod"])  # uuv-tune's own defaults
    ap.add_argument("--vehicle", default=tune_defaults.vehicle)
    ap.add_argument("--scenario", default=tune_defaults.scenario)
    ap.add_argument("--nav", default=tune_defaults.nav)
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--full", action="store_true", help="also time the real uuv-tune (minutes)")
    args = ap.parse_args()
    camp = tune_campaign(args.vehicle, load_vehicle(args.vehicle), args.scenario, load_nav(args.nav), args.runs)
    print(f"scenario {args.scenario}, nav {args.nav}")
    todo = chunks(camp)
    lanes = camp.n
    one = replace(todo[1], stop=todo[1].start + 1)  # a candidate's chunk cut to one lane
    short = replace(camp, n=1, chunk=1)
    t_start = startup_s()
    t_compile = compile_s(short, one)
    table = run_chunk(camp, todo[1])  # (a warm-up, and the table gathering saves)
    import sitl.sim.closed_loop as closed_loop

    calls = []
    orig = closed_loop.simulate_batch

    def timed(*a, **kw):
        t = time.perf_counter()
        b = orig(*a, **kw)
        calls.append((time.perf_counter() - t, b.sim_s))
        return b

    # the one-lane chunk and the whole one alternately, best of two each (a shared machine)
    best = {"one": (math.inf, 0.0, 0.0), "all": (math.inf, 0.0, 0.0)}  # (batch s, run_chunk s, sim s)
    closed_loop.simulate_batch = timed
    try:
        for _ in range(2):
            for name, ch in (("one", one), ("all", todo[1])):
                t0 = time.perf_counter()
                run_chunk(camp, ch)
                whole = time.perf_counter() - t0
                if calls[-1][0] < best[name][0]:
                    best[name] = (calls[-1][0], whole, calls[-1][1])
    finally:
        closed_loop.simulate_batch = orig
    batch_s, whole, sim_s = best["all"]
    t_setup = whole - batch_s
    steps = sim_s / 0.02
    fixed = best["one"][0]  # one lane: the batch's per-step fixed cost (and one lane's own, negligible)
    lane_part = max(0.0, batch_s - fixed)
    with tempfile.TemporaryDirectory() as tmp:  # each chunk's table saved as it comes, then the summary
        (Path(tmp) / "chunks").mkdir()
        t0 = time.perf_counter()
        for ch in todo:
            _save(Path(tmp), ch, {**table, "run": np.arange(ch.start, ch.stop)})
        summarise(camp, tmp)
        t_gather = time.perf_counter() - t0
    n_chunks, w = len(todo), max(1, args.workers)
    per_worker = math.ceil(n_chunks / w)
    total = t_start + t_compile + per_worker * (t_setup + fixed + lane_part) + t_gather
    print(f"uuv-tune {args.vehicle}: {n_chunks} candidates x {lanes} lanes = {n_chunks * lanes} runs, {w} workers")
    print(
        f"  a chunk: {steps:.0f} batch steps ({sim_s:.0f} s simulated), {batch_s:.2f} s batch, set-up {t_setup:.3f} s"
    )
    print(f"  start-up (imports, a fresh interpreter): {t_start:.2f} s a worker")
    print(f"  compilation (the kernels from numba's cache): {t_compile:.2f} s a worker")
    print(f"  set-up: {t_setup:.3f} s a chunk, {n_chunks * t_setup:.1f} s in all")
    print(
        f"  per-step fixed cost: {fixed / steps * 1e6:.0f} us a step, {fixed:.2f} s a chunk, "
        f"{n_chunks * fixed:.1f} s in all ({100 * fixed / (fixed + lane_part):.0f} % of the batch)"
    )
    print(
        f"  lanes: {lane_part / (steps * lanes) * 1e6:.2f} us a vehicle-step, {lane_part:.2f} s a chunk, "
        f"{n_chunks * lane_part:.1f} s in all"
    )
    print(f"  gathering: {t_gather:.2f} s")
    print(
        f"  sum on {w} workers: {total:.0f} s  (target {TARGET_S:.0f} s: {'OK' if total <= TARGET_S else 'MISS'}; "
        f"the fixed cost paid once a worker instead of once a chunk: "
        f"{t_start + t_compile + math.ceil(n_chunks * lanes / w) / lanes * lane_part + fixed + t_gather:.0f} s)"
    )
    if args.full:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "sitl.cli.uuv_tune",
                    args.vehicle,
                    "--runs",
                    str(args.runs),
                    "--workers",
                    str(w),
                    "--quiet",
                    "--campaign-dir",
                    tmp,
                ],
                cwd=ROOT,
            )
            print(f"  uuv-tune itself (with its depth tuning): {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
