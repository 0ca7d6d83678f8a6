"""sitl.sim.compiled_metrics against sitl.sim.metrics' numpy blocks: every figure of every lane
bitwise equal (NaN to NaN, None to None), on made-up blocks that reach each branch and on a real
batch's records."""

import math
from dataclasses import asdict, replace

import numpy as np
import pytest

from sitl.plant import compiled_model
from sitl.sim import compiled_metrics, metrics
from sitl.sim.metrics import CHATTER_STEP_N, SETTLE_BAND_M, _block_metrics

pytestmark = pytest.mark.skipif(not compiled_model.AVAILABLE, reason="numba not installed (pip install .[jit])")


def same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, list | tuple):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


def block(rng, rows: int, n: int, n_waypoints: int):
    """Records as a batch keeps them (float32, int16 legs, (rows, n, 2) thrust), with what each
    figure's branches need: legs entered and not, cross-track in and out of the settling band,
    arcs, NaN records, saturation, saw-tooth thrust, lanes of 0, 1, 2, 3 and all rows."""
    eps = rng.normal(0.0, 0.3, (rows, n)).astype(np.float32)
    eps[rows // 2 :] *= 0.1  # settled in the second half, for most lanes
    k = np.sort(rng.integers(0, n_waypoints, (rows, n)), axis=0).astype(np.int16)
    tau_u = rng.normal(20.0, 3.0, (rows, n)).astype(np.float32)
    tau_r = rng.normal(0.0, 5.0, (rows, n)).astype(np.float32)
    thrust = rng.normal(0.0, 30.0, (rows, n, 2)).astype(np.float32)
    saturated = rng.uniform(size=(rows, n)) < 0.05
    arc = rng.uniform(size=(rows, n)) < 0.2
    length = rng.integers(0, rows + 1, n)
    length[:5] = (0, 1, 2, 3, rows)[:n]
    k[:, 1] = 0  # a lane that never left the first leg
    if n > 3:
        tau_u[:, 2] = 0.0  # a steady surge force of 0: its overshoot is NaN
        thrust[::2, 3] += 5.0  # a saw-tooth
    if n > 6:
        eps[rows // 3, 6] = np.nan
        tau_u[rows // 2 + 1, 6] = np.nan
        tau_r[rows // 2 + 2, 6] = np.nan
    complete = rng.uniform(size=n) < 0.5
    return eps, k, tau_u, tau_r, thrust, saturated, length, complete, arc


@pytest.mark.parametrize(("rows", "n", "n_waypoints"), [(40, 2, 3), (200, 7, 6), (301, 64, 9), (5, 5, 2)])
def test_every_figure_of_every_lane_equals_the_numpy_blocks(rows, n, n_waypoints):
    rng = np.random.default_rng(rows * n)
    eps, k, tau_u, tau_r, thrust, saturated, length, complete, arc = block(rng, rows, n, n_waypoints)
    leg = (eps * 1.1).astype(np.float32)
    args = (0.1, eps, k, tau_u, tau_r, thrust, saturated, length, complete, n_waypoints, arc & True, leg)
    with np.errstate(invalid="ignore"):
        ref = _block_metrics(*args)
    got = compiled_metrics.block_metrics(*args, SETTLE_BAND_M, CHATTER_STEP_N)
    assert ref.keys() == got.keys()
    for key in ref:
        for j in range(n):
            assert same(ref[key][j], got[key][j]), (key, j, ref[key][j], got[key][j])
    if n >= 7:  # (the larger blocks reach every settling branch)
        settles = [s for lane in got["settle_s"] for s in lane]
        assert None in settles and 0.0 in settles and any(s not in (None, 0.0) for s in settles)


def test_a_batch_gives_the_same_metrics_compiled_and_on_numpy(monkeypatch):
    """A real batch (drawn navigation, 70 lanes: blocks of 64 and of 6): every metric of every lane."""
    from sitl.plant.sensors import draw_conditions
    from sitl.scenarios.scenario import load_scenario
    from sitl.sim.closed_loop import monte_carlo_inputs, simulate_batch

    n = 70
    speed, direction, factors = monte_carlo_inputs(n, 3)
    sc = replace(load_scenario("paper-disturbance"), max_time_s=150.0)
    kw = {"nav_lanes": draw_conditions(n, np.random.default_rng(4))}
    calls = []
    real = compiled_metrics.block_metrics
    monkeypatch.setattr(compiled_metrics, "block_metrics", lambda *a: calls.append(1) or real(*a))
    got = simulate_batch(sc, "ds-adrc", speed, direction, factors, **kw).metrics
    assert len(calls) == 2
    monkeypatch.setattr(metrics.compiled_metrics, "AVAILABLE", False)
    ref = simulate_batch(sc, "ds-adrc", speed, direction, factors, **kw).metrics
    assert len(calls) == 2  # (the second batch ran numpy's)
    assert all(same(asdict(a), asdict(b)) for a, b in zip(ref, got))
    assert any(m.legs_reached > 1 for m in got)
