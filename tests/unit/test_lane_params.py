"""Parameters that differ lane by lane (autopilot.config.LaneParams): checked as the parameters
are, and a lane of a batch of mixed gain sets flies bitwise as it does with its own Params."""

from dataclasses import asdict, replace

import numpy as np
import pytest

from autopilot.config import LANE_PARAMS, ConfigError, LaneParams, Params
from autopilot.core.lanes.backend import REFERENCE
from autopilot.core.model.mixer import Mixer
from sitl.plant.sensors import PRESETS
from sitl.scenarios.scenario import load_scenario
from sitl.sim import compiled_pilot
from sitl.sim.counter_rng import LaneNoise

# three gain sets as uuv-tune flies them: the MkII's, and two with another observer, surfaces,
# TD, sideslip source and filter, b0 and astern ratio (sitl.bringup.tune.candidates)
SETS = (
    {},
    {"ADH_BETA1": 13.5, "ADH_BETA2": 12.8, "ADH_BETA3": 8.9, "ADH_K1": 1.0, "ADH_K2": 1.0, "ADH_TD_R": 0.3,
     "ADH_B0": 0.045, "ADS_B0": 0.02, "THR_ASTERN": 0.7, "LOS_SS_SRC": 1, "LOS_SS_TAU": 2.0},
    {"ADH_K1": 1.5, "ADH_K2": 1.5, "ADH_TD_R": 0.5, "ADH_B0": 0.05, "THR_ASTERN": 0.8},
)  # fmt: skip


def test_only_the_lane_parameters_may_differ_and_each_value_is_checked():
    with pytest.raises(ConfigError, match="WP_SPEED: cannot differ lane by lane"):
        LaneParams(Params(), {"WP_SPEED": [1.0, 2.0]})
    with pytest.raises(ConfigError, match=r"ADH_K1\[1\]"):
        LaneParams(Params(), {"ADH_K1": [1.0, -5.0]})
    with pytest.raises(ConfigError, match="ADH_K2: 3 lanes, the others have 2"):
        LaneParams(Params(), {"ADH_K1": [1.0, 2.0], "ADH_K2": [1.0, 2.0, 3.0]})
    p = LaneParams(Params(), {"ADH_K1": [1.0, 2.0], "LOS_SS_SRC": [0, 1]})
    assert p.n == 2 and list(p["ADH_K1"]) == [1.0, 2.0] and p["WP_SPEED"] == Params()["WP_SPEED"]
    q = p.replace(WP_SPEED=1.2, ADH_K1=3.0)  # a name set for all no longer differs
    assert q["WP_SPEED"] == 1.2 and q["ADH_K1"] == 3.0 and list(q["LOS_SS_SRC"]) == [0.0, 1.0]
    with pytest.raises(ConfigError, match="LOS_SS_SRC differs lane by lane"):
        p.choice("LOS_SS_SRC")
    assert p.choice("LOS_LAW") == Params().choice("LOS_LAW")


def test_a_sideslip_filter_off_in_some_lanes_only_is_refused_by_name():
    from autopilot.core.guidance.los import WaypointGuidance

    with pytest.raises(ConfigError, match="LOS_SS_TAU"):
        WaypointGuidance(LaneParams(Params(), {"LOS_SS_TAU": [0.0, 0.5]}))


@pytest.mark.parametrize("astern", [1.0, 0.7])
@pytest.mark.parametrize("reverse_max", [1.0, 0.2])
def test_the_compiled_mixer_with_an_astern_ratio_a_lane_is_the_reference_bitwise(astern, reverse_max):
    rng = np.random.default_rng(3)
    tau_u, tau_r = rng.uniform(-200, 200, 400), rng.uniform(-60, 60, 400)
    tau_u[5], tau_r[9] = np.nan, np.inf
    ratios = np.where(np.arange(400) % 2 == 0, 1.0, astern)
    ref = Mixer(LaneParams(Params(), {"THR_ASTERN": ratios})).mix(tau_u, tau_r, reverse_max)
    got = Mixer(LaneParams(Params(), {"THR_ASTERN": ratios}), compiled_pilot.lane_backend()).mix(
        tau_u, tau_r, reverse_max
    )
    for name, a in asdict(ref).items():
        assert np.array_equal(a, asdict(got)[name]), name
    # and each lane as a mixer of its own ratio gives
    for j in (0, 1, 5, 9):
        own = Mixer(Params({"THR_ASTERN": float(ratios[j])})).mix(float(tau_u[j]), float(tau_r[j]), reverse_max)
        assert own.rpm_port == ref.rpm_port[j] and own.thrust_stbd_n == ref.thrust_stbd_n[j]
        assert bool(own.saturated) == bool(ref.saturated[j])


@pytest.mark.parametrize("backend", ["compiled", "reference"])
def test_a_lane_of_mixed_gain_sets_flies_as_it_does_with_its_own_params(backend):
    """Each lane of one batch flying SETS (DVL navigation: the timed observers and their
    schedule, the triangle's sideslip beside the measured one) gives, bitwise, the figures the
    same lane gives in a batch of the same lanes all flying its set's own Params. (The same
    batch shape: a one-lane batch's figures sum its records in another order, ~1e-16 apart.)"""
    from sitl.sim.closed_loop import simulate_batch

    if backend == "compiled" and not compiled_pilot.AVAILABLE:
        pytest.skip("numba is not here")
    lanes = compiled_pilot.lane_backend() if backend == "compiled" else REFERENCE
    sc = replace(load_scenario("paper-disturbance"), max_time_s=40.0)
    base = sc.params_for("ds-adrc")
    n = len(SETS)
    speed, direction = np.array([0.3, 0.2, 0.4]), np.array([0.5, 2.0, 4.0])
    kw = dict(nav=PRESETS["dvl"], lanes=lanes)
    mixed = LaneParams(base, {k: [s.get(k, base[k]) for s in SETS] for k in LANE_PARAMS})
    together = simulate_batch(sc, "ds-adrc", speed, direction, params=mixed, nav_noise=LaneNoise(5, np.arange(n)), **kw)
    together = together.metrics
    noise = LaneNoise(5, np.arange(n))
    for j, gains in enumerate(SETS):
        alone = simulate_batch(
            sc, "ds-adrc", speed, direction, params=base.replace(**gains), nav_noise=noise, **kw
        ).metrics[j]
        a, b = asdict(together[j]), asdict(alone)
        assert a.keys() == b.keys()
        for key in a:
            assert a[key] == b[key] or (a[key] != a[key] and b[key] != b[key]), (j, key)
    # the sets differ where it shows: not three copies of one vehicle
    assert len({m.xtrack_rms_m for m in together}) == n
