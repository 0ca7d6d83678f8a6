"""Han's fhan / tracking differentiator against the time-optimal double-integrator solution."""

import math

import numpy as np
import pytest

from autopilot.core.control.td import TrackingDifferentiator, fhan

H = 0.02


def run_step(A, r, steps=4000):
    td = TrackingDifferentiator(r, H)
    return np.array([td.step(A, H) for _ in range(steps)])


@pytest.mark.parametrize("A,r", [(1.0, 0.8), (0.3, 0.8), (2.0, 5.0), (0.05, 0.8), (3.0, 0.8)])
def test_step_reached_in_time_optimal_time(A, r):
    # bang-bang from rest to rest over A with |accel| <= r takes T* = 2 sqrt(A/r)
    hist = run_step(A, r)
    n_opt = 2.0 * math.sqrt(A / r) / H
    settled = np.abs(hist[:, 0] - A) <= 1e-9 * A
    first = int(np.argmax(settled)) + 1
    assert settled[first - 1 :].all(), "it must stay at the target once there"
    # eq. 12 updates v1 with the previous v2 (one step of delay), so the discrete optimum is
    # n_opt + 1; fhan's final linear zone may take one step more
    assert n_opt <= first <= n_opt + 2


@pytest.mark.parametrize("A,r", [(1.0, 0.8), (-2.0, 5.0)])
def test_acceleration_bounded_and_no_overshoot(A, r):
    hist = run_step(A, r)
    acc = np.diff(np.concatenate(([0.0], hist[:, 1]))) / H
    assert np.abs(acc).max() <= r * (1 + 1e-9)
    overshoot = (hist[:, 0] - A) * np.sign(A)
    assert overshoot.max() < 1e-3 * abs(A)  # at most one step's worth of rounding


def test_fhan_is_zero_at_rest_on_target_and_odd():
    assert fhan(0.0, 0.0, 0.8, H) == 0.0
    for x1, x2 in [(0.3, -0.1), (-5.0, 2.0), (1e-6, 0.0)]:
        assert fhan(-x1, -x2, 0.8, H) == pytest.approx(-fhan(x1, x2, 0.8, H))


def test_scalar_and_array_lanes_agree():
    rng = np.random.default_rng(3)
    x1, x2 = rng.normal(0, 2, 200), rng.normal(0, 1, 200)
    x1[:20], x2[:20] = 0.0, 0.0  # at rest, and on the linear zone's edges
    x1[20:40] = np.concatenate([[0.8 * H * H, -0.8 * H * H]] * 10) - H * x2[20:40]
    vec = fhan(x1, x2, 0.8, H)
    # the float branch (one vehicle's, without numpy) is the array form's arithmetic to the bit
    np.testing.assert_array_equal(vec, [fhan(float(a), float(b), 0.8, H) for a, b in zip(x1, x2)])


def test_angular_td_takes_the_short_way_across_180_deg():
    td = TrackingDifferentiator(0.8, H, angular=True)
    td.reset(math.radians(170.0))
    target = math.radians(-170.0)  # 20 deg away through 180, 340 through 0
    psis = [td.step(target, H)[0] for _ in range(1500)]
    assert min(abs(p) for p in psis) > math.radians(160.0), "never swings through north"
    assert abs(math.remainder(psis[-1] - target, 2 * math.pi)) < 1e-6
    assert all(-math.pi < p <= math.pi for p in psis)
