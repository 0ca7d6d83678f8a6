"""uuv-tune's pure parts (sitl.bringup.tune) and the parameter files it writes (autopilot.param_files),
the MAVProxy one read back by pymavlink's own loader (what MAVProxy's `param load` runs)."""

import pytest
import yaml

from autopilot.config import Params, params_from_mapping
from autopilot.core.control.eso import heading_gains, surge_gains
from autopilot.param_files import to_mavproxy, to_qgc, to_yaml
from sitl.bringup.tune import candidates, choose, hull_sd, model_params, tune_campaign
from sitl.plant.sensors import load_nav
from sitl.scenarios.vehicle import load_vehicle, vehicle_from_mapping

P = Params()
CHOSEN = {"ADH_B0": 0.0451, "ADS_B0": 0.0197, "THR_ASTERN": 0.7, "ADH_K1": 1.5, "PILOT_CTRL": 0, "NAV_PRED": 1}


def test_the_observer_gains_of_a_bandwidth_are_the_shipped_defaults_at_theirs():
    assert heading_gains(6.5, P["ADH_DELTA"]) == pytest.approx(
        (P["ADH_BETA1"], P["ADH_BETA2"], P["ADH_BETA3"]), rel=1e-3
    )
    assert surge_gains(4.0, P["ADS_DELTA"]) == pytest.approx((P["ADS_BETA1"], P["ADS_BETA2"]), rel=1e-3)


def test_the_mavproxy_file_is_what_pymavlinks_loader_reads(tmp_path):
    from pymavlink.mavparm import MAVParmDict

    f = tmp_path / "tuned.parm"
    f.write_text(to_mavproxy(CHOSEN, "tuned by a test\nsecond line"))
    got = MAVParmDict()
    assert got.load(str(f), mav=None)  # MAVProxy's `param load` runs this with the vehicle's link
    assert {k: got[k] for k in CHOSEN} == pytest.approx(CHOSEN)


def test_the_qgc_file_has_qgcs_header_and_five_tab_columns_with_mavlink_types():
    text = to_qgc(CHOSEN, "tuned")
    lines = text.splitlines()
    assert lines[0] == "# Onboard parameters for Vehicle 1" and "# Vehicle-Id Component-Id Name Value Type" in lines
    rows = [line.split("\t") for line in lines if not line.startswith("#")]
    assert all(len(r) == 5 and r[:2] == ["1", "1"] for r in rows)
    types = {r[2]: int(r[4]) for r in rows}
    assert types["NAV_PRED"] == 6 and types["PILOT_CTRL"] == 6 and types["ADH_B0"] == 9  # INT32, REAL32
    assert {r[2]: float(r[3]) for r in rows} == pytest.approx(CHOSEN)


def test_the_yaml_file_loads_back_to_the_same_parameters():
    tree = yaml.safe_load(to_yaml(CHOSEN, "x"))
    p = params_from_mapping(tree, None, "tuned.yaml")
    assert {k: p[k] for k in CHOSEN} == pytest.approx(CHOSEN)
    with pytest.raises(KeyError, match="NOT_A_PARAM"):
        to_yaml({"NOT_A_PARAM": 1.0})


def test_candidate_0_is_the_mkii_defaults_and_the_rest_carry_the_vehicles_model():
    pod = load_vehicle("survey-pod")
    c = candidates(pod, P)
    assert c[0] == {"ADH_B0": P["ADH_B0"], "ADS_B0": P["ADS_B0"], "THR_ASTERN": 1.0}
    model = model_params(pod)  # no identified section: the hull's own b0
    assert model == {
        "ADH_B0": pytest.approx(pod.hull.b_yaw, rel=1e-4),
        "ADS_B0": pytest.approx(pod.hull.b_surge, rel=1e-4),
        "THR_ASTERN": 0.7,
    }
    assert all({k: cand[k] for k in model} == model for cand in c[1:]) and len(c) > 10
    for cand in c[1:]:
        w = cand["ADH_BETA1"] / 3.0
        assert (cand["ADH_BETA2"], cand["ADH_BETA3"]) == pytest.approx(heading_gains(w, P["ADH_DELTA"])[1:], rel=1e-3)
        assert cand["ADH_K1"] == cand["ADH_K2"]


def test_the_draws_spread_follows_the_identified_standard_errors():
    pod = load_vehicle("survey-pod")
    assert hull_sd(pod) == ()  # no identified section: taken as exact
    doc = {
        "hull": {"m": 48.0, "X_udot": -2.0, "N_r": 4.0},
        "identified": {"coefficients": {"m11": {"value": 50.0, "se": 0.5}, "N_r": {"value": 4.0, "se": 0.4}}},
    }
    sd = dict(hull_sd(vehicle_from_mapping(doc)))
    assert sd == pytest.approx({"X_udot": 0.25, "N_r": 0.1})  # m11's 0.5 kg on X_udot's 2 kg; 10 % of N_r


def row(ss, rev, sat=0.0, complete=1.0):
    return {"xtrack_ss_p95_m": ss, "reversals_per_min_p95": rev, "saturation_p95": sat, "complete_fraction": complete}


def test_the_choice_is_the_best_candidate_that_keeps_the_thrusters_healthy():
    rows = [row(0.05, 2.0), row(0.01, 9.0), row(0.02, 2.5), row(0.015, 2.9, sat=0.05), row(0.03, 1.0)]
    ch = choose(rows)
    assert ch.index == 2 and ch.feasible and ch.defaults is rows[0]  # 1 reverses, 3 saturates
    heavy = [row(0.05, 2.0, sat=0.04), row(0.02, 2.5, sat=0.035), row(0.01, 2.5, sat=0.06)]
    assert choose(heavy).index == 1  # saturating no more than the defaults on this hull is allowed
    none = choose([row(0.05, 2.0), row(0.01, 9.0), row(0.02, 5.0)])
    assert not none.feasible and none.index == 2  # the fewest reversals; the defaults never "win"
    assert choose([row(0.05, 2.0), row(0.01, 1.0, complete=0.9), row(0.02, 1.0)]).index == 2


def test_the_vehicles_own_parameters_run_under_every_candidate(tmp_path):
    """uuv-tune --config: the vehicle's parameters (its arm, its thrust) are every run's, each
    candidate's gains over them; the MkII's defaults leave nothing to carry."""
    import argparse

    from sitl.cli.uuv_sim import base_params
    from sitl.sim.campaign import Chunk, run_chunk

    mine = tmp_path / "mine.yaml"
    mine.write_text("mavlink: {sysid: 2}\nparams: {MIX_ARM: 0.3}\n")
    base = base_params(argparse.Namespace(config=[str(mine)], param=[]))
    pod, ideal = load_vehicle("survey-pod"), load_nav("ideal")
    camp = tune_campaign("survey-pod", pod, "paper-disturbance", ideal, 12, 1, base)
    assert camp.params == {"MIX_ARM": 0.3}
    assert tune_campaign("survey-pod", pod, "paper-disturbance", ideal, 12).params == {}
    assert run_chunk(camp, Chunk("paper-disturbance", "ds-adrc", 1, 0, 1))["complete"].all()
