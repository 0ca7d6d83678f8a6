"""DS-ADRC on thrusters that spin down slower than up (sitl.plant.thrusters: 0.1 s up, 0.3 s down), the
paper's case 2: told the command as what acted, the heading observer takes every turn's lag for
a disturbance and the loop reverses the thrusters tens of times a minute; told the motors' lag
(THR_TAU_UP / THR_TAU_DN, core.model.thrust_lag) the thrusters stay calm. Measured (bench/bench_thrusters.py,
ideal nav): 29.1 against 1.4 hard reversals per minute, steady cross-track 0.0210 against 0.0109 m;
under the dvl preset 13.1 against 3.1 per minute."""

from dataclasses import replace

import pytest

from sitl.plant.sensors import load_nav
from sitl.plant.thrusters import ThrusterSpec
from sitl.scenarios.scenario import load_scenario
from sitl.sim.closed_loop import simulate

LAG = {"THR_TAU_UP": 0.1, "THR_TAU_DN": 0.3}


def _fly(nav: str, told: dict):
    sc = load_scenario("paper-disturbance")
    sc = replace(sc, thrusters=ThrusterSpec(time_constant_s=0.1, spin_down_s=0.3), nav=load_nav(nav))
    m = simulate(sc, "ds-adrc", params=sc.params_for("ds-adrc").replace(**told), record=False).metrics
    return m, max(m.reversals_per_min_port, m.reversals_per_min_stbd)


@pytest.mark.parametrize("nav, calm_max, ss_max", [("ideal", 2.0, 0.013), ("dvl", 4.0, 0.025)])
def test_the_observers_told_the_motors_lag_keep_the_thrusters_calm(nav, calm_max, ss_max):
    m0, rev0 = _fly(nav, {})
    m1, rev1 = _fly(nav, LAG)
    assert m0.mission_complete and m1.mission_complete
    assert rev0 > 10.0, rev0  # the lag unknown: the heading loop swings the thrusters
    assert rev1 <= calm_max, (rev0, rev1)
    assert m1.xtrack_ss_m <= ss_max and m1.saturation_fraction <= 0.005, m1
