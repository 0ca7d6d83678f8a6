"""LOS_SS_SRC = 1 on the hull it is for: the survey pod (config/vehicle/survey-pod.yaml), whose sway
answers a turn more than the MkII's, on the paper's mission of case 2, flown as a vehicle flies
it: AHRS and DVL samples (the dvl preset's rates, latency and noise) through the onboard
estimator, which learns the current with the pod's water model (the vehicle file the autopilot
is given). On the leg that runs with the current (water speed 0.5 m/s) the measured crab turns
with the heading by half of any change and the pod oscillates; the current triangle takes that
share out. The gains are the ones uuv-tune picks on the pod's fit (docs/identification.md §3).
Measured (LOS_SS_SRC 0 -> 1): the estimate's steady cross-track 0.099 -> 0.042 m, the true one
0.110 -> 0.065 m (the estimator's drift is in it besides), heading std over the second half of
that leg 8.0 -> 3.5 deg, hard reversals 0.8 / 2.1 -> 1.5 / 2.1 per minute.
"""

from __future__ import annotations

import numpy as np
import pytest

from autopilot.config import Params
from sitl.devices.estimated_nav import EstimatedNav
from sitl.plant.sensors import load_nav
from sitl.scenarios.scenario import load_scenario
from sitl.scenarios.vehicle import load_vehicle
from sitl.sim.closed_loop import simulate
from sitl.sim.metrics import second_halves, true_xtrack

POD_GAINS = dict(
    ADH_BETA1=13.5, ADH_BETA2=19.2108, ADH_BETA3=16.2046, ADH_K1=1.0, ADH_K2=1.0, ADH_TD_R=0.3, THR_ASTERN=0.7
)


@pytest.fixture(scope="module")
def flights():
    pod = load_vehicle("survey-pod")
    sc = pod.fly_in(load_scenario("paper-disturbance"))
    out = {}
    for src in (0, 1):
        p = Params().replace(ADH_B0=pod.hull.b_yaw, ADS_B0=pod.hull.b_surge, LOS_SS_SRC=src, **POD_GAINS)
        cond = load_nav("dvl")
        en = EstimatedNav(cond, 0.02, start_xy=tuple(sc.start[:2]), hull=pod.hull)
        r = simulate(sc, "ds-adrc", params=p, nav=cond, sensor=en)
        out[src] = (sc, r)
    return out


def test_the_triangle_quiets_the_leg_with_the_current_and_halves_the_cross_track(flights):
    figures = {}
    for src, (sc, r) in flights.items():
        log, m = r.log, r.metrics
        assert m.mission_complete
        assert max(m.reversals_per_min_port, m.reversals_per_min_stbd) <= 3.0, m
        assert m.saturation_fraction <= 0.02
        e, k = true_xtrack(sc, log), log["wp_index"].astype(int)
        true_ss = float(np.sqrt(np.mean(e[second_halves(k, range(1, len(sc.path)))] ** 2)))
        along = second_halves(k, [1])  # the leg to (50, 50), with the 0.5 m/s current
        figures[src] = m.xtrack_ss_m, true_ss, float(np.degrees(np.std(np.unwrap(log["psi"][along]))))
    (ss0, true0, psi0), (ss1, true1, psi1) = figures[0], figures[1]
    assert psi1 < 0.6 * psi0, figures
    assert ss1 < 0.6 * ss0, figures  # what the guidance steers by: the estimate's cross-track
    assert true1 < 0.8 * true0, figures  # the true one carries the estimator's drift besides
