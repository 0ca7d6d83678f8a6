"""core.model.thrust_lag: the commanded thrust through the motors' first-order lag, against the lag's
closed form and against the SITL plant's thruster model (sitl.plant.thrusters), which it mirrors."""

import math

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.model.mixer import Mixer
from autopilot.core.model.thrust_lag import ThrustLag
from sitl.plant.thrusters import ThrusterBank, ThrusterSpec

H = 0.02
K = 80.0 / 2000.0**2  # N/rpm^2, the MkII's thrusters


def _mix(p: Params, rpm_port: float, rpm_stbd: float):
    """A mixer output commanding these RPM (thrust ahead k n|n|)."""
    m = Mixer(p)
    tp, ts = m.thrust_n(rpm_port), m.thrust_n(rpm_stbd)
    return m.mix(tp + ts, m.arm_m * (tp - ts))


def test_without_a_lag_the_command_is_what_acted():
    p = Params()
    mix = _mix(p, 1000.0, -500.0)
    assert ThrustLag(p, Mixer(p)).applied(mix, H) is mix


def test_a_step_spins_up_with_the_up_lag_and_down_with_the_down_lag():
    p = Params().replace(THR_TAU_UP=0.1, THR_TAU_DN=0.3)
    lag = ThrustLag(p, Mixer(p))
    n = 1500.0
    mix = _mix(p, n, n)
    out = lag.applied(mix, H)
    # rpm(h) = n (1 - e^-h/tau); the step's mean rpm n (1 - tau/h (1 - e^-h/tau))
    e = math.exp(-H / 0.1)
    mean = n * (1.0 - 0.1 / H * (1.0 - e))
    assert lag.rpm_port == pytest.approx(n * (1.0 - e), rel=1e-12)
    assert out.thrust_port_n == pytest.approx(K * mean * mean, rel=1e-9)
    assert out.tau_u_n == pytest.approx(2.0 * K * mean * mean, rel=1e-9) and out.tau_r_nm == pytest.approx(
        0.0, abs=1e-12
    )
    assert out.rpm_port == mix.rpm_port  # the command itself is not touched
    for _ in range(400):  # 8 s: at the command
        out = lag.applied(mix, H)
    assert out.tau_u_n == pytest.approx(mix.tau_u_n, rel=1e-9)
    stop = _mix(p, 0.0, 0.0)
    r0 = lag.rpm_port
    lag.applied(stop, H)
    assert lag.rpm_port == pytest.approx(r0 * math.exp(-H / 0.3), rel=1e-12)  # spinning down: the slow lag


def test_a_reversal_takes_the_down_lag_and_astern_thrust_the_astern_ratio():
    p = Params().replace(THR_TAU_UP=0.1, THR_TAU_DN=0.3, THR_ASTERN=0.7)
    lag = ThrustLag(p, Mixer(p))
    lag.rpm_port = lag.rpm_stbd = 100.0
    m = Mixer(p)
    mix = m.mix(2.0 * m.thrust_n(-1000.0), 0.0)  # both astern at 1000 rpm
    out = lag.applied(mix, H)
    e = math.exp(-H / 0.3)
    cmd = mix.rpm_port
    mean = cmd + (100.0 - cmd) * 0.3 / H * (1.0 - e)
    assert lag.rpm_port == pytest.approx(cmd + (100.0 - cmd) * e, rel=1e-12)
    assert mean > 0.0 and out.thrust_port_n == pytest.approx(K * mean * mean, rel=1e-9)  # still ahead, on average
    for _ in range(25):
        lag.applied(mix, H)
    r = lag.rpm_port
    assert cmd < r < 0.0  # reversed, spinning up astern: the up lag
    out = lag.applied(mix, H)
    mean = cmd + (r - cmd) * 0.1 / H * (1.0 - math.exp(-H / 0.1))
    assert out.thrust_port_n == pytest.approx(-0.7 * K * mean * mean, rel=1e-9)


def test_the_model_follows_the_plants_thrusters():
    """The same commands through sitl.plant.thrusters' bank with those lags give the same thrust."""
    p = Params().replace(THR_TAU_UP=0.1, THR_TAU_DN=0.3, THR_ASTERN=0.7)
    bank = ThrusterBank(ThrusterSpec(time_constant_s=0.1, spin_down_s=0.3, astern_ratio=0.7))
    lag = ThrustLag(p, Mixer(p))
    rng = np.random.default_rng(3)
    for _ in range(300):
        a, b = rng.uniform(-2000.0, 2000.0, 2) * (rng.random() < 0.1) + 0.0
        mix = _mix(p, float(a), float(b)) if rng.random() < 0.5 else _mix(p, lag.rpm_port, lag.rpm_stbd)
        out = lag.applied(mix, H)
        tp, ts = bank.step(mix.rpm_port, mix.rpm_stbd, H)
        assert out.thrust_port_n == pytest.approx(tp, rel=1e-9, abs=1e-9)
        assert out.thrust_stbd_n == pytest.approx(ts, rel=1e-9, abs=1e-9)


def test_lanes_are_the_single_vehicles_side_by_side():
    p = Params().replace(THR_TAU_UP=0.15, THR_TAU_DN=0.25)
    m = Mixer(p)
    tu = np.array([40.0, -20.0, 0.0, 10.0])
    tr = np.array([2.0, -5.0, 8.0, 0.0])
    lanes = ThrustLag(p, Mixer(p))
    singles = [ThrustLag(p, Mixer(p)) for _ in tu]
    for step in range(30):
        s = 1.0 if step < 15 else -1.0
        out = lanes.applied(m.mix(s * tu, tr), H)
        for i, one in enumerate(singles):
            o = one.applied(m.mix(float(s * tu[i]), float(tr[i])), H)
            assert out.tau_u_n[i] == pytest.approx(o.tau_u_n, rel=1e-12, abs=1e-12)
            assert out.tau_r_nm[i] == pytest.approx(o.tau_r_nm, rel=1e-12, abs=1e-12)
