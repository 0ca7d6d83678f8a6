"""MkII model (paper eq. 1-2) and thrusters against closed-form results."""

import math

import numpy as np
import pytest

from autopilot.core.model.hull import Hull, accelerations
from sitl.plant.model import MkIIModel, over_ground, rk4_components
from sitl.plant.thrusters import ThrusterBank, ThrusterSpec, thrust_n


def test_input_gains_match_paper_notes():
    hull = Hull()
    assert hull.b_yaw == pytest.approx(78.4 / 1318.71, rel=1e-4)  # 0.0595
    assert hull.b_surge == pytest.approx(1 / 41.42, rel=1e-9)  # 0.0241
    assert hull.m11 == pytest.approx(41.42) and hull.m22 == pytest.approx(78.4)
    assert hull.m26 == pytest.approx(2.5) and hull.m66 == pytest.approx(16.9)


@pytest.mark.parametrize("tau_u", [2.0, 8.3, 40.0, 160.0])
def test_steady_surge_matches_drag_balance(tau_u):
    # tau_u = d11(u) u = (X_u + X_uu |u|) u  ->  u = (-X_u + sqrt(X_u^2 + 4 X_uu tau)) / (2 X_uu)
    hull = Hull()
    expected = (-hull.X_u + math.sqrt(hull.X_u**2 + 4 * hull.X_uu * tau_u)) / (2 * hull.X_uu)
    model = MkIIModel(hull)
    s = np.zeros((1, 6))
    for _ in range(10000):
        s = model.step(s, tau_u, 0.0)
    assert s[0, 0] == pytest.approx(expected, rel=1e-6)
    assert s[0, 1] == pytest.approx(0.0, abs=1e-12) and s[0, 2] == pytest.approx(0.0, abs=1e-12)
    assert s[0, 3] > 0 and s[0, 4] == pytest.approx(0.0, abs=1e-9)  # straight north


def test_drift_with_the_current_at_rest_in_the_water():
    model = MkIIModel()
    cur = (0.3, -0.4)  # m/s north, east
    s = np.zeros((1, 6))
    for _ in range(500):  # 10 s
        s = model.step(s, 0.0, 0.0, cur)
    assert s[0, 3] == pytest.approx(3.0, abs=1e-9) and s[0, 4] == pytest.approx(-4.0, abs=1e-9)


def test_yaw_moment_turns_to_starboard_and_initial_gain():
    hull = Hull()
    _, _, rdot = accelerations(hull, 1.0, 0.0, 0.0, 8.3, 1.0, 0.0)
    assert rdot == pytest.approx(hull.b_yaw * 1.0)  # at v = r = 0 only tau_r acts on r_dot
    model = MkIIModel(hull)
    s = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    for _ in range(100):
        s = model.step(s, 8.3, 2.0)
    assert s[0, 2] > 0 and s[0, 5] > 0


def test_paper_and_textbook_current_terms_differ_only_in_A():
    paper, textbook = Hull(), Hull(paper_current_term=False)
    a = accelerations(paper, 1.0, 0.1, 0.2, 0.0, 0.0, 0.5)
    b = accelerations(textbook, 1.0, 0.1, 0.2, 0.0, 0.0, 0.5)
    dA = -paper.m * 0.5 * 0.2  # -m u_c r
    det = paper.m22 * paper.m66 - paper.m26**2
    assert a[0] == b[0]
    assert a[1] - b[1] == pytest.approx(dA * paper.m66 / det)
    assert a[2] - b[2] == pytest.approx(-dA * paper.m26 / det)


def test_vectorised_step_equals_scalar_components():
    rng = np.random.default_rng(0)
    states = rng.normal(0, 0.5, (50, 6))
    tau_u, tau_r = rng.normal(10, 5, 50), rng.normal(0, 3, 50)
    hull = Hull()
    out = MkIIModel(hull).step(states, tau_u, tau_r, (0.2, 0.3), 0.1)
    for i in range(50):
        one = rk4_components(hull, tuple(map(float, states[i])), float(tau_u[i]), float(tau_r[i]) + 0.1, 0.2, 0.3, 0.02)
        assert np.allclose(out[i], one, atol=1e-13, rtol=0)


def test_rk4_step_size_converges_fourth_order():
    hull = Hull()
    s0 = (0.8, 0.1, 0.3, 0.0, 0.0, 0.2)

    def run(h, t=4.0):
        s = s0
        for _ in range(int(round(t / h))):
            s = rk4_components(hull, s, 20.0, 3.0, 0.2, 0.1, h)
        return np.array(s)

    ref = run(0.001)
    e1, e2 = np.abs(run(0.1) - ref).max(), np.abs(run(0.05) - ref).max()
    assert e1 / e2 > 10  # 2^4 = 16 for fourth order; the |v| kinks cost a little
    assert np.abs(run(0.02) - ref).max() < 1e-8  # the step the simulator uses


def test_over_ground_velocity_adds_current_in_body_axes():
    u, v = over_ground((0.5, 0.0, 0.0, 0.0, 0.0, math.pi / 2), 0.0, 0.5)  # heading east, current east
    assert u == pytest.approx(1.0) and v == pytest.approx(0.0, abs=1e-12)


def test_thrust_curve_limit_and_lag():
    spec = ThrusterSpec(time_constant_s=0.1)
    assert thrust_n(spec, 2000.0) == pytest.approx(80.0) and thrust_n(spec, -1000.0) == pytest.approx(-20.0)
    bank = ThrusterBank(spec)
    bank.step(5000.0, -5000.0, 0.02)  # clipped to +/- 2000
    for _ in range(500):
        tp, ts = bank.step(5000.0, -5000.0, 0.02)
    assert tp == pytest.approx(80.0) and ts == pytest.approx(-80.0)
    # first-order lag: after one time constant 63.2 % of a step
    bank = ThrusterBank(spec)
    for _ in range(5):
        bank.step(1000.0, 0.0, 0.02)
    assert bank.rpm_port == pytest.approx(1000.0 * (1 - math.exp(-1.0)))


def test_a_real_thruster_gives_less_astern_none_in_its_dead_band_and_spins_down_at_its_own_rate():
    spec = ThrusterSpec(time_constant_s=0.1, astern_ratio=0.7, dead_band_rpm=150.0, spin_down_s=0.3)
    assert thrust_n(spec, 1000.0) == pytest.approx(20.0)  # k n^2 ahead, as the MkII's
    assert thrust_n(spec, -1000.0) == pytest.approx(-0.7 * 20.0)  # 70 % astern
    assert thrust_n(spec, 149.0) == 0.0 and thrust_n(spec, -149.0) == 0.0
    assert thrust_n(spec, 151.0) == pytest.approx(80.0 * (151.0 / 2000.0) ** 2)
    bank = ThrusterBank(spec)
    for _ in range(5):  # 0.1 s up towards 1000: one time constant of spin-up
        bank.step(1000.0, 0.0, 0.02)
    assert bank.rpm_port == pytest.approx(1000.0 * (1 - math.exp(-1.0)))
    up = bank.rpm_port
    for _ in range(15):  # 0.3 s down towards 0: one time constant of spin-down
        bank.step(0.0, 0.0, 0.02)
    assert bank.rpm_port == pytest.approx(up * math.exp(-1.0))
    # lanes: each its own lag and curve, as one vehicle would
    lanes = ThrusterBank(spec, 3)
    cmds = np.array([1000.0, -1000.0, 100.0])
    tp, _ = lanes.step(cmds, np.zeros(3), 0.02)
    for i, c in enumerate(cmds):
        one = ThrusterBank(spec)
        assert tp[i] == pytest.approx(one.step(float(c), 0.0, 0.02)[0])


@pytest.mark.parametrize(
    "section,needle",
    [
        ({"astern_ratio": 1.3}, "astern_ratio: expected a share in (0, 1]"),
        ({"dead_band_rpm": 5000}, "dead_band_rpm: must be below max_rpm"),
        ({"astern": 0.7}, "unknown setting 'astern'"),
    ],
)
def test_a_scenarios_thrusters_section_names_what_is_wrong(section, needle):
    from autopilot.config import ConfigError
    from sitl.scenarios.scenario import scenario_from_mapping

    base = {"path": [[10, 0]], "thrusters": section}
    with pytest.raises(ConfigError) as e:
        scenario_from_mapping(base, "s.yaml")
    assert needle in str(e.value)
    sc = scenario_from_mapping({"path": [[10, 0]], "thrusters": {"astern_ratio": 0.7, "spin_down_s": 0.25}}, "s.yaml")
    assert (sc.thrusters.astern_ratio, sc.thrusters.spin_down_s) == (0.7, 0.25)


def test_thruster_step_thrust_is_the_mean_over_the_step():
    spec = ThrusterSpec(time_constant_s=0.05)
    bank = ThrusterBank(spec)
    tp, _ = bank.step(1000.0, 0.0, 0.02)
    # mean rpm over the step of 1000 (1 - exp(-t/tau))
    mean_rpm = 1000.0 * (1 - 0.05 / 0.02 * (1 - math.exp(-0.4)))
    assert tp == pytest.approx(thrust_n(spec, mean_rpm))
