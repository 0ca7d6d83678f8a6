"""A new vehicle brought up end to end, every step's figures: the SYSID manoeuvre flown on a hull
the autopilot does not know, the log fitted, the gains tuned on the fit, and the paper mission
flown on the true hull with the MkII's defaults, the tuned gains, and the gains tuned on the true
model, side by side.

  python bench/bench_tune.py [--vehicle survey-pod] [--runs 2000] [--workers 2] [--seed 1] [--from DIR]
      [--baseline REV]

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
import same_run  # noqa: E402

CODE = same_run.use_code()  # the code under test (cwd of its -m children)

from bench_sensor_nav import steady  # noqa: E402

from autopilot.config import Params, params_from_mapping  # noqa: E402
from autopilot.core.model.hull import Hull  # noqa: E402
from sitl.bringup.identify import Prior, identify  # noqa: E402
from sitl.bringup.sysid_flight import fly_sysid  # noqa: E402
from sitl.cli.uuv_identify import result, vehicle_yaml  # noqa: E402
from sitl.devices.estimated_nav import EstimatedNav  # noqa: E402
from sitl.plant.sensors import load_nav  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.scenarios.vehicle import load_vehicle  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402
from sitl.sim.metrics import true_xtrack  # noqa: E402


def tune(vehicle: str, runs: int, workers: int, seed: int, out: Path) -> tuple[dict, float, str]:
    t0 = time.perf_counter()
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_tune",
            vehicle,
            "--runs",
            str(runs),
            "--workers",
            str(workers),
            "--seed",
            str(seed),
            "--out",
            str(out),
            "--quiet",
        ],
        cwd=CODE,
    )
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"uuv-tune {vehicle} exited {r.returncode}")
    return yaml.safe_load(out.read_text()), wall, "" if r.returncode == 0 else " (no candidate met the thruster limits)"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicle", default="survey-pod")
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--from",
        dest="reuse",
        metavar="DIR",
        help="fly the files an earlier run left in DIR (identified.yaml, tuned.yaml, tuned-true.yaml) "
        "instead of identifying and tuning again",
    )
    args = ap.parse_args(argv)
    truth = load_vehicle(args.vehicle)
    if args.reuse:
        d = Path(args.reuse)
        fitted = d / "identified.yaml"
        tuned, ref = (yaml.safe_load((d / f).read_text()) for f in ("tuned.yaml", "tuned-true.yaml"))
        print(f"1-3. the fit and the tuned parameters of {d}")
    else:
        d = Path(tempfile.mkdtemp(prefix="bench-tune-"))
        fitted, tuned, ref = identify_and_tune(args, d, truth)
    fly_side_by_side(args, truth, fitted, tuned, ref)
    print(f"files in {d}")
    return 0


def identify_and_tune(args, d: Path, truth):
    """Steps 1-3: SYSID flown, fitted, tuned on the fit and on the truth; (fit file, tuned, ref)."""
    # 1. the manoeuvre and the fit (in process; bench_identify.py --sitl flies it through SITL)
    flight = fly_sysid(truth.fly_in(load_scenario("calm")), nav=load_nav("dvl"), seed=args.seed)
    print(f"1. SYSID on {args.vehicle} (calm, dvl nav): {flight.summary()}")
    t0 = time.perf_counter()
    ident = identify(flight.log, Prior.from_params(Params(), Hull(m=truth.hull.m)))
    fitted = d / "identified.yaml"
    fitted.write_text(vehicle_yaml(ident, truth, result(ident, ["(in process)"])))
    b = ident.b0()
    print(
        f"2. fitted in {time.perf_counter() - t0:.1f} s: b0 yaw {b['yaw'][0]:.4g} (truth {truth.hull.b_yaw:.4g}), "
        f"b0 surge {b['surge'][0]:.4g} (truth {truth.hull.b_surge:.4g}), astern {ident.value('astern_ratio'):.3f} "
        f"(truth {truth.thrusters.astern_ratio}); {fitted}"
    )

    # 2. tuned on the fit, and on the truth
    tuned, wall, note = tune(str(fitted), args.runs, args.workers, args.seed, d / "tuned.yaml")
    same_run.figure(f"uuv-tune, {args.runs} runs on {args.workers} workers", wall, "s", target=60)
    print(f"3. uuv-tune on the fit: {args.runs} runs in {wall:.0f} s on {args.workers} workers (target 60 s){note}")
    ref, wall_ref, note_ref = tune(args.vehicle, args.runs, args.workers, args.seed, d / "tuned-true.yaml")
    print(f"   uuv-tune on the true model: {wall_ref:.0f} s{note_ref}")
    return fitted, tuned, ref


def fly_side_by_side(args, truth, fitted: Path, tuned: dict, ref: dict) -> None:
    """The paper mission on the true hull with the three gain sets: the pilot given the nav
    presets (the true current), and through the onboard estimator (DVL and AHRS samples, its own
    current estimate with the water model of the vehicle file the autopilot has: none for the
    defaults, the fit's for the tuned)."""
    fit = load_vehicle(str(fitted))
    on_fit = params_from_mapping(tuned, None, "tuned.yaml")
    th = (
        fit.thrusters
    )  # the fitted motor lags, told to the observers (core.model.thrust_lag), which uuv-tune does not do
    told = on_fit.replace(THR_TAU_UP=th.time_constant_s, THR_TAU_DN=th.spin_down_s or th.time_constant_s)
    sets = [
        ("MkII defaults", Params(), Hull()),
        ("tuned on the fit", on_fit, fit.hull),
        ("tuned on the true model", params_from_mapping(ref, None, "tuned-true.yaml"), truth.hull),
        ("tuned on the fit, THR_TAU", told, fit.hull),
    ]
    sc = truth.fly_in(load_scenario("paper-disturbance"))
    print(
        f"4. paper-disturbance on the true {args.vehicle} (estimator: the pilot's steady cross-track, the "
        "true one in brackets):"
    )
    print(
        f"   {'gains':28s} {'nav':9s} {'complete':>8s} {'ss (m)':>16s} {'RMS (m)':>8s} {'rev/min p, s':>13s} "
        f"{'sat':>6s}"
    )
    figures = {}
    for nav in ("ideal", "dvl", "estimator"):
        for label, p, hull in sets:
            if nav == "estimator":
                cond = load_nav("dvl")
                en = EstimatedNav(cond, 0.02, start_xy=tuple(sc.start[:2]), hull=hull)
                r = simulate(sc, "ds-adrc", params=p, nav=cond, sensor=en)
                m = r.metrics
                true_ss = steady(true_xtrack(sc, r.log), r.log["wp_index"].astype(int), len(sc.path))
                ss = f"{m.xtrack_ss_m:.4f} ({true_ss:.4f})"
            else:
                m = simulate(sc, "ds-adrc", params=p, nav=load_nav(nav), record=False).metrics
                ss = f"{m.xtrack_ss_m:.4f}"
            figures[(label, nav)] = m
            print(
                f"   {label:28s} {nav:9s} {str(m.mission_complete):>8s} {ss:>16s} {m.xtrack_rms_m:8.3f} "
                f"{m.reversals_per_min_port:6.1f},{m.reversals_per_min_stbd:5.1f} {m.saturation_fraction:6.3f}"
            )
    for nav in ("ideal", "dvl", "estimator"):
        a, r, base = (figures[(k, nav)] for k in ("tuned on the fit", "tuned on the true model", "MkII defaults"))
        within = a.xtrack_ss_m <= 1.2 * r.xtrack_ss_m
        healthy = max(a.reversals_per_min_port, a.reversals_per_min_stbd) <= 3.0
        same_run.figure(f"{nav}: tuned on the fit's xtrack_ss", a.xtrack_ss_m, "m")
        same_run.figure(f"{nav}: tuned-on-fit / tuned-on-truth", a.xtrack_ss_m / r.xtrack_ss_m, "x", target=1.2)
        rev = max(a.reversals_per_min_port, a.reversals_per_min_stbd)
        same_run.figure(f"{nav}: tuned on the fit's reversals", rev, "/min", target=3.0)
        print(
            f"   {nav}: tuned-on-fit / tuned-on-truth = {a.xtrack_ss_m / r.xtrack_ss_m:.2f} (target <= 1.2: "
            f"{'OK' if within else 'MISS'}); reversals <= 3/min: {'OK' if healthy else 'MISS'}; against the defaults "
            f"{a.xtrack_ss_m / base.xtrack_ss_m:.2f}x their cross-track"
        )


if __name__ == "__main__":
    same_run.main(main)
