"""uuv-sim's vertical plane (sitl.sim.depth_steps.DepthChannel through closed_loop.simulate): the
paper's case 2 at 3 m then 6 m, and a scenario's depths checked when it is read."""

from __future__ import annotations

import pytest

from autopilot.config import ConfigError
from sitl.scenarios.scenario import load_scenario, scenario_from_mapping
from sitl.sim.closed_loop import simulate


def test_the_paper_mission_at_depth_holds_its_depths_and_flies_the_same_horizontal_path():
    """The heave is decoupled (Fossen's form, as the paper's simplification): the horizontal
    figures are the 2-D scenario's to the digit; the depth within 0.1 m RMS of its reference, 6 m
    reached with under 5 % overshoot of the 3 m descent, the vertical thruster <= 3 reversals/min."""
    flat = simulate(load_scenario("paper-disturbance"), "ds-adrc", record=False)
    dive = simulate(load_scenario("paper-dive"), "ds-adrc", record=True)
    assert dive.metrics.mission_complete and dive.metrics.xtrack_ss_m == flat.metrics.xtrack_ss_m
    d = dive.depth
    assert d["depth_rms_m"] <= 0.1 and 6.0 <= d["depth_max_m"] <= 6.0 + 0.05 * 3.0
    assert d["vertical_reversals_per_min"] <= 3.0 and d["vertical_saturation"] == 0.0
    log = dive.log
    assert log["depth"][0] == 0.0 and max(log["depth_d"][~(log["depth_d"] != log["depth_d"])]) == 6.0
    assert "depth" in dive.summary() and flat.depth is None and "depth" not in flat.summary()


def test_a_scenarios_depths_are_one_per_waypoint_and_not_negative():
    base = {"path": [[10, 0], [20, 0]], "depths": [3]}
    with pytest.raises(ConfigError, match="depths: 1 given for 2 waypoints"):
        scenario_from_mapping(base, "s.yaml")
    with pytest.raises(ConfigError, match="depths"):
        scenario_from_mapping({**base, "depths": [3, -1]}, "s.yaml")
