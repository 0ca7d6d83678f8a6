"""Closed loop on the paper's scenarios: the claims of the paper as numbers.

Thresholds are the measured values (uuv-sim, defaults, ideal navigation) with margin:
  DS-ADRC xtrack_ss 0.0096 m in both cases; DSC 0.0082 m (current) and 0.096 m (disturbance);
  PID 0.020 m; DS-ADRC with a 1.0 N m disturbance 0.0099 m.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.config import Params, load_yaml, params_from_mapping
from autopilot.resources import config_file
from sitl.plant.environment import YawDisturbance
from sitl.scenarios.scenario import load_scenario
from sitl.sim.closed_loop import monte_carlo_inputs, simulate, simulate_batch


@pytest.fixture(scope="module")
def runs():
    out = {}
    for sc in ("paper-current", "paper-disturbance"):
        s = load_scenario(sc)
        for c in ("ds-adrc", "dsc", "pid"):
            out[sc, c] = simulate(s, c, record=False).metrics
    return out


def test_every_paper_run_completes(runs):
    for key, m in runs.items():
        assert m.mission_complete, key
        assert m.legs_reached == 7


def test_ds_adrc_converges_in_both_cases(runs):
    for sc in ("paper-current", "paper-disturbance"):
        assert runs[sc, "ds-adrc"].xtrack_ss_m < 0.012
        assert runs[sc, "ds-adrc"].chatter_fraction < 0.02


def test_dsc_matches_in_current_and_fails_under_the_disturbance(runs):
    # paper claim 1: with current only the two are close
    assert runs["paper-current", "dsc"].xtrack_ss_m < 0.015
    # paper claim 2: the unmodelled moment leaves DSC with an error, DS-ADRC with none
    assert runs["paper-disturbance", "dsc"].xtrack_ss_m > 0.05
    assert runs["paper-disturbance", "dsc"].xtrack_ss_m > 5 * runs["paper-disturbance", "ds-adrc"].xtrack_ss_m


def test_ds_adrc_beats_pid(runs):
    for sc in ("paper-current", "paper-disturbance"):
        assert runs[sc, "ds-adrc"].xtrack_ss_m < 0.5 * runs[sc, "pid"].xtrack_ss_m


def test_a_five_times_larger_moment_is_still_rejected():
    s = load_scenario("paper-disturbance")
    s = replace(s, environment=replace(s.environment, disturbances=(YawDisturbance(1.0, 20 * math.pi),)))
    m = simulate(s, "ds-adrc", record=False).metrics
    assert m.mission_complete and m.xtrack_ss_m < 0.02


def test_single_euler_step_eso_chatters_and_substeps_do_not():
    # eq. 14 by one forward-Euler step of 0.02 s with the paper's observer gains (beta 100/300/1000):
    # the fast observer pole sits at -0.80 and the thrust commands saw-tooth on ~11 % of the
    # steps; four substeps: ~0.5 %
    s = load_scenario("paper-disturbance")
    fast = params_from_mapping(load_yaml(config_file("params", "perfect-nav.yaml")))
    one = simulate(s, "ds-adrc", params=fast.replace(ADH_ESO_SUB=1, ADS_ESO_SUB=1), record=False).metrics
    four = simulate(s, "ds-adrc", params=fast, record=False).metrics
    assert one.chatter_fraction > 0.05
    assert four.chatter_fraction < 0.2 * one.chatter_fraction


def test_without_sideslip_compensation_the_current_leaves_an_offset():
    s = replace(load_scenario("paper-current"), max_time_s=120.0)
    m = simulate(s, "ds-adrc", params=Params().replace(LOS_SS_U0=2.9, LOS_SS_U1=3.0), record=False).metrics
    # the crab angle the LOS law does not know: eps ~ Delta tan(beta_crab), metres, not mm
    assert m.xtrack_ss_m > 0.5


def test_batch_lanes_reproduce_the_single_vehicle_run():
    s = load_scenario("paper-disturbance")
    n = 3
    b = simulate_batch(s, "ds-adrc", np.full(n, 0.5), np.full(n, math.pi / 4))
    one = simulate(s, "ds-adrc", record=False).metrics
    for m in b.metrics:
        assert m.mission_complete and m.duration_s == pytest.approx(one.duration_s, abs=0.2)
        assert m.xtrack_ss_m == pytest.approx(one.xtrack_ss_m, rel=0.05)  # 10 Hz vs 50 Hz sampling


def test_small_monte_carlo_completes():
    s = load_scenario("paper-disturbance")
    speed, direction, factors = monte_carlo_inputs(16, seed=7)
    b = simulate_batch(s, "ds-adrc", speed, direction, factors)
    ss = np.array([m.xtrack_ss_m for m in b.metrics])
    assert all(m.mission_complete for m in b.metrics)
    assert np.percentile(ss, 95) < 0.05


def test_a_run_leaves_the_objects_before_it_out_of_the_collectors_passes_and_undoes_that():
    """Frozen during the run (a full collection walks only the run's own objects), as before it
    after, also when the run fails."""
    import gc

    sc = replace(load_scenario("paper-disturbance"), max_time_s=0.5)
    speed, direction, factors = monte_carlo_inputs(3, 1)
    seen = []

    def yaw(t):
        seen.append(gc.get_freeze_count())
        if t > 0.3 and fail:
            raise RuntimeError("a disturbance that fails")
        return np.zeros(3)

    assert gc.get_freeze_count() == 0
    fail = False
    simulate_batch(sc, "ds-adrc", speed, direction, factors, yaw_moment=yaw)
    assert min(seen) > 0 and gc.get_freeze_count() == 0
    fail = True
    with pytest.raises(RuntimeError, match="fails"):
        simulate_batch(sc, "ds-adrc", speed, direction, factors, yaw_moment=yaw)
    assert gc.get_freeze_count() == 0
