"""A new vehicle brought up end to end, every step's figures: the SYSID manoeuvre flown on a hull
the autopilot does not know, the log fitted, the gains tuned on the fit, and the paper mission
flown on the true hull with the MkII's defaults, the tuned gains, and the gains tuned on the true
model, side by side.

  python bench/bench_tune.py [--vehicle survey-pod] [--runs 2000] [--workers 2] [--seed 1]

The targets (the issue's): the tuned controller's steady cross-track within 20 % of the one tuned
on the true model, <= 3 hard reversals per minute per thruster, clearly better than the defaults.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from autopilot.config import Params, params_from_mapping  # noqa: E402
from autopilot.core.hull import Hull  # noqa: E402
from sitl.closed_loop import simulate  # noqa: E402
from sitl.identify import Prior, identify  # noqa: E402
from sitl.identify_cli import result, vehicle_yaml  # noqa: E402
from sitl.scenario import load_scenario  # noqa: E402
from sitl.sensors import load_nav  # noqa: E402
from sitl.sysid_flight import fly_sysid  # noqa: E402
from sitl.vehicle import load_vehicle  # noqa: E402


def tune(vehicle: str, runs: int, workers: int, seed: int, out: Path) -> tuple[dict, float, str]:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "sitl.tune_cli", vehicle, "--runs", str(runs), "--workers", str(workers),
                        "--seed", str(seed), "--out", str(out), "--quiet"], cwd=ROOT)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"uuv-tune {vehicle} exited {r.returncode}")
    return yaml.safe_load(out.read_text()), wall, "" if r.returncode == 0 else " (no candidate met the thruster limits)"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicle", default="survey-pod")
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    d = Path(tempfile.mkdtemp(prefix="bench-tune-"))
    truth = load_vehicle(args.vehicle)

    # 1. the manoeuvre and the fit (in process; bench_identify.py --sitl flies it through SITL)
    flight = fly_sysid(truth.fly_in(load_scenario("calm")), nav=load_nav("dvl"), seed=args.seed)
    print(f"1. SYSID on {args.vehicle} (calm, dvl nav): {flight.summary()}")
    t0 = time.perf_counter()
    ident = identify(flight.log, Prior.from_params(Params(), Hull(m=truth.hull.m)))
    fitted = d / "identified.yaml"
    fitted.write_text(vehicle_yaml(ident, truth.thrusters, result(ident, ["(in process)"])))
    b = ident.b0()
    print(f"2. fitted in {time.perf_counter() - t0:.1f} s: b0 yaw {b['yaw'][0]:.4g} (truth {truth.hull.b_yaw:.4g}), "
          f"b0 surge {b['surge'][0]:.4g} (truth {truth.hull.b_surge:.4g}), astern {ident.value('astern_ratio'):.3f} "
          f"(truth {truth.thrusters.astern_ratio}); {fitted}")

    # 2. tuned on the fit, and on the truth
    tuned, wall, note = tune(str(fitted), args.runs, args.workers, args.seed, d / "tuned.yaml")
    print(f"3. uuv-tune on the fit: {args.runs} runs in {wall:.0f} s on {args.workers} workers (target 300 s){note}")
    ref, wall_ref, note_ref = tune(args.vehicle, args.runs, args.workers, args.seed, d / "tuned-true.yaml")
    print(f"   uuv-tune on the true model: {wall_ref:.0f} s{note_ref}")

    # 3. the paper mission on the true hull, side by side
    sets = [("MkII defaults", Params()), ("tuned on the fit", params_from_mapping(tuned, None, "tuned.yaml")),
            ("tuned on the true model", params_from_mapping(ref, None, "tuned-true.yaml"))]
    sc = truth.fly_in(load_scenario("paper-disturbance"))
    print(f"4. paper-disturbance on the true {args.vehicle}:")
    print(f"   {'gains':26s} {'nav':6s} {'complete':>8s} {'ss (m)':>8s} {'RMS (m)':>8s} {'rev/min p, s':>13s} {'sat':>6s}")
    figures = {}
    for nav in ("ideal", "dvl"):
        for label, p in sets:
            m = simulate(sc, "ds-adrc", params=p, nav=load_nav(nav), record=False).metrics
            figures[(label, nav)] = m
            print(f"   {label:26s} {nav:6s} {str(m.mission_complete):>8s} {m.xtrack_ss_m:8.4f} {m.xtrack_rms_m:8.3f} "
                  f"{m.reversals_per_min_port:6.1f},{m.reversals_per_min_stbd:5.1f} {m.saturation_fraction:6.3f}")
    for nav in ("ideal", "dvl"):
        a, r, base = (figures[(k, nav)] for k in ("tuned on the fit", "tuned on the true model", "MkII defaults"))
        within = a.xtrack_ss_m <= 1.2 * r.xtrack_ss_m
        healthy = max(a.reversals_per_min_port, a.reversals_per_min_stbd) <= 3.0
        print(f"   {nav}: tuned-on-fit / tuned-on-truth = {a.xtrack_ss_m / r.xtrack_ss_m:.2f} (target <= 1.2: "
              f"{'OK' if within else 'MISS'}); reversals <= 3/min: {'OK' if healthy else 'MISS'}; against the defaults "
              f"{a.xtrack_ss_m / base.xtrack_ss_m:.2f}x their cross-track")
    print(f"files in {d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
