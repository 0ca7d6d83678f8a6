"""The one parameter declaration and the YAML / scenario loaders: clear errors naming the field."""

import math

import pytest

from autopilot.config import PARAMS, SPECS, ConfigError, Params, load_yaml, params_from_mapping
from autopilot.resources import config_dir, config_file
from sitl.scenarios.scenario import load_scenario, scenario_from_mapping, scenario_names


def test_declarations_fit_mavlink_and_defaults_are_in_range():
    for s in PARAMS:
        assert 1 <= len(s.name) <= 16 and s.name == s.name.upper()
        assert s.min <= s.default <= s.max, s.name
        assert s.unit is not None and s.description
        if s.choices:
            assert s.integer and s.max == len(s.choices) - 1


def test_nested_dotted_and_mavlink_keys_are_the_same_setting():
    a = params_from_mapping({"guidance": {"lookahead_m": 4}})
    b = params_from_mapping({"guidance.lookahead_m": 4})
    c = params_from_mapping({"LOS_DELTA": 4})
    assert a["LOS_DELTA"] == b["LOS_DELTA"] == c["LOS_DELTA"] == 4.0


@pytest.mark.parametrize(
    "tree,needle",
    [
        ({"guidance": {"lookahead_m": "far"}}, "guidance.lookahead_m"),
        ({"guidance": {"lookahed_m": 3}}, "lookahed_m"),
        ({"pilot": {"controller": "lqr"}}, "pilot.controller: expected one of ds-adrc, dsc, pid"),
        ({"WP_RADIUS": -1}, "outside [0.1, 50]"),
        ({"ADH_ESO_SUB": 2.5}, "expected an integer"),
        ({"ADH_K1": math.nan}, "finite"),
        ({"ADH_K1": True}, "ADH_K1"),
        ({"guidance": 3}, None),
    ],
)
def test_bad_values_are_refused_with_the_field_named(tree, needle):
    with pytest.raises(ConfigError) as e:
        params_from_mapping(tree, source="my.yaml")
    assert "my.yaml" in str(e.value) or "guidance" in str(e.value)
    if needle:
        assert needle in str(e.value)


def test_params_are_immutable_and_replace_validates():
    p = Params()
    q = p.replace(LOS_DELTA=3.0)
    assert p["LOS_DELTA"] == SPECS["LOS_DELTA"].default and q["LOS_DELTA"] == 3.0
    with pytest.raises(ConfigError):
        p.replace(LOS_DELTA=1e9)
    with pytest.raises(ConfigError):
        p.replace(NO_SUCH=1.0)
    with pytest.raises(TypeError):
        p["LOS_DELTA"] = 2.0  # type: ignore[index]


def test_yaml_errors_name_file_and_line(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("guidance:\n  lookahead_m: [1,\n")
    with pytest.raises(ConfigError, match=r"bad.yaml.*line"):
        load_yaml(f)
    with pytest.raises(ConfigError, match="cannot read"):
        load_yaml(tmp_path / "missing.yaml")


def test_shipped_config_is_found_and_scenarios_load():
    assert (config_dir() / "vehicle" / "mkii.yaml").is_file()
    assert {"paper-current", "paper-disturbance", "calm"} <= set(scenario_names())
    s = load_scenario("paper-disturbance")
    assert s.path.shape == (7, 2) and s.environment.yaw_moment(5 * math.pi) == pytest.approx(0.2)
    assert s.params_for("dsc")["DSC_TAU"] == 0.4 and s.params_for("ds-adrc")["PILOT_CTRL"] == 0
    assert load_scenario(str(config_file("scenarios", "calm.yaml"))).name == "calm"


@pytest.mark.parametrize(
    "doc,needle",
    [
        ({"path": [[1, 2, 3]]}, "path"),
        ({"path": []}, "path"),
        ({"path": [[0, 1]], "start": {"x": 1}}, "start"),
        ({"path": [[0, 1]], "environment": {"current": {"speed_ms": -1}}}, "speed_ms"),
        ({"path": [[0, 1]], "environment": {"wind": 3}}, "wind"),
        ({"path": [[0, 1]], "controller_params": {"mpc": {}}}, "controller_params"),
        ({"path": [[0, 1]], "params": {"LOS_DELTA": 0}}, "LOS_DELTA"),
        ({"path": [[0, 1]], "hull": {"m": -3}}, "hull.m"),
        ({"path": [[0, 1]], "colour": "red"}, "colour"),
    ],
)
def test_bad_scenarios_are_refused_with_the_field_named(doc, needle):
    with pytest.raises(ConfigError, match=needle):
        scenario_from_mapping(doc, "s.yaml")
    with pytest.raises(ConfigError, match="unknown scenario"):
        load_scenario("no-such-scenario")


def test_parameter_reference_in_docs_is_current():
    from pathlib import Path

    from autopilot.config import parameter_reference

    doc = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"
    assert doc.read_text() == parameter_reference(), "run: python -m autopilot.config > docs/parameters.md"


def test_scenario_faults_are_validated():
    base = {"path": [[0, 1]]}
    s = scenario_from_mapping(
        {**base, "faults": {"nav_dropout": [[10, 5]], "esc_dead": {"stbd": 30}, "can_drop": 0.05}}
    )
    assert s.faults == {"nav_dropout": [(10.0, 5.0)], "esc_dead": {"stbd": 30.0}, "can_drop": 0.05}
    for bad, needle in (
        ({"can_drop": 2}, "can_drop"),
        ({"esc_dead": {"left": 1}}, "esc_dead"),
        ({"nav_dropout": [[1]]}, "nav_dropout"),
        ({"lightning": 1}, "faults"),
    ):
        with pytest.raises(ConfigError, match=needle):
            scenario_from_mapping({**base, "faults": bad})
