"""The vehicle's clock and slow heading: what the thrusters feel when samples are dated as on a vehicle.

    python bench/bench_nav_time.py [--no-wall-clock] [--instance N] [--baseline REV]

(a) uuv-sitl with the autopilot, paper mission, paper-disturbance, through two nav paths: the
    emulated sensors (a DVL A50 at 5 Hz reporting 0.19 s after its ping, the AHRS at 50 Hz) and
    ODOMETRY at 5 Hz 60 ms from an INS beside a 50 Hz ATTITUDE. Each on SITL's clock (lockstep,
    --speedup 20) and on the wall clock (1x, free-running, as on a vehicle), the devices on clocks
    of their own (SITL's default: 1000 s ahead, 50 ppm fast; the DVL on Unix time). Reversals are
    counted from the SET_RPM frames SITL received. The two paths run side by side, SITL's clock
    first, then the wall clock (the mission's 5 minutes).
(b) uuv-sim, every channel at 5 Hz with 0.5 deg / 0.02 m/s of noise, latency 0 / 30 / 60 ms.

Each figure comes with thruster health; each table ends with the issue's targets and OK / MISS:
wall clock <= 3 hard reversals per minute per thruster and xtrack_ss no more than 20 % over the
same run on SITL's clock's (the vehicle's path no worse than SITL's; it may be better: SITL's
lockstep delivers a step's ODOMETRY to the tick after, measured 0.036 vs 0.023 m wall);
every channel at 5 Hz <= 6 reversals per minute and xtrack_ss <= 0.05 m.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import same_run  # noqa: E402

CODE = same_run.use_code()  # the code under test (cwd of the uuv-sitl children)

from sitl.plant.sensors import nav_conditions  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "config" / "missions" / "paper.plan"
PATHS = {
    "sensors, DVL 0.19 s": ["--sensors", "--nav", "dvl", "--nav-set", "velocity_latency_s=0.19"],
    "ODOMETRY 5 Hz 60 ms": ["--nav", "dvl"],
}


def _sitl(tmp: Path, name: str, instance: int, wall: bool, extra: list[str]) -> subprocess.Popen:
    d = tmp / name
    clock = ["--wall-clock"] if wall else ["--speedup", "20"]
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--auto",
            "--quiet",
            "--instance",
            str(instance),
            "--mission",
            str(PLAN),
            "--scenario",
            "paper-disturbance",
            *clock,
            "--summary-json",
            str(d / "s.json"),
            "--state-dir",
            str(d / "state"),
            "--log-dir",
            str(d / "logs"),
            *extra,
        ],
        cwd=CODE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def sitl_table(instance: int, wall_clock: bool) -> bool:
    print("(a) uuv-sitl + uuv-autopilot, paper mission, paper-disturbance, devices on their own clocks")
    print(
        f"{'nav path':22s} {'clock':6s} {'done':>4s} {'ss veh':>7s} {'ss true':>7s} {'rev/min p/s':>12s} "
        f"{'sat':>6s} {'step N':>6s}"
    )
    ok = True
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        procs = {}
        # SITL's clock first (seconds at 20x; beside the wall-clock runs they would starve them of CPU)
        for wall in (False, True) if wall_clock else (False,):
            phase = []
            for k, (name, extra) in enumerate(PATHS.items()):
                tag = f"{k}-{'wall' if wall else 'sim'}"
                procs[(name, wall)] = (tag, _sitl(tmp, tag, instance + k, wall, extra))
                phase.append(procs[(name, wall)][1])
            for p in phase:
                p.wait(timeout=900)
        res = {}
        for key, (tag, _) in procs.items():
            f = tmp / tag / "s.json"
            res[key] = json.loads(f.read_text()) if f.exists() else None
    for name in PATHS:
        for wall in (False, True) if wall_clock else (False,):
            s = res[(name, wall)]
            if s is None:
                print(f"{name:22s} {'wall' if wall else 'sim':6s} no summary")
                ok = False
                continue
            th = s["thrusters"]
            true_ss = s.get("true_xtrack_ss_m")
            clock = "wall clock" if wall else "SITL's clock"
            same_run.figure(f"{name}, {clock}: xtrack_ss", s["xtrack_ss_m"], "m")
            rev = max(th["reversals_per_min_port"], th["reversals_per_min_stbd"])
            same_run.figure(f"{name}, {clock}: hard reversals", rev, "/min", target=3)
            print(
                f"{name:22s} {'wall' if wall else 'sim':6s} {'yes' if s['mission_complete'] else 'NO':>4s} "
                f"{s['xtrack_ss_m']:7.4f} {true_ss if true_ss is not None else float('nan'):7.4f} "
                f"{th['reversals_per_min_port']:5.1f} /{th['reversals_per_min_stbd']:5.1f} "
                f"{th['saturation_fraction']:6.3f} {th['thrust_step_rms_n']:6.2f}"
            )
        if wall_clock and res[(name, True)] and res[(name, False)]:
            w, s = res[(name, True)], res[(name, False)]
            rev = max(w["thrusters"]["reversals_per_min_port"], w["thrusters"]["reversals_per_min_stbd"])
            ratio = w["xtrack_ss_m"] / s["xtrack_ss_m"]
            good = w["mission_complete"] and rev <= 3.0 and ratio <= 1.2
            ok &= good
            print(
                f"  target: wall clock <= 3 reversals/min per thruster ({rev:.1f}), xtrack_ss no more than 20 % "
                f"over SITL's clock's (x{ratio:.2f}{'; better by more than 20 %' if ratio < 0.8 else ''}): "
                f"{'OK' if good else 'MISS'}"
            )
    return ok


def slow_table() -> bool:
    print("\n(b) uuv-sim, every channel at 5 Hz, 0.5 deg / 0.02 m/s, paper-disturbance, DS-ADRC")
    print(f"{'latency':>8s} {'done':>4s} {'ss (m)':>7s} {'rev/min p/s':>12s} {'sat':>6s} {'step N':>6s}")
    ok = True
    sc = load_scenario("paper-disturbance")
    for lat in (0.0, 0.03, 0.06):
        nav = nav_conditions(
            {
                "preset": "dvl",
                "rate_hz": 5.0,
                "latency_s": lat,
                "velocity_latency_s": lat,
                "heading_sigma_deg": 0.5,
                "velocity_sigma_ms": 0.02,
                "name": "slow",
            }
        )
        m = simulate(sc, "ds-adrc", record=False, nav=nav).metrics
        good = (
            m.mission_complete
            and max(m.reversals_per_min_port, m.reversals_per_min_stbd) <= 6.0
            and m.xtrack_ss_m <= 0.05
        )
        ok &= good
        same_run.figure(f"5 Hz, {lat * 1e3:.0f} ms: xtrack_ss", m.xtrack_ss_m, "m", target=0.05)
        rev = max(m.reversals_per_min_port, m.reversals_per_min_stbd)
        same_run.figure(f"5 Hz, {lat * 1e3:.0f} ms: hard reversals", rev, "/min", target=6)
        print(
            f"{lat * 1e3:6.0f}ms {'yes' if m.mission_complete else 'NO':>4s} {m.xtrack_ss_m:7.4f} "
            f"{m.reversals_per_min_port:5.1f} /{m.reversals_per_min_stbd:5.1f} {m.saturation_fraction:6.3f} "
            f"{m.thrust_step_rms_n:6.2f}  {'OK' if good else 'MISS'}"
        )
    print("  target: <= 6 reversals/min per thruster, xtrack_ss <= 0.05 m")
    return ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--no-wall-clock", action="store_true", help="SITL's clock only (seconds instead of 5 minutes)")
    ap.add_argument("--instance", type=int, default=40, help="first SITL instance (2 are used)")
    args = ap.parse_args(argv)
    ok = sitl_table(args.instance, not args.no_wall_clock)
    ok &= slow_table()
    return 0 if ok else 1


if __name__ == "__main__":
    same_run.main(main)
