"""uuv-sim's vertical plane (sitl.sim.depth_steps.DepthChannel through closed_loop.simulate): the
paper's case 2 at 3 m then 6 m, and a scenario's depths checked when it is read."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.config import ConfigError, Params
from autopilot.core.model.heave import HEAVE_COEFFICIENTS, Heave
from sitl.scenarios.scenario import load_scenario, scenario_from_mapping
from sitl.sim.closed_loop import simulate, simulate_batch
from sitl.sim.counter_rng import LaneNoise
from sitl.sim.depth_steps import DepthChannel, DepthLanes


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


def _legs(t: float) -> int:
    """Leg 1 (towards a waypoint at depth 0: keep the surface) for 20 s, then 2 (3 m), then 3 (1 m) at 60 s."""
    return 1 if t < 20.0 else 2 if t < 60.0 else 3


def test_each_lane_of_a_batch_dives_as_one_vehicle_with_its_heave():
    """DepthLanes against DepthChannel, noise-free so the two are the same arithmetic: lane j
    (nominal, heavier added mass, less damping and twice the buoyancy) follows the one vehicle
    with lane j's heave to 1e-6 m, through the surface held (thruster off), a lane engaged from
    the surface 20 s in, and a climb. Lanes engaged later than others observe from other times."""
    p = Params()
    depths = np.array([0.0, 3.0, 1.0])
    factors = {
        "Z_wdot": np.array([1.0, 1.3, 1.0]),
        "Z_w": np.array([1.0, 1.0, 0.7]),
        "net_buoyancy_n": np.array([1.0, 1.0, 2.0]),
    }
    heave = Heave()
    lanes = DepthLanes(p, depths, heave.scaled(factors), LaneNoise(1, np.arange(3)), noise_m=0.0)
    ones = [
        DepthChannel(p, depths, heave.scaled({k: float(v[j]) for k, v in factors.items()}), noise_m=0.0)
        for j in range(3)
    ]
    alive = np.ones(3, bool)
    z = np.zeros((4500, 3))
    for k in range(4500):
        t = k * 0.02
        lanes.step(t, np.full(3, _legs(t)), alive)
        for j, one in enumerate(ones):
            one.step(t, _legs(t))
            z[k, j] = one.z
        assert np.allclose(lanes.z, z[k], atol=1e-6, rtol=0.0), t
        if k == 999:  # on the surface, asked for it: off
            assert np.all(z[k] == 0.0) and np.all(lanes.thruster.rpm == 0.0)
    assert np.all(np.abs(z[2999] - 3.0) < 0.05) and np.all(np.abs(z[-1] - 1.0) < 0.05)
    for j, f in enumerate(lanes.health.lane_figures()):  # the climb's designed reversals, counted alike
        assert f.reversals == ones[j].keep.health.figures().reversals


def test_a_batchs_lanes_take_their_legs_depth_however_the_legs_array_is_kept():
    """The depths DepthLanes holds for a leg array follow the legs whether the caller replaces its
    array at a waypoint (as the LOS guidance does) or changes it in place; 0 keeps the depth of
    the waypoint before, and a leg past the last takes the last."""
    lanes = DepthLanes(Params(), np.array([2.0, 0.0, 5.0]), Heave(), LaneNoise(1, np.arange(3)))
    leg = np.array([1, 1, 2])
    assert lanes._leg_depths(leg).tolist() == [2.0, 2.0, 2.0]
    assert lanes._leg_depths(leg).tolist() == [2.0, 2.0, 2.0]  # (the same array, unchanged)
    leg[0] = 3
    assert lanes._leg_depths(leg).tolist() == [5.0, 2.0, 2.0]  # (changed in place)
    assert lanes._leg_depths(np.array([3, 4, 1])).tolist() == [5.0, 5.0, 2.0]  # (replaced)


def test_a_batch_at_depth_reports_each_lanes_depth_and_flies_the_2d_batch():
    """simulate_batch on paper-dive: every lane completes, its horizontal figures those of the
    2-D batch (heave decoupled), its depth within 0.1 m RMS of its reference at +-30 % heave."""
    s = replace(load_scenario("paper-dive"), max_time_s=400.0)
    n = 4
    cur, dirs = np.full(n, 0.3), np.linspace(0.0, math.pi, n)
    rng = np.random.default_rng(3)
    factors = {k: rng.uniform(0.7, 1.3, n) for k in HEAVE_COEFFICIENTS}
    dive = simulate_batch(s, "ds-adrc", cur, dirs, heave_factors=factors)
    flat = simulate_batch(replace(s, depths=None), "ds-adrc", cur, dirs)
    assert flat.depth is None and len(dive.depth) == n
    for m, f, d in zip(dive.metrics, flat.metrics, dive.depth):
        assert m.legs_reached == f.legs_reached and m.xtrack_ss_m == f.xtrack_ss_m
        assert d["depth_rms_m"] <= 0.1 and 5.9 <= d["depth_max_m"] <= 6.15
        assert d["vertical_reversals_per_min"] <= 3.0 and d["vertical_saturation"] == 0.0


def test_a_batchs_compiled_depth_loop_is_the_numpy_reference():
    """DepthLanes on numba's kernels (the heading observer's catch-up and chain prediction, the
    TD bounded both sides, climbing slower than it dives) against the numpy reference, with noise,
    through the surface, a dive and a climb: the same depths to 1e-9 m."""
    pytest.importorskip("numba")
    from autopilot.core.lanes.backend import REFERENCE
    from sitl.sim.compiled_pilot import lane_backend

    p, depths = Params().replace(DEPTH_SPD_UP=0.08), np.array([0.0, 3.0, 1.0])
    heave = Heave().scaled({"Z_w": np.array([0.8, 1.0, 1.2, 1.3])})
    ref, fast = (DepthLanes(p, depths, heave, LaneNoise(5, np.arange(4)), lanes=b) for b in (REFERENCE, lane_backend()))
    assert fast.loop.lanes is not REFERENCE
    alive = np.ones(4, bool)
    for k in range(4500):
        t = k * 0.02
        ref.step(t, np.full(4, _legs(t)), alive)
        fast.step(t, np.full(4, _legs(t)), alive)
        assert np.allclose(fast.z, ref.z, atol=1e-9, rtol=0.0), t
    assert np.all(np.abs(ref.z - 1.0) < 0.05)


@pytest.mark.parametrize("block", [1 << 19, 7 * 300])
def test_a_batchs_depth_figures_are_each_lanes_own_figures(block, monkeypatch):
    """depth_lane_figures (the lanes of one length summed at once, the others a lane at a time)
    gives every lane exactly what depth_figures gives its own log: lanes of any length, several
    of the same length, references unknown for a while."""
    from autopilot.core.vehicle.thruster_health import ThrusterHealth
    from sitl.sim import closed_loop
    from sitl.sim.closed_loop import depth_figures, depth_lane_figures

    monkeypatch.setattr(closed_loop, "FIGURE_BLOCK", block)  # (all lanes in one block, or 7 a block)
    rng = np.random.default_rng(1)
    rows, n = 300, 50
    z = rng.normal(3.0, 0.1, (rows, n)).astype(np.float32)
    ref = rng.normal(3.0, 0.1, (rows, n)).astype(np.float32)
    ref[:20, ::3], ref[:, 7] = np.nan, np.nan  # before the loop engaged; never engaged
    length = rng.integers(1, rows + 1, n)
    length[4], length[5] = 0, rows
    length[20:30], length[31:35] = rows, 17
    health = ThrusterHealth(10.0, 0.02, n)
    for _ in range(100):
        health.update(rng.normal(0.0, 5.0, n), np.zeros(n), None, True)
    lanes = depth_lane_figures(z, ref, length, health)
    own = [
        depth_figures(np.c_[z[: length[j], j], ref[: length[j], j]].astype(float), f)
        for j, f in enumerate(health.lane_figures())
    ]
    assert lanes == own
    assert lanes[7]["depth_rms_m"] is None and lanes[4]["depth_max_m"] is None


def test_the_depth_benchs_parts_nest_inside_the_depth_plane_and_both_planes_move_lane_arrays():
    """bench/bench_depth.py --parts (its own process): every part of the depth plane was timed
    in place, each within the part it belongs to (the sensor's noise within the sensor, the
    catch-up and the law's kernel within the loop, the four parts within the plane), and the
    kernels' lane arrays were counted for both planes."""
    import re
    import subprocess
    import sys
    from pathlib import Path

    bench = Path(__file__).resolve().parents[2] / "bench" / "bench_depth.py"
    out = subprocess.run(
        [sys.executable, str(bench), "--parts", "20"], capture_output=True, text=True, timeout=300, check=True
    ).stdout
    us = {m[1].strip(): float(m[2]) for m in re.finditer(r"^ {2,}(\S.*?)\s+([\d.]+)$", out, re.M)}
    plane, sensor, loop = us["depth plane"], us["pressure sensor"], us["depth loop"]
    assert (
        us["its noise (10 Hz)"] <= sensor
        and us["observer catch-up (10 Hz)"] + us["TD, prediction, law (one kernel)"] <= loop
    )
    assert 0.0 < sensor + loop + us["thruster and heave"] + us["thruster health"] <= plane
    assert min(us.values()) > 0.0
    moved = re.search(r"horizontal ([\d.e-]+) MB, depth ([\d.e-]+) MB", out)
    assert moved and float(moved[1]) > 0.0 and float(moved[2]) > 0.0
