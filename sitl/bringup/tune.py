"""Gains tuned on an identified vehicle (``uuv-tune``): the candidates, the campaign that flies
them, the choice.

Every candidate carries the fit's b0 for both loops and its astern ratio (THR_ASTERN, so the
mixer asks for astern thrust with the RPM that gives it), and a point of a grid over what a
heavier hull or slower thrusters move: the heading observer's bandwidth w (its three gains
placed from it, core.control.eso.heading_gains), the heading surfaces' gains k11 = k12, and
the heading TD's acceleration r (how hard a turn is asked for: with thrust that is slower to
reverse, the turns are where the thrusters swing), and the sideslip compensation (the crab
measured over ground, or with the current's share on the desired course: a hull whose sway
answers a turn strongly oscillates on the measured crab where the current is a large share of
the speed over ground). The MkII's defaults fly beside them as candidate 0, so the result is
measured side by side. Each candidate flies the same N draws of a campaign (sitl.sim.campaign: the vehicle file's
hull, each coefficient drawn around the fitted value with its standard error, so a gain set that
suits only the fitted numbers does not win). The choice: among candidates that complete every
run with p95 hard reversals <= REVERSALS_MAX per minute and p95 saturation no more than
SATURATION_MAX or the defaults' own on this vehicle (a heavier hull may saturate on the paper's
sharp corners whatever the gains), the smallest p95 steady cross-track; if none does, the fewest
reversals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from autopilot.config import Params
from autopilot.core.control.eso import heading_gains
from sitl.plant.sensors import NavConditions
from sitl.scenarios.scenario import load_scenario
from sitl.scenarios.vehicle import Vehicle
from sitl.sim.campaign import Campaign, Dist

HEADING_W = (4.5, 6.5)  # rad/s (the MkII's defaults are placed from 4.5)
SURFACE_K = (1.0, 1.5)  # k11 = k12 (1/s; the MkII's 2)
TD_R = (0.3, 0.5)  # the heading TD's acceleration limit r (the paper's 0.8)
# (LOS_SS_SRC, LOS_SS_TAU s): the crab measured over ground as shipped, and with the current's
# share on the desired course (core.guidance.los; docs/identification.md §3), its measured part
# low-passed as shipped and 4x longer (steadier thrusters under DVL noise)
SIDESLIP = ((0, 0.5), (1, 0.5), (1, 2.0))
REVERSALS_MAX = 3.0  # per minute per thruster, p95
SATURATION_MAX = 0.02  # share of steps, p95

# the fit's unknowns and the Hull coefficient each one's standard error moves
_COEF_OF = {
    "m11": "X_udot",
    "m22": "Y_vdot",
    "m26": "Y_rdot",
    "m66": "N_rdot",
    "X_u": "X_u",
    "X_uu": "X_uu",
    "Y_v": "Y_v",
    "Y_vv": "Y_vv",
    "Y_r": "Y_r",
    "N_v": "N_v",
    "N_r": "N_r",
    "N_rr": "N_rr",
}


def hull_sd(vehicle: Vehicle) -> tuple[tuple[str, float], ...]:
    """Each Hull coefficient's relative standard deviation from the vehicle file's
    ``identified:`` section (none: the vehicle is taken as exactly known)."""
    coef = (vehicle.identified or {}).get("coefficients") or {}
    out = []
    for unknown, name in _COEF_OF.items():
        se = (coef.get(unknown) or {}).get("se")
        value = abs(float(getattr(vehicle.hull, name)))
        if se is not None and value > 0:
            out.append((name, min(0.5, float(se) / value)))
    return tuple(out)


def model_params(vehicle: Vehicle) -> dict[str, float]:
    """What the vehicle file says the controllers and the mixer must know: b0 of both loops (the
    fit's, or the hull's own) and the astern ratio. Not the motors' lags (THR_TAU_UP / _DN): told
    them, the gains tuned on the survey pod (spin-down twice the spin-up) did 5-9 % worse
    (bench/bench_tune.py's "THR_TAU" rows)."""
    ident = vehicle.identified or {}
    b_yaw = (ident.get("b0_yaw") or {}).get("value", vehicle.hull.b_yaw)
    b_surge = (ident.get("b0_surge") or {}).get("value", vehicle.hull.b_surge)
    return {
        "ADH_B0": round(float(b_yaw), 6),
        "ADS_B0": round(float(b_surge), 6),
        "THR_ASTERN": round(float(vehicle.thrusters.astern_ratio), 4),
    }


def candidates(vehicle: Vehicle, base: Params | None = None) -> list[dict[str, float]]:
    """Candidate 0: the MkII's defaults as shipped; then the grid, each with the vehicle's model."""
    base = base or Params()
    known = model_params(vehicle)
    out = [{"ADH_B0": base["ADH_B0"], "ADS_B0": base["ADS_B0"], "THR_ASTERN": base["THR_ASTERN"]}]
    delta = base["ADH_DELTA"]
    for w in HEADING_W:
        b1, b2, b3 = heading_gains(w, delta)
        for k in SURFACE_K:
            for r in TD_R:
                for src, tau in SIDESLIP:
                    out.append(
                        {
                            **known,
                            "ADH_BETA1": round(b1, 4),
                            "ADH_BETA2": round(b2, 4),
                            "ADH_BETA3": round(b3, 4),
                            "ADH_K1": k,
                            "ADH_K2": k,
                            "ADH_TD_R": r,
                            "LOS_SS_SRC": src,
                            "LOS_SS_TAU": tau,
                        }
                    )
    return out


def tune_campaign(
    vehicle_file: str,
    vehicle: Vehicle,
    scenario: str,
    nav: NavConditions,
    runs: int,
    seed: int = 1,
    base: Params | None = None,
    workers: int = 1,
) -> Campaign:
    """The campaign: every candidate on ``runs`` / len(candidates) draws of the vehicle, in the
    scenario's own water (its current and disturbance), with ``nav``. The candidates fly as lanes
    of the same chunks (core's LaneParams), one chunk a worker: a batch step's fixed cost (~1 ms,
    ~90 % of a one-candidate chunk of 80 runs) is paid once a worker, not once a candidate."""
    sc = load_scenario(scenario)
    cur = sc.environment.currents[0] if sc.environment.currents else None
    speed, direction = (cur.speed_ms, math.degrees(cur.direction_rad)) if cur is not None else (0.0, 0.0)
    pts = candidates(vehicle, base)
    n = max(1, math.ceil(runs / len(pts)))
    sd = hull_sd(vehicle)
    return Campaign(
        name="tune",
        scenarios=(scenario,),
        controllers=("ds-adrc",),
        n=n,
        seed=seed,
        chunk=math.ceil(n * len(pts) / max(1, workers)),
        points_as_lanes=True,
        current_speed_ms=Dist("const", speed),
        current_dir_deg=Dist("const", direction),
        hull_error=0.0,
        hull_sd=sd,
        nav=nav,
        vehicle=vehicle_file,
        points=tuple(tuple(sorted(p.items())) for p in pts),
        # the vehicle's own parameters under every candidate (its MIX_ARM, THR_MAX_N, ...)
        params={} if base is None else {k: base[k] for k in base if base[k] != Params()[k]},
    )


@dataclass
class Choice:
    index: int  # into the candidates (0: the MkII's defaults)
    row: dict[str, Any]  # its campaign summary row
    feasible: bool  # it met the thruster limits
    defaults: dict[str, Any]  # candidate 0's row, for the side by side


def choose(rows: list[dict[str, Any]]) -> Choice:
    """The candidate to write (rows: the campaign summary, one per candidate, in order)."""
    sat_max = max(SATURATION_MAX, rows[0]["saturation_p95"])

    def ok(r):
        return (
            r["complete_fraction"] >= 1.0
            and r["reversals_per_min_p95"] <= REVERSALS_MAX
            and r["saturation_p95"] <= sat_max
        )

    tuned = list(enumerate(rows))[1:]
    feasible = [(i, r) for i, r in tuned if ok(r)]
    if feasible:
        i, r = min(feasible, key=lambda ir: ir[1]["xtrack_ss_p95_m"])
    else:
        i, r = min(tuned, key=lambda ir: (ir[1]["reversals_per_min_p95"], ir[1]["xtrack_ss_p95_m"]))
    return Choice(i, r, bool(feasible), rows[0])
