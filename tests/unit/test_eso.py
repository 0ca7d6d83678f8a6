"""ESOs: tracking a constant and a slow sinusoidal disturbance, and discrete stability."""

import math

import numpy as np
import pytest

from autopilot.core.control.eso import HeadingESO, SurgeESO, fal, fal_half_quarter

H = 0.02
B0 = 0.0595


def heading_plant_with_observer(dist, t_end, substeps=4, u_of_t=lambda t: 0.0):
    """psi'' = b0 u + d(t) integrated finely; at each 50 Hz sample the ESO gets psi and the
    input that was applied since the previous sample (as the pilot feeds it)."""
    eso = HeadingESO(100.0, 300.0, 1000.0, B0, 0.1, substeps)
    psi, r = 0.0, 0.0
    out = []
    fine = 20
    for k in range(int(t_end / H)):
        t = k * H
        u = u_of_t(t)
        for j in range(fine):
            tt = t + j * H / fine
            r += H / fine * (B0 * u + dist(tt))
            psi += H / fine * r
        eso.update(psi, u, H)
        out.append((t + H, eso.z3, dist(t + H), eso.z2, r))
    return np.array(out)


def test_fal_is_continuous_and_linear_inside_delta():
    d = 0.1
    for a in (0.25, 0.5, 0.7):
        assert fal(d, a, d) == pytest.approx(d**a)
        assert fal(d * (1 + 1e-9), a, d) == pytest.approx(d**a, rel=1e-6)
        assert fal(0.5 * d, a, d) == pytest.approx(0.5 * d**a)
        assert fal(-4.0, a, d) == pytest.approx(-(4.0**a))


def test_the_heading_fal_pair_on_one_float_is_fal_to_the_bit():
    d = 0.1
    es = [0.0, -0.0, d, -d, d * (1 + 1e-15), -d * (1 + 1e-15), 1e-300, -3.7, 12.0, 0.05, math.nan, math.inf]
    for e in es + list(np.random.default_rng(5).normal(0, 0.3, 200)):
        e = float(e)
        pair = fal_half_quarter(e, d, d**-0.5, d**-0.75)
        want = (fal(e, 0.5, d), fal(e, 0.25, d))
        assert repr(pair) == repr(want), e  # (repr: NaN and the sign of zero compared too)


@pytest.mark.parametrize(
    "make", [lambda: HeadingESO(100.0, 300.0, 1000.0, B0, 0.1, 4), lambda: SurgeESO(20.0, 40.0, 0.1, 0.5, 0.05, 4)]
)
def test_one_vehicle_update_is_the_lane_update_to_the_bit(make):
    """The float path (fal inlined) and the numpy path on one lane: the same numbers."""
    one, lane = make(), make()
    rng = np.random.default_rng(11)
    one.reset(0.2, 0.0, 0.0)
    lane.reset(np.array([0.2]), np.array([0.0]), np.array([0.0]))
    y = 0.2
    for _ in range(300):
        y += float(rng.normal(0.0, 0.03))  # inside and outside fal's linear band
        u = float(rng.normal(0.0, 5.0))
        one.update(y, u, H)
        lane.update(np.array([y]), np.array([u]), H)
    got = (one.z1, one.z2) + ((one.z3,) if isinstance(one, HeadingESO) else ())
    want = (lane.z1[0], lane.z2[0]) + ((lane.z3[0],) if isinstance(lane, HeadingESO) else ())
    assert got == tuple(float(w) for w in want)


def test_heading_eso_tracks_constant_disturbance():
    out = heading_plant_with_observer(lambda t: 0.3, 5.0, u_of_t=lambda t: 2.0)
    late = out[out[:, 0] > 2.0]
    assert np.abs(late[:, 1] - 0.3).max() < 0.003  # within 1 % after 2 s
    assert np.abs(late[:, 3] - late[:, 4]).max() < 2e-3  # z2 tracks r (Euler lag ~ accel * h/8)


def test_heading_eso_tracks_slow_sinusoid():
    # the paper's disturbance shape: period 20 pi s, here 0.2 N m through b0 -> rad/s^2
    amp = 0.2 * B0
    dist = lambda t: amp * math.sin(0.1 * t)  # noqa: E731
    out = heading_plant_with_observer(dist, 70.0)
    late = out[out[:, 0] > 5.0]
    assert np.abs(late[:, 1] - late[:, 2]).max() < 0.02 * amp


def test_surge_eso_tracks_constant_disturbance():
    eso = SurgeESO(100.0, 1000.0, 0.0241, 0.5, 0.1)
    u, tau, d = 0.0, 10.0, -0.2
    for _ in range(250):
        for _ in range(20):
            u += H / 20 * (0.0241 * tau + d)
        eso.update(u, tau, H)
    assert eso.z2 == pytest.approx(d, abs=0.002)
    assert eso.z1 == pytest.approx(u, abs=1e-3)


def continuous_poles():
    g2, g3 = 300.0 / 0.1**0.5, 1000.0 / 0.1**0.75
    return np.roots([1.0, 100.0, g2, g3])


def test_discrete_stability_of_heading_eso():
    poles = continuous_poles()
    fast = poles[np.argmin(poles.real)].real
    assert fast == pytest.approx(-90.17, abs=0.05)
    for n in (1, 4):
        eso = HeadingESO(100.0, 300.0, 1000.0, B0, 0.1, n)
        eig = np.linalg.eigvals(eso.discrete_matrix(H))
        expected = (1.0 + H / n * poles) ** n  # forward Euler maps each pole
        assert np.allclose(np.sort_complex(eig), np.sort_complex(expected))
        assert np.abs(eig).max() < 1.0
    # one Euler step of 0.02 s puts the fast pole at 1 - 90 h = -0.80: a hair from chatter;
    # 4 substeps put it at 0.55
    assert (1 + H * fast) == pytest.approx(-0.80, abs=0.01)
    assert (1 + H / 4 * fast) ** 4 == pytest.approx(0.09, abs=0.01)
    # and beyond h = 2/90 s forward Euler is unstable
    eso = HeadingESO(100.0, 300.0, 1000.0, B0, 0.1, 1)
    assert np.abs(np.linalg.eigvals(eso.discrete_matrix(0.0225))).max() > 1.0


def test_heading_eso_wraps_the_innovation():
    across, plain = HeadingESO(100.0, 300.0, 1000.0, B0, 0.1), HeadingESO(100.0, 300.0, 1000.0, B0, 0.1)
    across.reset(math.radians(179.0))
    plain.reset(math.radians(179.0))
    for _ in range(10):
        across.update(math.radians(-179.0), 0.0, H)  # 2 deg away across 180 ...
        plain.update(math.radians(181.0), 0.0, H)  # ... is the same as 2 deg away without wrapping
    assert across.z3 == pytest.approx(plain.z3, rel=1e-9)
    assert across.z2 == pytest.approx(plain.z2, rel=1e-9)
    assert -math.pi < across.z1 <= math.pi


# --- timed use: samples at their measurement instants (NAV_PRED = 1) ---------------------------

from autopilot.core.control.eso import predict_chain  # noqa: E402
from autopilot.core.control.input_history import InputHistory  # noqa: E402


def _timed_run(make, samples, inputs, late_ticks, h=0.02):
    """Feed ``make()``'s observer sample k (measured at k h) at tick k + late_ticks, with the inputs."""
    eso, hist = make(), InputHistory()
    states = []
    eso.reset(samples[0], 0.0, *([0.0, 0.0] if isinstance(eso, HeadingESO) else [0.0]))
    for k in range(1, len(samples)):
        hist.record((k - 1) * h, inputs[k - 1])
        j = k - late_ticks
        if j >= 1:
            eso.correct(samples[j], j * h, hist)
        states.append((eso.z1, eso.z2, getattr(eso, "z3", 0.0)))
    return states


def test_a_late_sample_meets_the_estimate_of_its_own_instant():
    """An observer fed every sample 3 ticks late ends exactly where the on-time one was 3 ticks
    earlier: the latency does not enter the observer loop (it did with the per-tick update)."""
    rng = np.random.default_rng(4)
    n = 400
    inputs = rng.uniform(-5, 5, n)
    psi = np.cumsum(np.cumsum(0.02 * 0.0595 * inputs) * 0.02)  # a heading the moments could have made
    make = lambda: HeadingESO(24.0, 60.0, 90.0, 0.0595, 0.1, 4)  # noqa: E731
    on_time = _timed_run(make, psi, inputs, 0)
    late = _timed_run(make, psi, inputs, 3)
    for k in (50, 200, 395):
        assert late[k + 3] == pytest.approx(on_time[k], abs=1e-12)
    assert late[200] != pytest.approx(on_time[200], abs=1e-6)  # (and the states do move)
    u = 1.0 + np.cumsum(0.02 * 0.0241 * inputs)
    smake = lambda: SurgeESO(16.0, 20.0, 0.0241, 0.5, 0.1, 4)  # noqa: E731
    assert _timed_run(smake, u, inputs, 2)[300 + 2] == pytest.approx(_timed_run(smake, u, inputs, 0)[300], abs=1e-12)


def test_a_held_sample_is_not_assimilated_twice():
    eso, hist = HeadingESO(24.0, 60.0, 90.0, 0.0595, 0.1, 4), InputHistory()
    eso.reset(0.0, 0.0, 0.0, 0.0)
    hist.record(0.0, 3.0)
    eso.correct(0.01, 0.02, hist)
    state = (eso.z1, eso.z2, eso.z3, eso.t_obs)
    hist.record(0.02, 3.0)
    eso.correct(0.01, 0.02, hist)  # the same sample again (5 Hz DVL held): no change
    assert (eso.z1, eso.z2, eso.z3, eso.t_obs) == state


def test_predict_chain_is_the_exact_integral_of_piecewise_constant_inputs():
    hist = InputHistory()
    hist.record(0.0, 10.0)
    hist.record(0.02, -4.0)
    hist.record(0.04, 2.0)
    b0, a = 0.05, 0.3
    x1, x2 = predict_chain(1.0, 0.5, a, b0, 0.01, 0.05, hist)
    # pieces: 0.01 s at 10, 0.02 s at -4, 0.01 s at 2 (acceleration a + b0 u on each)
    pieces = [(0.01, 10.0), (0.02, -4.0), (0.01, 2.0)]
    p, r = 1.0, 0.5
    for dt, u in pieces:
        acc = a + b0 * u
        p, r = p + r * dt + 0.5 * acc * dt * dt, r + acc * dt
    assert (x1, x2) == pytest.approx((p, r), abs=1e-15)
    v, none = predict_chain(1.0, None, a, b0, 0.01, 0.05, hist)
    assert none is None and v == pytest.approx(1.0 + sum((a + b0 * u) * dt for dt, u in pieces), abs=1e-15)


def test_one_tick_correct_is_the_per_tick_update():
    """At 50 Hz with no latency the timed observer is the per-tick one (the fast path relies on it)."""
    rng = np.random.default_rng(9)
    a, b = HeadingESO(19.5, 40.0, 48.8, 0.0595, 0.1, 4), HeadingESO(19.5, 40.0, 48.8, 0.0595, 0.1, 4)
    sa, sb = SurgeESO(8.0, 5.06, 0.0241, 0.5, 0.1, 4), SurgeESO(8.0, 5.06, 0.0241, 0.5, 0.1, 4)
    hist = InputHistory()
    for k in range(1, 300):
        u, y, v = rng.uniform(-5, 5), 0.3 * math.sin(0.05 * k), 1.0 + 0.1 * math.cos(0.03 * k)
        hist.record((k - 1) * 0.02, u)
        a.update(y, u, 0.02)
        b.correct(y, k * 0.02, hist)
        sa.update(v, u, 0.02)
        sb.correct(v, k * 0.02, hist)
    assert (a.z1, a.z2, a.z3) == pytest.approx((b.z1, b.z2, b.z3), abs=1e-12)
    assert (sa.z1, sa.z2) == pytest.approx((sb.z1, sb.z2), abs=1e-12)
