"""A nav channel's interval and noise measured from its samples, and the observer bandwidth they allow."""

import math

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.control.ds_adrc import DsAdrcHeading
from autopilot.core.control.eso import HeadingESO, SurgeESO
from autopilot.core.navigation.nav_stats import ChannelStats, bandwidth_scale


def sampled(rate_hz: float, sigma: float, n: int = 600, jitter: float = 0.1, seed: int = 2, psi0: float = 0.0):
    """A slow turn sampled at about rate_hz with Gaussian noise sigma: (times, values)."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(1.0 / rate_hz * (1.0 + jitter * rng.uniform(-1.0, 1.0, n)))
    return t, psi0 + 0.3 * np.sin(0.05 * t) + sigma * rng.normal(size=n)


@pytest.mark.parametrize("rate_hz, sigma_deg", [(5.0, 0.5), (50.0, 0.2), (8.0, 2.0)])
def test_interval_and_noise_are_measured_from_the_samples(rate_hz, sigma_deg):
    t, y = sampled(rate_hz, math.radians(sigma_deg))
    c = ChannelStats(angular=True)
    for ti, yi in zip(t, y):
        c.update(float(yi), float(ti))
    assert c.interval_s == pytest.approx(1.0 / rate_hz, rel=0.05)
    assert math.degrees(c.sigma) == pytest.approx(sigma_deg, rel=0.15)
    assert c.density == pytest.approx(math.radians(sigma_deg) ** 2 / rate_hz, rel=0.35)


def test_a_clean_signal_has_next_to_no_noise_and_held_samples_are_not_counted():
    t, y = sampled(5.0, 0.0, jitter=0.0)
    c = ChannelStats(angular=True)
    for ti, yi in zip(t, y):
        c.update(float(yi), float(ti))
        c.update(float(yi), float(ti))  # the same sample again (a held one): nothing new
    assert c.n_int == len(t) - 1 and c.interval_s == pytest.approx(0.2) and c.sigma < math.radians(0.01)


def test_headings_across_the_wrap_are_differenced_wrapped():
    t, y = sampled(5.0, math.radians(0.5), psi0=math.pi)  # around +-180 deg
    c = ChannelStats(angular=True)
    for ti, yi in zip(t, y):
        c.update(math.remainder(float(yi), 2 * math.pi), float(ti))
    assert math.degrees(c.sigma) == pytest.approx(0.5, rel=0.15)


def test_lanes_are_each_what_one_vehicle_measures():
    runs = [sampled(5.0, math.radians(0.5), seed=3), sampled(20.0, math.radians(0.1), seed=4)]
    one = []
    for t, y in runs:
        c = ChannelStats(angular=True)
        for ti, yi in zip(t, y):
            c.update(float(yi), float(ti))
        one.append(c)
    lanes = ChannelStats(angular=True)
    for k in range(len(runs[0][0])):
        lanes.update(np.array([runs[0][1][k], runs[1][1][k]]), np.array([runs[0][0][k], runs[1][0][k]]))
    for j in range(2):
        assert lanes.interval_s[j] == pytest.approx(one[j].interval_s, abs=1e-12)
        assert lanes.sigma[j] == pytest.approx(one[j].sigma, abs=1e-12)


def test_the_bandwidth_follows_the_noise_density_as_its_order_says():
    assert bandwidth_scale(1e-5, 9.0, 4.5, 1e-5, 3) == pytest.approx(0.5)  # at the reference density: w_ref
    assert bandwidth_scale(32e-5, 9.0, 4.5, 1e-5, 3) == pytest.approx(0.25)  # 32x the noise power: half (1/5 power)
    assert bandwidth_scale(8e-4, 4.0, 4.0, 1e-4, 2) == pytest.approx(0.5)  # second order: 1/3 power
    assert bandwidth_scale(1e-9, 6.5, 4.5, 1e-5, 3) == 1.0  # clean samples: the configured bandwidth, never more
    edge = 1e-4 * (1.0 / 0.9) ** 3  # the density at which 90 % of the configured bandwidth is allowed
    assert bandwidth_scale(0.99 * edge, 4.0, 4.0, 1e-4, 2) == 1.0  # within the dead band: untouched
    assert bandwidth_scale(1.01 * edge, 4.0, 4.0, 1e-4, 2) == pytest.approx(0.9 / 1.01 ** (1 / 3))
    assert bandwidth_scale(math.nan, 6.5, 4.5, 1e-5, 3) == 1.0 and bandwidth_scale(0.0, 6.5, 4.5, 1e-5, 3) == 1.0
    assert bandwidth_scale(1.0, 6.5, 0.0, 1e-5, 3) == 1.0  # w_ref 0: not scheduled


def test_a_scaled_observer_has_its_poles_scaled():
    """The linearised heading ESO's continuous poles are the roots of l^3 + b1 l^2 + g2 l + g3;
    scaling beta_i by s^i scales every pole by s (the default gains: a triple pole at -6.5)."""

    def poles(eso):
        b1, b2, b3 = eso.gains()
        return np.sort_complex(np.roots([1.0, b1, b2 / eso.delta**0.5, b3 / eso.delta**0.75]))

    eso = HeadingESO(19.5, 40.08, 48.84, 0.0595, 0.1)
    assert eso.bandwidth == pytest.approx(6.5, rel=1e-3)
    base = poles(eso)
    eso.scale = 0.5
    assert np.allclose(poles(eso), 0.5 * base, rtol=1e-9, atol=1e-6)
    surge = SurgeESO(8.0, 5.06, 0.0241, 0.5, 0.1)
    assert surge.bandwidth == pytest.approx(4.0, rel=1e-3)
    surge.scale = 0.5
    assert surge.gains() == pytest.approx((4.0, 5.06 / 4))


def test_heading_at_5_hz_with_noise_slows_the_observer_and_the_dsc_filter():
    p = Params()
    ctl = DsAdrcHeading(p)
    ctl.reset(0.0, 0.0, 0.0)
    rng = np.random.default_rng(1)
    t_meas, applied = 0.0, 0.0
    for k in range(1, 1500):  # 30 s at 50 Hz, heading samples at 5 Hz with 0.5 deg of noise
        t = 0.02 * k
        if k % 10 == 0:
            t_meas, psi = t, math.radians(0.5) * rng.normal()
        applied = ctl.step(0.0, psi if t_meas else 0.0, 0.0, applied, 0.02, t, t_meas)
    w = ctl.eso.bandwidth * ctl.eso.scale
    # 0.5 deg at 5 Hz is 1.5e-5 rad^2 s: 4.5 (1e-5 / 1.5e-5)^(1/5) = 4.2 rad/s, not the configured 6.5
    assert w == pytest.approx(4.5 * (1e-5 / (math.radians(0.5) ** 2 * 0.2)) ** 0.2, rel=0.1)
    assert ctl.tau_now == pytest.approx(1.25 * 0.2)
    fast = DsAdrcHeading(p.replace(NAV_SCHED=0))
    assert fast.eso.scale == 1.0 and fast.tau_now == p["ADH_TAU"]


def test_one_vehicle_agrees_with_lanes_across_the_wrap_gaps_held_and_refused_samples():
    """One vehicle's float path against the lanes' arrays, sample by sample: headings around
    +-180 deg, a 20 s gap, samples held (the same time again) and samples not ok."""
    t, y = sampled(5.0, math.radians(0.5), n=200, seed=5, psi0=math.pi)
    t = np.where(np.arange(len(t)) >= 120, t + 20.0, t)  # the gap
    t[60:64] = t[59]  # held: no new sample
    ok = np.ones(len(t), bool)
    ok[90:93] = False
    y = np.array([math.remainder(float(v), 2 * math.pi) for v in y])
    one, lanes = ChannelStats(angular=True), ChannelStats(angular=True)
    for k in range(len(t)):
        took = one.update(float(y[k]), float(t[k]), bool(ok[k]))
        assert lanes.update(np.array([y[k]] * 2), np.array([t[k]] * 2), np.array([ok[k]] * 2)) == took
        for name in ("interval_s", "sigma", "density", "t1", "y1", "chain"):
            assert np.asarray(getattr(lanes, name))[0] == pytest.approx(getattr(one, name), abs=1e-12, nan_ok=True)


def test_a_gap_is_no_sample_interval_and_restarts_the_chain():
    """A controller idle for 20 s while loitering (no samples taken), then samples again: the
    interval stays the 5 Hz one and the heading turned meanwhile is not read as noise."""
    t, y = sampled(5.0, math.radians(0.5), n=300, jitter=0.0)
    c = ChannelStats(angular=True)
    for ti, yi in zip(t, y):
        c.update(float(yi), float(ti))
    before = (c.interval_s, c.sigma)
    for k in range(3):  # 20 s later, 1 rad further round
        c.update(float(y[-1]) + 1.0 + 0.001 * k, float(t[-1]) + 20.0 + 0.2 * k)
    assert c.interval_s == pytest.approx(before[0], rel=1e-6)
    assert c.sigma == pytest.approx(before[1], rel=0.05)
