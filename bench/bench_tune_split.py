"""Where ``uuv-tune``'s wall time goes: start-up, compilation, set-up, lanes, the per-step fixed
cost, gathering, and how they add up to the campaign's wall time, beside the layout it replaced.

  python bench/bench_tune_split.py [--vehicle survey-pod] [--scenario S] [--nav N] [--runs 2000] [--workers 2]
                                   [--rounds 1] [--full] [--baseline REV]

Measured here, one piece at a time, on the campaign uuv-tune builds (sitl.bringup.tune's
tune_campaign: the candidates' runs as lanes of one chunk a worker, each lane its candidate's
gains):

- start-up: a fresh interpreter importing what a worker imports (sitl.sim.campaign and the
  closed loop), and loading the compiled kernels from numba's cache (the first batch of one lane
  for 1 s of simulated time, in that interpreter);
- set-up: run_chunk's work before the batch (draws, scenario, vehicle, parameters), per chunk;
- a chunk's batch, once with its lanes and once with one lane: the one-lane run is the per-step
  fixed cost (Python and numpy call overhead a step pays whatever the lanes), the difference is
  what the lanes themselves cost;
- gathering: every chunk's table saved as the runner saves it, then the summary
  (sitl.sim.campaign_runner).

The baseline, measured in the same run: the layout before (one candidate a chunk of runs /
candidates lanes, so the fixed cost is paid once a candidate), one such chunk timed and counted
as many times as there are candidates. Printed: each layout's sum on ``--workers`` processes,
their ratio, the target (60 s for 2000 runs on 2 workers), and with ``--full`` the real
``uuv-tune`` wall time in the same run, so the split is checked against the whole.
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
import same_run

CODE = same_run.use_code()  # the code under test (cwd of the interpreters started here)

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
        r = subprocess.run([sys.executable, "-c", _STARTUP], capture_output=True, text=True, cwd=CODE, check=True)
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
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=CODE, check=True)
    return max(0.0, float(r.stdout.split()[-1]))


def _batch_s(camp, ch, rounds: int) -> tuple[float, float, float]:
    """(the batch's s, run_chunk's s, simulated s) of chunk ``ch``, the best of ``rounds``."""
    import sitl.sim.closed_loop as closed_loop

    calls, orig = [], closed_loop.simulate_batch

    def timed(*a, **kw):
        t = time.perf_counter()
        b = orig(*a, **kw)
        calls.append((time.perf_counter() - t, b.sim_s))
        return b

    best = (math.inf, 0.0, 0.0)
    closed_loop.simulate_batch = timed
    try:
        for _ in range(rounds):
            t0 = time.perf_counter()
            run_chunk(camp, ch)
            whole = time.perf_counter() - t0
            if calls[-1][0] < best[0]:
                best = (calls[-1][0], whole, calls[-1][1])
    finally:
        closed_loop.simulate_batch = orig
    return best


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    tune_defaults = build_parser().parse_args(["survey-pod"])  # uuv-tune's own defaults
    ap.add_argument("--vehicle", default=tune_defaults.vehicle)
    ap.add_argument("--scenario", default=tune_defaults.scenario)
    ap.add_argument("--nav", default=tune_defaults.nav)
    ap.add_argument("--runs", type=int, default=tune_defaults.runs)
    ap.add_argument("--workers", type=int, default=tune_defaults.workers)
    ap.add_argument("--rounds", type=int, default=1, help="each batch timed this many times, the best kept")
    ap.add_argument("--full", action="store_true", help="also time the real uuv-tune (about a minute)")
    args = ap.parse_args(argv)
    w = max(1, args.workers)
    vehicle, nav = load_vehicle(args.vehicle), load_nav(args.nav)
    camp = tune_campaign(args.vehicle, vehicle, args.scenario, nav, args.runs, 1, None, w)
    before = replace(camp, points_as_lanes=False, chunk=camp.n)  # a chunk a candidate
    print(f"scenario {args.scenario}, nav {args.nav}")
    todo, n_points = chunks(camp), len(camp.grid_points)
    one = replace(todo[0], stop=todo[0].start + 1)  # a chunk cut to one lane
    t_start = startup_s()
    t_compile = compile_s(replace(camp, chunk=1), one)
    table = run_chunk(camp, one)  # (a warm-up, and the table gathering saves)
    lanes_s, whole, sim_s = _batch_s(camp, todo[0], args.rounds)
    fixed = _batch_s(camp, one, args.rounds)[0]  # one lane: the per-step fixed cost (one lane's own is negligible)
    old_s = _batch_s(before, chunks(before)[1], args.rounds)[0]  # a candidate's chunk of the layout before
    t_setup, steps, lanes = whole - lanes_s, sim_s / 0.02, todo[0].stop - todo[0].start
    lane_part = max(0.0, lanes_s - fixed)
    with tempfile.TemporaryDirectory() as tmp:  # each chunk's table saved as it comes, then the summary
        (Path(tmp) / "chunks").mkdir()
        t0 = time.perf_counter()
        for ch in todo:
            lanes_of = np.arange(ch.start, ch.stop)
            saved = {k: np.resize(v, len(lanes_of)) for k, v in table.items()}
            _save(Path(tmp), ch, {**saved, "run": lanes_of % camp.n, "grid_point": lanes_of // camp.n})
        summarise(camp, tmp)
        t_gather = time.perf_counter() - t0
    per_worker = math.ceil(len(todo) / w)
    total = t_start + t_compile + per_worker * (t_setup + lanes_s) + t_gather
    total_before = t_start + t_compile + math.ceil(n_points / w) * (t_setup + old_s) + t_gather
    same_run.figure("start-up a worker", t_start, "s")
    same_run.figure("compilation a worker", t_compile, "s")
    same_run.figure("set-up a chunk", t_setup, "s")
    same_run.figure("per-step fixed cost", fixed / steps * 1e6, "us")
    same_run.figure("lanes", lane_part / (steps * lanes) * 1e6, "us/vehicle-step")
    same_run.figure("gathering", t_gather, "s")
    same_run.figure(f"sum on {w} workers", total, "s", target=TARGET_S)
    same_run.figure("against the layout before", total_before / total, "x", "higher")
    print(
        f"uuv-tune {args.vehicle}: {n_points} candidates x {camp.n} runs = {n_points * camp.n} lanes in "
        f"{len(todo)} chunks of {lanes}, {w} workers"
    )
    print(f"  a chunk: {steps:.0f} batch steps ({sim_s:.0f} s simulated), {lanes_s:.2f} s batch")
    print(f"  start-up (imports, a fresh interpreter): {t_start:.2f} s a worker")
    print(f"  compilation (the kernels from numba's cache): {t_compile:.2f} s a worker")
    print(f"  set-up: {t_setup:.3f} s a chunk")
    print(
        f"  per-step fixed cost: {fixed / steps * 1e6:.0f} us a step, {fixed:.2f} s a chunk "
        f"({100 * fixed / lanes_s:.0f} % of the batch)"
    )
    print(f"  lanes: {lane_part / (steps * lanes) * 1e6:.2f} us a vehicle-step, {lane_part:.2f} s a chunk")
    print(f"  gathering: {t_gather:.2f} s")
    print(
        f"  before (a chunk a candidate, {camp.n} lanes, measured in this run): {old_s:.2f} s a chunk, "
        f"{n_points} chunks: {total_before:.0f} s on {w} workers"
    )
    print(
        f"  sum on {w} workers: {total:.0f} s, {total_before / total:.1f}x faster than before  "
        f"(target {TARGET_S:.0f} s: {'OK' if total <= TARGET_S else 'MISS'})"
    )
    if args.full:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "sitl.cli.uuv_tune", args.vehicle, "--runs", str(args.runs),
                 "--workers", str(w), "--quiet", "--campaign-dir", tmp],
                cwd=CODE,
                check=True,
            )  # fmt: skip
            wall = same_run.figure("uuv-tune itself", time.perf_counter() - t0, "s", target=TARGET_S)
            print(f"  uuv-tune itself (its depth tuning beside the campaign): {wall:.0f} s")


if __name__ == "__main__":
    same_run.main(main)
