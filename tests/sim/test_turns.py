"""Planner polylines flown in uuv-sim (calm, ideal navigation, DS-ADRC): on corner arcs the
thrusters stay calm and the vehicle keeps to the planned corner path (issue targets); on the
polyline's legs the chorded U-turn swings the thrusters (what the arcs are for)."""

import pytest

from autopilot.config import Params
from sitl.scenarios.turns import cases, scenario, u_turn
from sitl.sim.closed_loop import simulate

CASES = cases()


@pytest.mark.parametrize("name", list(CASES))
def test_corner_arcs_keep_the_thrusters_calm_and_the_vehicle_on_the_planned_path(name):
    m = simulate(scenario(CASES[name]), "ds-adrc", record=False).metrics
    assert m.mission_complete
    assert m.reversals_per_min_port <= 3.0 and m.reversals_per_min_stbd <= 3.0
    assert m.saturation_fraction <= 0.02
    assert m.xtrack_ss_m <= 0.05  # on the straights
    assert m.xtrack_turn_rms_m <= 0.15  # on the arcs, against the planned corner path


def test_the_polyline_s_legs_swing_the_thrusters_at_every_chord():
    m = simulate(scenario(u_turn(2.0)), "ds-adrc", params=Params().replace(WP_FILLET=0), record=False).metrics
    assert max(m.reversals_per_min_port, m.reversals_per_min_stbd) > 10.0
    assert m.xtrack_turn_rms_m != m.xtrack_turn_rms_m  # NaN: no arcs on the polyline
