"""Vehicle files (sitl.scenarios.vehicle) and uuv-identify's command line: bad input is refused by name."""

from dataclasses import replace

import pytest

from autopilot.config import ConfigError
from autopilot.core.model.hull import Hull
from sitl.cli.uuv_identify import main as identify_main
from sitl.scenarios.scenario import load_scenario
from sitl.scenarios.vehicle import load_vehicle, vehicle_from_mapping


def test_the_shipped_vehicles_load_and_the_mkii_is_table_1():
    assert load_vehicle("mkii").hull == Hull()
    pod = load_vehicle("survey-pod")
    assert pod.hull.m == 48.0 and pod.thrusters.astern_ratio == 0.7 and pod.thrusters.spin_down_s == 0.2


def test_a_vehicle_flies_in_a_scenario_under_the_scenarios_own_hull_entries():
    pod = load_vehicle("survey-pod")
    sc = pod.fly_in(load_scenario("paper-current"))
    assert sc.make_hull() == pod.hull and sc.thrusters == pod.thrusters
    own = pod.fly_in(replace(load_scenario("paper-current"), hull={"X_uu": 5.0}))
    assert own.make_hull().X_uu == 5.0 and own.make_hull().m == 48.0


@pytest.mark.parametrize(
    "doc, says",
    [
        ({"hull": {"m": 40.0}, "engine": {}}, "unknown section 'engine'"),
        ({"thrusters": {}}, "hull: expected a mapping"),
        ({"hull": {"m": -1.0}}, "hull.m"),
        ({"hull": {"X_uuu": 1.0}}, "unknown coefficient 'X_uuu'"),
        ({"hull": {}, "thrusters": {"astern_ratio": 1.5}}, "astern_ratio"),
        ({"hull": {}, "identified": 3}, "identified: expected a mapping"),
        ([1, 2], "expected a mapping"),
    ],
)
def test_a_bad_vehicle_file_is_refused_naming_what_is_wrong(doc, says):
    with pytest.raises(ConfigError, match=says.replace("(", r"\(").replace(")", r"\)")):
        vehicle_from_mapping(doc, "v.yaml")


def test_an_unknown_vehicle_name_lists_the_shipped_ones():
    with pytest.raises(ConfigError, match="shipped: mkii, survey-pod"):
        load_vehicle("submarine")


def test_uuv_identify_exits_2_with_the_reason(tmp_path, capsys):
    bad = tmp_path / "not-a-log.csv"
    bad.write_text("a,b\n1,2\n")
    assert identify_main([str(bad)]) == 2
    assert "missing t, psi" in capsys.readouterr().err
    assert identify_main([str(tmp_path / "absent.csv")]) == 2
    assert "absent.csv" in capsys.readouterr().err
    assert identify_main([str(bad), "--prior", "submarine"]) == 2
    assert "unknown vehicle 'submarine'" in capsys.readouterr().err


def test_the_autopilot_takes_its_hull_model_from_a_vehicle_file(tmp_path):
    from autopilot.runtime.settings import load_app_config

    assert load_app_config().hull == Hull()  # the MkII's by default
    cfg = tmp_path / "vehicle.yaml"
    cfg.write_text("vehicle: survey-pod\n")  # a shipped name
    assert load_app_config(cfg).hull == load_vehicle("survey-pod").hull
    (tmp_path / "mine.yaml").write_text("hull: {m: 55.0}\n")
    cfg.write_text("vehicle: mine.yaml\n")  # beside the config file
    assert load_app_config(cfg).hull.m == 55.0
    cfg.write_text("vehicle: nowhere.yaml\n")
    with pytest.raises(ConfigError, match="nowhere.yaml"):
        load_app_config(cfg)
    (tmp_path / "bad.yaml").write_text("thrusters: {}\n")
    cfg.write_text("vehicle: bad.yaml\n")
    with pytest.raises(ConfigError, match="bad.yaml: hull: expected a mapping"):
        load_app_config(cfg)
