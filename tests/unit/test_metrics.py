"""sitl.sim.metrics: the figures of N lanes at once equal each lane's own run_metrics."""

import math

import numpy as np
import pytest

from autopilot.core.vehicle.thruster_health import ThrusterHealth
from sitl.sim.metrics import batch_metrics, run_metrics

DT = 0.1


def lanes(n=40, rows=120, n_wp=5, seed=3):
    rng = np.random.default_rng(seed)
    k = np.zeros((rows, n), np.int16)
    for j in range(n):
        switches = np.sort(rng.integers(0, rows, rng.integers(0, n_wp)))
        for s in switches:
            k[s:, j] += 1
    k[:, 1] = 2  # starts on leg 2: legs 1, 3, 4 never seen
    k[rows // 2 :, 2] = 1  # back and forth: a leg's span is from its first to its last sample
    k[rows // 3 : rows // 2, 2] = 3
    eps = (rng.normal(0.0, 0.08, (rows, n)) * np.exp(-np.arange(rows) / 40.0)[:, None]).astype(np.float32)
    eps[:, 3] = 0.5  # never settles
    eps[:, 4] = 0.01  # always settled
    tau_u = rng.normal(20.0, 3.0, (rows, n)).astype(np.float32)
    tau_u[:, 5] = 0.0  # a zero steady surge force: no overshoot ratio
    k[:, 6] = 1
    k[rows // 2 :, 6] = 2
    tau_u[rows - 3, 6] = np.nan  # in leg 2's second half (the steady state): overshoot NaN, as run_metrics'
    tau_r = rng.normal(0.0, 2.0, (rows, n)).astype(np.float32)
    thrust = rng.normal(0.0, 1.0, (rows, n, 2)).astype(np.float32).cumsum(axis=0)
    sat = rng.random((rows, n)) < 0.05
    length = rng.integers(0, rows + 1, n)
    length[:8] = (0, 1, 2, 3, rows, rows, rows, rows)
    length[1] = length[2] = rows
    complete = rng.random(n) < 0.5
    return eps, k, tau_u, tau_r, thrust, sat, length, complete, n_wp


def same(a, b):
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if a is None or b is None:
        return a is b
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)
    return a == pytest.approx(b, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("block", [64, 7])
def test_every_lane_equals_its_own_run_metrics(block):
    eps, k, tau_u, tau_r, thrust, sat, length, complete, n_wp = lanes()
    got = batch_metrics(DT, eps, k, tau_u, tau_r, thrust, sat, length, complete, n_wp, block=block)
    assert len(got) == eps.shape[1]
    for j, m in enumerate(got):
        n = length[j]
        ref = run_metrics(
            DT, eps[:n, j], k[:n, j], tau_u[:n, j], tau_r[:n, j], thrust[:n, j], sat[:n, j], bool(complete[j]), n_wp
        )
        for field in ref.__dataclass_fields__:
            assert same(getattr(m, field), getattr(ref, field)), (j, field, getattr(m, field), getattr(ref, field))


def test_the_edge_lanes_are_what_they_should_be():
    eps, k, tau_u, tau_r, thrust, sat, length, complete, n_wp = lanes()
    got = batch_metrics(DT, eps, k, tau_u, tau_r, thrust, sat, length, complete, n_wp)
    assert got[0].duration_s == 0.0 and math.isnan(got[0].xtrack_rms_m)  # no rows
    assert got[1].settle_s[0] is None and got[1].settle_s[2] is None  # legs never reached
    assert all(s is None for s in got[3].settle_s)  # |eps| = 0.5 m throughout: never settles
    assert all(s in (0.0, None) for s in got[4].settle_s) and 0.0 in got[4].settle_s  # settled from the start
    assert got[5].tau_u_overshoot != got[5].tau_u_overshoot  # NaN: steady force 0


def test_thruster_health_of_every_lane_equals_each_lane_figures():
    rng = np.random.default_rng(1)
    h = ThrusterHealth(40.0, 0.02, 6)
    for i in range(500):
        alive = np.arange(6) * 80 > i - 100
        h.update(rng.normal(0, 20, 6), rng.normal(0, 20, 6), rng.random(6) < 0.1, alive)
    for j, f in enumerate(h.lane_figures()):
        assert f == h.figures(j)


@pytest.mark.parametrize("ndigits", [0, 1, 3, 4, 5, 6, 9, 15])
def test_rounded_is_pythons_round_bit_for_bit(ndigits):
    """rounded() against round() itself: random values over many decades; exact ties (0.125); the
    doubles nearest the halves of the last digit and either side of them (many a product rounds
    onto the half); one just under a half in binary (2.675); signed zeros, NaN, infinities; a
    product past 2^52, and one that overflows."""
    from sitl.sim.metrics import rounded

    rng = np.random.default_rng(ndigits)
    halves = (rng.integers(0, 10**6, 5000) + 0.5) / 10.0**ndigits
    x = np.concatenate(
        [
            rng.random(20000) * 10.0 ** rng.integers(-8, 8, 20000),
            -rng.random(2000) * 3.0,
            np.nextafter(halves, np.inf),  # (many of these products round onto the half)
            halves,
            np.nextafter(halves, -np.inf),
            [0.125, 2.675, 0.5, 1.5, 2.5, -0.5, -2.5, -1e-9, 0.0, -0.0, 5e-324, 4503599627370497.0, 1e22, 1e300],
            [math.nan, math.inf, -math.inf],
        ]
    )
    got, want = rounded(x, ndigits), [round(v, ndigits) for v in x.tolist()]
    assert all(type(g) is float for g in got)
    same = [g == w and math.copysign(1.0, g) == math.copysign(1.0, w) or (g != g and w != w) for g, w in zip(got, want)]
    assert all(same), [(v, g, w) for v, g, w, ok in zip(x.tolist(), got, want, same) if not ok][:5]
