"""``uuv-tune``: DS-ADRC's gains for a vehicle file (one uuv-identify wrote), by a campaign on its model.

Flies the MkII's defaults and a grid of gain sets, each with the vehicle's b0 and astern ratio,
over the same draws of the vehicle's identified uncertainty, picks the best that keeps the
thrusters healthy, prints the table side by side, and writes the parameters as a file a ground
station loads: MAVProxy's ``param load`` (``--mavproxy``), QGroundControl's Parameters > Tools >
Load from file (``--qgc``), or this project's YAML for ``uuv-autopilot --config`` (``--out``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from autopilot.config import ConfigError, Params
from autopilot.param_files import to_mavproxy, to_qgc, to_yaml
from sitl.bringup.tune import REVERSALS_MAX, SATURATION_MAX, choose, tune_campaign
from sitl.bringup.tune_depth import tune_depth
from sitl.cli.options import add_params
from sitl.cli.uuv_sim import base_params
from sitl.plant.sensors import PRESETS, load_nav
from sitl.scenarios.vehicle import load_vehicle
from sitl.sim.campaign_runner import run_campaign

SHOWN = ("ADH_B0", "ADS_B0", "THR_ASTERN", "ADH_BETA1", "ADH_K1", "ADH_TD_R", "LOS_SS_SRC", "LOS_SS_TAU")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="uuv-tune", description=__doc__.split("\n\n")[0])
    p.add_argument("vehicle", metavar="VEHICLE", help="vehicle file (uuv-identify --out), or a shipped name")
    p.add_argument(
        "--scenario",
        default="paper-disturbance",
        metavar="NAME|FILE",
        help="the mission and water to tune on (default paper-disturbance)",
    )
    p.add_argument(
        "--nav",
        default="dvl",
        metavar="PRESET|FILE",
        help=f"navigation the pilot gets while tuning: {', '.join(PRESETS)} or a file (default dvl)",
    )
    p.add_argument(
        "--runs", type=int, default=2000, metavar="N", help="runs in all, shared by the candidates (default 2000)"
    )
    p.add_argument("--workers", type=int, default=2, metavar="K", help="local processes (default 2)")
    p.add_argument("--seed", type=int, default=1)
    add_params(p, "the vehicle's parameters the candidates start from (MIX_ARM, THR_MAX_N, ...; default the MkII's)")
    p.add_argument("--campaign-dir", metavar="DIR", help="keep the campaign here (default: a temporary directory)")
    p.add_argument("--out", metavar="PARAMS.yaml", help="write the chosen parameters as YAML (uuv-autopilot --config)")
    p.add_argument("--mavproxy", metavar="FILE.parm", help="... as a MAVProxy param file (param load FILE)")
    p.add_argument("--qgc", metavar="FILE.params", help="... as a QGroundControl parameter file")
    p.add_argument("--quiet", action="store_true")
    return p


def _tune_depth_of(vehicle: str, seed: int):
    """tune_depth in a process of its own (it needs nothing of the horizontal campaign)."""
    return tune_depth(load_vehicle(vehicle), seed=seed)


def _depth_beside(workers: int):
    """A one-process pool the depth tuning runs in while the campaign's workers run (the 2-core
    machine's wall time: ~10 s of depth spread over the campaign's ~50 s), or None with one worker."""
    if workers <= 1:
        return None
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("forkserver"))


def _stop(pool) -> None:
    """The depth pool shut down at once, its process stopped if still running (Ctrl-C, an error)."""
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    pool = None
    try:
        if args.runs < 1:
            raise ConfigError(f"--runs {args.runs}: expected at least 1")
        vehicle = load_vehicle(args.vehicle)
        base = base_params(args)
        camp = tune_campaign(
            args.vehicle, vehicle, args.scenario, load_nav(args.nav), args.runs, args.seed, base, max(1, args.workers)
        )
        out = Path(args.campaign_dir or tempfile.mkdtemp(prefix="uuv-tune-"))
        t0 = time.perf_counter()
        pool = _depth_beside(args.workers)
        depth_job = None if pool is None else pool.submit(_tune_depth_of, args.vehicle, args.seed)
        res = run_campaign(camp, out, workers=args.workers, quiet=args.quiet)
        wall = time.perf_counter() - t0
        # the vertical plane, on the vehicle's heave
        depth = tune_depth(vehicle, seed=args.seed) if depth_job is None else depth_job.result()
    except ConfigError as e:
        print(f"uuv-tune: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("uuv-tune: interrupted", file=sys.stderr)
        return 130
    finally:
        if pool is not None:
            _stop(pool)
    if res.summary is None:
        print("uuv-tune: the campaign did not finish", file=sys.stderr)
        return 1
    rows = res.summary
    ch = choose(rows)
    if not args.quiet:
        print(
            f"uuv-tune: {len(rows)} candidates x {camp.n} runs of {args.scenario} with nav {args.nav} on "
            f"{args.vehicle} ({camp.n * len(rows)} runs in {wall:.0f} s, {args.workers} workers)"
        )
        print(
            f"  {'#':>3s} "
            + "".join(f"{k:>11s}" for k in SHOWN)
            + f" {'ss p50 (m)':>11s} {'ss p95 (m)':>11s} {'rev/min p95':>12s} {'sat p95':>8s}"
        )
        for i, r in enumerate(rows):
            mark = " <- chosen" if i == ch.index else "  (MkII defaults)" if i == 0 else ""
            print(
                f"  {i:3d} "
                + "".join(f"{r.get(k, float('nan')):11.4g}" for k in SHOWN)
                + f" {r['xtrack_ss_p50_m']:11.4f} {r['xtrack_ss_p95_m']:11.4f} {r['reversals_per_min_p95']:12.1f}"
                f" {r['saturation_p95']:8.3f}{mark}"
            )
        d = ch.defaults
        print(
            f"chosen #{ch.index}: steady cross-track p95 {ch.row['xtrack_ss_p95_m']:.4f} m against the MkII "
            f"defaults' {d['xtrack_ss_p95_m']:.4f} m; hard reversals p95 {ch.row['reversals_per_min_p95']:.1f} "
            f"(defaults {d['reversals_per_min_p95']:.1f}) per minute"
            + (
                ""
                if ch.feasible
                else f"; NO candidate kept p95 reversals <= {REVERSALS_MAX:g}/min and "
                f"saturation <= {SATURATION_MAX:.0%} (or the defaults'): the fewest reversals chosen"
            )
        )
    chosen = {k: float(ch.row[k]) for k in camp.grid_points[ch.index]}
    chosen.update(depth.params)
    if not args.quiet:
        print(f"uuv-tune: the depth loop on {args.vehicle}'s heave ({len(depth.rows)} candidates, steps 0-3-1 m):")
        d0 = Params()
        for i, r in enumerate(depth.rows):
            mark = " <- chosen" if i == depth.index else "  (defaults)" if i == 0 else ""
            w, k1 = r.get("ADZ_BETA1", d0["ADZ_BETA1"]) / 3.0, r.get("ADZ_K1", d0["ADZ_K1"])
            print(
                f"  {i:3d} w {w:4.1f} k1 {k1:4.2f} b0 {r['ADZ_B0']:.5f}: overshoot {100 * r['overshoot']:4.1f} %, "
                f"tracking {r['tracking_rms_m']:.4f} m, {r['reversals_per_min']:.1f} rev/min, "
                f"step {r['step_rms_n']:.2f} N{mark}"
            )
    note = (
        f"uuv-tune {args.vehicle} --scenario {args.scenario} --nav {args.nav} --runs {args.runs} --seed {args.seed}:\n"
        f"candidate {ch.index}, steady cross-track p95 {ch.row['xtrack_ss_p95_m']:.4f} m, "
        f"hard reversals p95 {ch.row['reversals_per_min_p95']:.1f}/min"
    )
    for path, text in ((args.out, to_yaml), (args.mavproxy, to_mavproxy), (args.qgc, to_qgc)):
        if path:
            Path(path).write_text(text(chosen, note))
            if not args.quiet:
                print(f"wrote {path}")
    return 0 if ch.feasible else 1


if __name__ == "__main__":
    raise SystemExit(main())
