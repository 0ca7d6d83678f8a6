"""Closed loop under real navigation: what the thrusters feel, per nav preset (the issue's limits).

On the code before navigation timing was handled, the README's own scenario limit-cycled the
thrusters between full ahead and full astern (DS-ADRC under `ins`: 214 hard reversals per
minute, 21 % of steps saturated; `dvl`: 128 per minute, 77 % saturated). The limits asserted
here are the targets: <= 3 hard reversals per minute per thruster, <= 2 % of steps at a limit,
cross-track steady state <= 0.01 / 0.015 / 0.03 m and no worse than the PID's.
Measured (defaults, paper-disturbance): ideal 0.0096 m 1.4/min, ins 0.0112 m 2.1/min,
dvl 0.0200 m 2.5/min; PID 0.0196 / 0.0206 / 0.0366 m.
"""

from __future__ import annotations

import pytest

from autopilot.config import load_yaml, params_from_mapping
from autopilot.resources import config_file
from sitl.plant.sensors import PRESETS, nav_conditions
from sitl.scenarios.scenario import load_scenario
from sitl.sim.closed_loop import simulate

SS_LIMIT = {"ideal": 0.01, "ins": 0.015, "dvl": 0.03}


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-disturbance")


@pytest.mark.parametrize("preset", ["ideal", "ins", "dvl"])
def test_ds_adrc_keeps_the_thrusters_healthy_under_each_nav_preset(scenario, preset):
    m = simulate(scenario, "ds-adrc", record=False, nav=PRESETS[preset]).metrics
    pid = simulate(scenario, "pid", record=False, nav=PRESETS[preset]).metrics
    assert m.mission_complete
    assert m.reversals_per_min_port <= 3.0 and m.reversals_per_min_stbd <= 3.0, m
    assert m.saturation_fraction <= 0.02
    assert m.xtrack_ss_m <= SS_LIMIT[preset]
    assert m.xtrack_ss_m <= pid.xtrack_ss_m


def test_the_paper_form_limit_cycles_with_one_tick_of_latency(scenario):
    """What the defaults fixed: eq. 12-33 as printed (every tick's nav taken as new and current,
    observers at ~100 rad/s) under the `ins` preset swing the thrusters end to end."""
    paper = params_from_mapping(load_yaml(config_file("params", "perfect-nav.yaml")))
    m = simulate(scenario, "ds-adrc", params=paper, record=False, nav=PRESETS["ins"]).metrics
    assert m.reversals_per_min > 50.0 and m.saturation_fraction > 0.1


def test_bottom_lock_lost_for_ten_seconds_is_ridden_through(scenario):
    nav = nav_conditions({"preset": "dvl", "bottom_lock_lost": [[90.0, 10.0], [200.0, 10.0]]})
    m = simulate(scenario, "ds-adrc", record=False, nav=nav).metrics
    assert m.mission_complete and m.reversals_per_min <= 3.0 and m.xtrack_ss_m <= 0.05


def test_timestamps_are_what_copes_with_latency(scenario):
    """The same gains without timestamps (NAV_PRED = 0) under 60 ms of latency and a 5 Hz DVL
    (measured: 0.011 m but 18 reversals/min) against with them (0.022 m, 1.4/min): the timing,
    not only the lower observer gains, is what keeps the thrusters healthy."""
    nav = nav_conditions({"velocity_rate_hz": 5.0, "velocity_latency_s": 0.06, "latency_s": 0.06, "name": "slow"})
    timed = simulate(scenario, "ds-adrc", record=False, nav=nav).metrics
    blind = simulate(
        scenario, "ds-adrc", params=scenario.params_for("ds-adrc").replace(NAV_PRED=0), record=False, nav=nav
    ).metrics
    assert blind.reversals_per_min > 6.0
    assert timed.reversals_per_min <= 3.0 and timed.xtrack_ss_m <= 0.03


@pytest.mark.parametrize("latency_s", [0.0, 0.06])
def test_every_channel_at_5_hz_with_noise_keeps_the_thrusters_calm(scenario, latency_s):
    """Heading, position and velocity from one 5 Hz source (an INS, or a DVL's own dead
    reckoning), 0.5 deg and 0.02 m/s of noise. Without the observers scheduled by the measured
    interval and noise (NAV_SCHED = 0) the heading ESO at 6.5 rad/s passes the noise to the
    thrusters: 59 hard reversals per minute measured; with it <= 6 and xtrack_ss <= 0.05 m
    (measured 2.3-3.7 / 0.038-0.046 m)."""
    nav = nav_conditions(
        {
            "preset": "dvl",
            "rate_hz": 5.0,
            "latency_s": latency_s,
            "velocity_latency_s": latency_s,
            "heading_sigma_deg": 0.5,
            "velocity_sigma_ms": 0.02,
            "name": "slow",
        }
    )
    m = simulate(scenario, "ds-adrc", record=False, nav=nav).metrics
    assert m.mission_complete
    assert m.reversals_per_min_port <= 6.0 and m.reversals_per_min_stbd <= 6.0, m
    assert m.saturation_fraction <= 0.02 and m.xtrack_ss_m <= 0.05, m
    if latency_s == 0.0:
        fixed = scenario.params_for("ds-adrc", None).replace(NAV_SCHED=0)
        bad = simulate(scenario, "ds-adrc", params=fixed, record=False, nav=nav).metrics
        assert bad.reversals_per_min > 20.0, bad
