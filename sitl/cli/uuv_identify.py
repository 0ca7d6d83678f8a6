"""``uuv-identify``: a vehicle's hull and thrusters from the control logs of its SYSID manoeuvre.

Fits the equations of motion to the logged manoeuvre (sitl.bringup.identify; docs/identification.md),
prints every coefficient with its standard error and whether the manoeuvre or the prior gave it,
validates the model on the zigzag it did not see, and writes a vehicle file (``--out``) that
uuv-sim and uuv-sitl fly with ``--vehicle`` and uuv-tune tunes on.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import sys
import time
from pathlib import Path

import yaml

from autopilot.config import SPECS, ConfigError
from autopilot.param_files import to_yaml
from sitl.bringup.identify import UNKNOWNS, Identification, IdentifyError, Prior, concat, identify, read_control_log
from sitl.bringup.identify_heave import HeaveFit, fit_heave, heave_rows
from sitl.cli.options import add_params
from sitl.cli.uuv_sim import base_params
from sitl.scenarios.vehicle import Vehicle, heave_mapping, hull_mapping, load_vehicle, thruster_mapping


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="uuv-identify", description=__doc__.split("\n\n")[0])
    p.add_argument("logs", nargs="+", metavar="LOG", help="control log(s) (control_*.csv) holding a SYSID manoeuvre")
    p.add_argument(
        "--prior",
        default="mkii",
        metavar="VEHICLE",
        help="vehicle file the fit starts from: its dry mass m and inertia Iz are taken as known, "
        "its thrusters' max_rpm and max_thrust_n give the thrust coefficient (default: mkii)",
    )
    add_params(p, "the vehicle's parameters (MIX_ARM: the thrusters' arm)")
    p.add_argument(
        "--current-term",
        choices=("auto", "paper", "textbook"),
        default="auto",
        help="the current term of the sway equation: the paper's -m*uc*r, the textbook's none "
        "(docs/method.md), or auto (default): the one the manoeuvre fits better, the prior's if "
        "it cannot tell (still water)",
    )
    p.add_argument("--out", metavar="VEHICLE.yaml", help="write the identified vehicle file here")
    p.add_argument(
        "--params-out",
        metavar="PARAMS.yaml",
        help="write the parameters found (ADS_B0, ADH_B0, THR_ASTERN, THR_TAU_UP, THR_TAU_DN, and ADZ_B0 with a "
        "heave segment) as a file to lay over the vehicle's configuration (uuv-autopilot --config A --config THIS)",
    )
    p.add_argument("--plot", metavar="PNG", help="plot the validation (measured and simulated u, v, r)")
    p.add_argument("--json", metavar="PATH|-", help="write the result as JSON")
    return p


def _plain(x):
    """Numbers as Python floats (YAML and JSON know no numpy scalars)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x if isinstance(x, (str, bool, int)) or x is None else float(x)


def result(ident: Identification, logs: list[str]) -> dict:
    pv = ident.prior.values()
    coef = {
        n: {
            "value": round(ident.value(n), 6),
            "se": round(ident.se(n), 6),
            "prior": round(float(pv[i]), 6),
            "from": "manoeuvre" if ident.identified(n) else "prior",
        }
        for i, n in enumerate(UNKNOWNS)
    }
    b = ident.b0()
    d11, d66 = ident.d11(1.0), ident.d66(0.2)
    return _plain(
        {
            "logs": logs,
            "seconds": round(ident.seconds, 1),
            "coefficients": coef,
            "b0_surge": {"value": b["surge"][0], "se": b["surge"][1], "param": "ADS_B0"},
            "b0_yaw": {"value": b["yaw"][0], "se": b["yaw"][1], "param": "ADH_B0"},
            "d11_at_1ms": {"value": d11[0], "se": d11[1]},
            "d66_at_0.2rads": {"value": d66[0], "se": d66[1]},
            "dead_band_rpm": ident.fit.dead_band_rpm,
            "spin_up_s": ident.tau_up_s,
            "spin_down_s": ident.tau_down_s,
            "residual_sigma": {
                "surge_n": float(ident.fit.sigma_eq[0]),
                "sway_n": float(ident.fit.sigma_eq[1]),
                "yaw_nm": float(ident.fit.sigma_eq[2]),
            },
            "current_term": ident.current_term,
            "validation": ident.validation,
            "notes": ident.notes,
        }
    )


def heave_result(log: dict, prior: Vehicle) -> HeaveFit | None:
    """The heave fit when the log holds the manoeuvre's heave segment (a depth was measured),
    else None (the prior's heave is carried over)."""
    if "thrust_vert" not in log or "depth" not in log:  # a log from before depth
        return None
    t, z, tau = heave_rows(log)
    if len(t) == 0:
        return None
    return fit_heave(t, z, tau, prior.heave, lag_s=prior.vertical.time_constant_s)


def heave_json(fit: HeaveFit | None) -> dict | None:
    if fit is None:
        return None
    b, se = fit.b0
    return _plain(
        {
            "coefficients": {k: {"value": fit.values[k], "se": fit.se[k]} for k in fit.values},
            "b0_heave": {"value": b, "se": se, "param": "ADZ_B0"},
            "seconds": round(fit.seconds, 1),
            "validation": {"rms_depth_m": fit.rms_fit_m, "rms_depth_prior_m": fit.rms_prior_m},
        }
    )


def vehicle_yaml(ident: Identification, prior: Vehicle, res: dict, heave: HeaveFit | None = None) -> str:
    """The identified vehicle file: the fitted hull and thrusters; the heave fitted where the log
    holds the heave segment, else the prior's carried over (``assumed`` as it was)."""
    prior_thrusters = prior.thrusters

    def finite(x: float, fallback: float) -> float:
        return float(x) if math.isfinite(x) else fallback

    th = {
        "max_rpm": prior_thrusters.max_rpm,
        "max_thrust_n": prior_thrusters.max_thrust_n,
        "time_constant_s": round(finite(ident.tau_up_s, prior_thrusters.time_constant_s), 4),
        "spin_down_s": round(
            finite(ident.tau_down_s, prior_thrusters.spin_down_s or prior_thrusters.time_constant_s), 4
        ),
        "astern_ratio": round(min(1.0, max(0.05, ident.value("astern_ratio"))), 4),
        "dead_band_rpm": float(ident.fit.dead_band_rpm),
        "command_timeout_s": prior_thrusters.command_timeout_s,
    }
    hull = {k: round(v, 6) if isinstance(v, float) else v for k, v in hull_mapping(ident.hull()).items()}
    v = ident.validation
    head = (
        f"# Identified by uuv-identify on {datetime.date.today().isoformat()} from {', '.join(res['logs'])}\n"
        f"# ({res['seconds']:.0f} s of SYSID manoeuvre). m and Iz are the prior's (weighed, not identified):\n"
        f"# the added masses carry what the fit found beyond them. Controllers: ADS_B0 "
        f"{res['b0_surge']['value']:.5g}, ADH_B0 {res['b0_yaw']['value']:.5g}, THR_ASTERN {th['astern_ratio']:g}.\n"
    )
    if v:
        head += (
            f"# Validated on the held-out zigzag: RMS u {v['rms_u']:.3f} m/s, v {v['rms_v']:.3f} m/s, "
            f"r {math.degrees(v['rms_r']):.2f} deg/s.\n"
        )
    if heave is not None:
        head += (
            f"# Heave from {heave.seconds:.0f} s of the heave segment: ADZ_B0 {heave.b0[0]:.5g}; held-out "
            f"depth RMS {heave.rms_fit_m:.3f} m (the prior's {heave.rms_prior_m:.3f} m).\n"
        )
    else:
        head += "# Heave: the prior's (the log has no heave segment: fly SYSID with a depth sensor).\n"
    body = {
        "hull": hull,
        "heave": heave_mapping(prior.heave if heave is None else heave.heave(float(prior.hull.m))),
        "thrusters": th,
        "vertical_thruster": thruster_mapping(prior.vertical),
        "identified": {
            k: res[k]
            for k in (
                "coefficients",
                "b0_surge",
                "b0_yaw",
                "d11_at_1ms",
                "d66_at_0.2rads",
                "residual_sigma",
                "current_term",
                "validation",
                "notes",
                "heave",
            )
            if k != "heave" or res.get(k) is not None
        },
    }
    bad = _non_finite(body)
    if bad:
        raise IdentifyError(f"the vehicle file would hold non-finite values ({', '.join(bad)}): not written")
    return head + yaml.safe_dump(body, sort_keys=False, default_flow_style=None, width=100)


def _non_finite(x, where: str = "") -> list[str]:
    """The dotted keys of a nested mapping whose numbers are not finite."""
    if isinstance(x, dict):
        return [b for k, v in x.items() for b in _non_finite(v, f"{where}.{k}" if where else str(k))]
    if isinstance(x, (list, tuple)):
        return [b for i, v in enumerate(x) for b in _non_finite(v, f"{where}[{i}]")]
    return [where] if isinstance(x, float) and not math.isfinite(x) else []


def plot(ident: Identification, log: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from sitl.bringup.identify import HELD_OUT, VALIDATION_WINDOW_S, manoeuvre_series, simulate_states

    parts = [p for s in manoeuvre_series(log) for p in s.parts(s.segment == HELD_OUT)]
    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
    for s in parts:
        ur, vr, r, _ = simulate_states(
            s,
            ident.hull(),
            ident.prior.k,
            ident.prior.arm_m,
            ident.value("astern_ratio"),
            ident.fit.dead_band_rpm,
            VALIDATION_WINDOW_S,
        )
        t = s.t - parts[0].t[0]
        for a, meas, sim, label in (
            (ax[0], s.u, ur + s.u_c, "u (m/s)"),
            (ax[1], s.v, vr + s.v_c, "v (m/s)"),
            (ax[2], np.degrees(s.r), np.degrees(r), "r (deg/s)"),
        ):
            a.plot(t, meas, lw=0.8, color="0.4", label="measured")
            a.plot(t, sim, lw=1.2, label=f"identified model, restarted every {VALIDATION_WINDOW_S:g} s")
            a.set_ylabel(label)
    ax[0].legend(loc="best", fontsize=8)
    ax[2].set_xlabel(f"s into the held-out {HELD_OUT.name.lower()}")
    fig.suptitle("uuv-identify: validation on data the fit did not see")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def identified_params(ident, res: dict, heave) -> dict[str, float]:
    """The autopilot's parameters the identification measured: the observers' input gains, the
    propellers' astern ratio and the motors' lags (each within its parameter's range)."""
    clamp = lambda name, v: min(SPECS[name].max, max(SPECS[name].min, float(v)))  # noqa: E731
    out = {
        "ADS_B0": clamp("ADS_B0", res["b0_surge"]["value"]),
        "ADH_B0": clamp("ADH_B0", res["b0_yaw"]["value"]),
        "THR_ASTERN": clamp("THR_ASTERN", ident.value("astern_ratio")),
    }
    if math.isfinite(ident.tau_up_s):
        out["THR_TAU_UP"] = clamp("THR_TAU_UP", ident.tau_up_s)
    if math.isfinite(ident.tau_down_s):
        out["THR_TAU_DN"] = clamp("THR_TAU_DN", ident.tau_down_s)
    if heave is not None:
        out["ADZ_B0"] = clamp("ADZ_B0", heave.b0[0])
    return {k: round(v, 6) for k, v in out.items()}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        params = base_params(args)
        vehicle = load_vehicle(args.prior)
        logs = [read_control_log(p) for p in args.logs]
        log = concat(logs) if len(logs) > 1 else logs[0]
        spec = vehicle.thrusters
        prior = Prior(
            vehicle.hull, spec.max_thrust_n / spec.max_rpm**2, params["MIX_ARM"], spec.max_rpm, spec.max_thrust_n
        )
        t0 = time.perf_counter()
        ident = identify(log, prior, paper_term={"auto": None, "paper": True, "textbook": False}[args.current_term])
        heave = heave_result(log, vehicle)
        wall = time.perf_counter() - t0
    except (ConfigError, IdentifyError) as e:
        print(f"uuv-identify: {e}", file=sys.stderr)
        return 2
    for note in ident.notes:
        print(f"uuv-identify: warning: {note}", file=sys.stderr)
    print(ident.table())
    if heave is not None:
        print(heave.table())
        print(f"heave held out: depth RMS {heave.rms_fit_m:.3f} m (the prior: {heave.rms_prior_m:.3f} m)")
    print(f"({ident.seconds:.0f} s of manoeuvre fitted in {wall:.1f} s)")
    res = result(ident, args.logs)
    res["heave"] = heave_json(heave)
    if args.out:
        try:
            text = vehicle_yaml(ident, vehicle, res, heave)
        except IdentifyError as e:
            print(f"uuv-identify: {e}", file=sys.stderr)
            return 2
        Path(args.out).write_text(text)
        print(f"wrote {args.out} (fly it: uuv-sim --vehicle {args.out}; tune on it: uuv-tune {args.out})")
    if args.params_out:
        found = identified_params(ident, res, heave)
        Path(args.params_out).write_text(
            to_yaml(
                found,
                f"Identified by uuv-identify from {', '.join(res['logs'])}: lay it over the vehicle's\n"
                f"configuration: uuv-autopilot --config YOURS.yaml --config {Path(args.params_out).name}",
            )
        )
        print(f"wrote {args.params_out} ({', '.join(f'{k} {v:.5g}' for k, v in found.items())})")
    if args.json:
        text = json.dumps(res, indent=1, default=float)
        print(text) if args.json == "-" else Path(args.json).write_text(text)
    if args.plot:
        plot(ident, log, args.plot)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
