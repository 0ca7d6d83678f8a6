"""uuv-identify over many logs: hulls drawn +/-40 % around the MkII's, every navigation preset,
still water and the paper's current, seeds; each log fitted as flown and, with ``--damage``,
once more damaged as a real log is (tests/sim/test_identify_robust.py's damage). Prints how
many fitted, how many were refused and why, how many gave a non-finite figure (must be 0),
and the b0 errors against the truth.

  python bench/bench_identify_sweep.py [--logs 60] [--workers 2] [--damage] [--baseline REV]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

same_run.use_code()
sys.path.insert(0, str(ROOT / "tests" / "sim"))

import numpy as np  # noqa: E402

NAVS = ("ideal", "ins", "dvl")
SCENARIOS = ("calm", "paper-current")
KINDS = ("gap", "nan", "clock_back", "silent_esc", "segments", "noise")


def one(k: int, damage: bool) -> list[tuple]:
    from test_identify_robust import FACTORS, damaged

    from autopilot.config import Params
    from autopilot.core.model.hull import Hull
    from sitl.bringup.identify import IdentifyError, Prior, identify
    from sitl.bringup.sysid_flight import fly_sysid
    from sitl.plant.sensors import load_nav
    from sitl.plant.thrusters import ThrusterSpec
    from sitl.scenarios.scenario import load_scenario

    rng = np.random.default_rng(1000 + k)
    true = Hull().scaled({f: float(rng.uniform(0.6, 1.4)) for f in FACTORS})
    nav, scenario = NAVS[k % len(NAVS)], SCENARIOS[(k // len(NAVS)) % len(SCENARIOS)]
    flight = fly_sysid(
        load_scenario(scenario),
        hull=true,
        thrusters=ThrusterSpec(astern_ratio=float(rng.uniform(0.6, 1.0))),
        nav=load_nav(nav),
        seed=k + 1,
    )
    logs = [("as flown", flight.log)]
    if damage:
        kinds = list(rng.choice(KINDS, size=int(rng.integers(1, 4)), replace=False))
        logs.append(("+".join(kinds), damaged(flight.log, rng, kinds)))
    out = []
    for what, log in logs:
        try:
            ident = identify(log, Prior.from_params(Params(), Hull(m=true.m)))
        except IdentifyError as e:
            out.append((k, nav, scenario, what, "refused", str(e)[:90], math.nan, math.nan))
            continue
        b = ident.b0()
        figures = [ident.value(n) for n in ("m11", "m22", "m66")] + [x for v in b.values() for x in v]
        finite = all(math.isfinite(x) for x in figures)
        out.append(
            (
                k,
                nav,
                scenario,
                what,
                "fitted" if finite else "NON-FINITE",
                "",
                b["surge"][0] / true.b_surge - 1.0,
                b["yaw"][0] / true.b_yaw - 1.0,
            )
        )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--logs", type=int, default=60, help="manoeuvres to fly")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--damage", action="store_true", help="fit each log damaged too")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = [r for rs in pool.map(one, range(args.logs), [args.damage] * args.logs) for r in rs]
    verdicts = Counter(r[4] for r in rows)
    same_run.figure("the sweep", time.perf_counter() - t0, "s")
    same_run.figure("fits refused", verdicts.get("refused", 0), "")
    same_run.figure("non-finite fits", verdicts.get("NON-FINITE", 0), "", target=0)
    print(
        f"{len(rows)} fits of {args.logs} manoeuvres in {time.perf_counter() - t0:.0f} s: "
        + ", ".join(f"{n} {v}" for v, n in verdicts.items())
    )
    for r in rows:
        if r[4] != "fitted":
            print(f"  log {r[0]} ({r[1]}, {r[2]}, {r[3]}): {r[4]} {r[5]}")
    for what in ("as flown", "damaged"):
        sel = [r for r in rows if r[4] == "fitted" and (r[3] == "as flown") == (what == "as flown")]
        if not sel:
            continue
        for i, name in ((6, "b0 surge"), (7, "b0 yaw")):
            e = np.abs([r[i] for r in sel]) * 100
            same_run.figure(f"{what} {name}, |error| p95", np.percentile(e, 95), "%")
            print(
                f"{what:>9s} {name}: |error| median {np.median(e):.2f} %, p95 {np.percentile(e, 95):.2f} %, "
                f"max {e.max():.2f} %, within 5 %: {np.mean(e <= 5.0):.0%} of {len(sel)}"
            )
    return 0 if verdicts.get("NON-FINITE", 0) == 0 else 1


if __name__ == "__main__":
    same_run.main(main)
