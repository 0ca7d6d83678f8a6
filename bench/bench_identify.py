"""Identification of a vehicle the autopilot does not know: the SYSID manoeuvre flown, the log
fitted by uuv-identify's code, every target of the issue printed against the truth.

  python bench/bench_identify.py [--vehicle survey-pod] [--scenario paper-current] [--nav dvl]
                                 [--seeds 1 2 3] [--sitl] [--speedup 10] [--baseline REV]

In process by default (sitl.bringup.sysid_flight: the vehicle's pilot and manoeuvre against the model);
``--sitl`` flies it through uuv-sitl and the real uuv-autopilot instead (ODOMETRY on its own
clock, the thrusters on CAN) and fits the autopilot's control log. The prior is the MkII with
the vehicle's weighed dry mass.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

CODE = same_run.use_code()  # the code under test (cwd of its -m children)

from autopilot.config import Params  # noqa: E402
from autopilot.core.model.hull import Hull  # noqa: E402
from sitl.bringup.identify import Prior, concat, identify, read_control_log  # noqa: E402
from sitl.bringup.sysid_flight import fly_sysid  # noqa: E402
from sitl.plant.sensors import load_nav  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.scenarios.vehicle import load_vehicle  # noqa: E402


def targets(ident, true: Hull, astern: float):
    """(name, value, se, truth, tolerance as a share) for each of the issue's targets."""
    b = ident.b0()
    return [
        ("b0 surge (ADS_B0)", *b["surge"], true.b_surge, 0.05),
        ("b0 yaw (ADH_B0)", *b["yaw"], true.b_yaw, 0.05),
        ("m11", ident.value("m11"), ident.se("m11"), true.m11, 0.10),
        ("m22", ident.value("m22"), ident.se("m22"), true.m22, 0.10),
        ("m66", ident.value("m66"), ident.se("m66"), true.m66, 0.10),
        ("d11 at 1 m/s", *ident.d11(1.0), true.X_u + true.X_uu, 0.10),
        ("d66 at 0.2 rad/s", *ident.d66(0.2), true.N_r + true.N_rr * 0.2, 0.10),
        ("astern ratio", ident.value("astern_ratio"), ident.se("astern_ratio"), astern, 0.05),
    ]


def fly_in_sitl(vehicle: str, scenario: str, nav: str, speedup: float, seed: int) -> tuple[dict, str]:
    d = Path(tempfile.mkdtemp(prefix="bench-identify-"))
    cmd = [
        sys.executable,
        "-m",
        "sitl.cli.uuv_sitl",
        "--autopilot",
        "--sysid",
        "--vehicle",
        vehicle,
        "--scenario",
        scenario,
        "--nav",
        nav,
        "--speedup",
        str(speedup),
        "--instance",
        str(50 + seed),
        "--log-dir",
        str(d / "logs"),
        "--state-dir",
        str(d / "state"),
        "--quiet",
        "--summary-json",
        str(d / "summary.json"),
    ]
    rc = subprocess.run(cmd, cwd=CODE, timeout=1800).returncode
    if rc != 0:
        raise SystemExit(
            f"uuv-sitl --sysid exited {rc}: {(d / 'summary.json').read_text() if (d / 'summary.json').exists() else ''}"
        )
    logs = sorted((d / "logs").glob("control_*.csv"))
    return concat([read_control_log(f) for f in logs]) if len(logs) > 1 else read_control_log(logs[0]), str(d)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicle", default="survey-pod")
    ap.add_argument("--scenario", default="paper-current")
    ap.add_argument("--nav", default="dvl")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--sitl", action="store_true")
    ap.add_argument("--speedup", type=float, default=10.0)
    args = ap.parse_args(argv)
    veh = load_vehicle(args.vehicle)
    true, astern = veh.hull, veh.thrusters.astern_ratio
    prior = Prior.from_params(Params(), Hull(m=true.m))  # the MkII, weighed
    print(
        f"vehicle {args.vehicle} (the truth, not told to the fit); scenario {args.scenario}; nav {args.nav}; "
        f"{'SITL + uuv-autopilot' if args.sitl else 'in process'}"
    )
    worst, fit_s = {}, []
    for seed in args.seeds:
        if args.sitl:
            log, where = fly_in_sitl(args.vehicle, args.scenario, args.nav, args.speedup, seed)
            print(f"\nseed {seed}: flown in SITL ({where})")
        else:
            flight = fly_sysid(veh.fly_in(load_scenario(args.scenario)), nav=load_nav(args.nav), seed=seed)
            log = flight.log
            print(f"\nseed {seed}: {flight.summary()}")
        t0 = time.perf_counter()
        ident = identify(log, prior)
        wall = time.perf_counter() - t0
        fit_s.append(wall / ident.seconds * 600.0)
        print(f"  fitted {ident.seconds:.0f} s of manoeuvre in {wall:.2f} s (target 10 s for 10 min)")
        print(f"  {'':18s} {'fit':>9s} {'std err':>9s} {'truth':>9s} {'error':>8s} {'in se':>6s}  target")
        for name, value, se, truth, tol in targets(ident, true, astern):
            err = (value - truth) / truth
            ok = abs(err) <= tol and abs(value - truth) <= 3.0 * se
            worst[name] = max(worst.get(name, 0.0), abs(err))
            print(
                f"  {name:18s} {value:9.4g} {se:9.2g} {truth:9.4g} {100 * err:+7.1f}% {abs(value - truth) / se:6.1f}"
                f"  {100 * tol:.0f} %, 3 se: {'OK' if ok else 'MISS'}"
            )
        print(
            f"  dead band {ident.fit.dead_band_rpm:.0f} rpm (truth {veh.thrusters.dead_band_rpm:.0f}); spin-up "
            f"{ident.tau_up_s:.3f} s (truth {veh.thrusters.time_constant_s}), spin-down {ident.tau_down_s:.3f} s "
            f"(truth {veh.thrusters.spin_down_s})"
        )
        print(
            f"  current term {ident.current_term_text()}; truth "
            f"{'paper' if veh.hull.paper_current_term else 'textbook'}"
        )
        v = ident.validation
        print(
            f"  validation on the held-out zigzag: RMS u {v['rms_u']:.3f} m/s, v {v['rms_v']:.3f} m/s, "
            f"r {v['rms_r'] * 57.29578:.2f} deg/s"
        )
    print("\nworst error over the seeds: " + ", ".join(f"{k} {100 * e:.1f} %" for k, e in worst.items()))
    same_run.figure("fit, s for 10 min of manoeuvre (slowest seed)", max(fit_s), "s", target=10.0)
    for k, e in worst.items():
        same_run.figure(f"{k}, worst error", 100 * e, "%")
    return 0


if __name__ == "__main__":
    same_run.main(main)
