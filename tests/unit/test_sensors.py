"""Nav sensor model (sitl/plant/sensors.py): sample instants, latency, holding, noise, outages, config errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.config import ConfigError
from sitl.plant.sensors import IDEAL, PRESETS, NavConditions, NavSensor, draw_conditions, nav_conditions
from sitl.scenarios.scenario import scenario_from_mapping

H = 0.02


def drive(cond, seconds, n=None, lanes=None, truth=lambda t: (t, 2 * t, 0.1 * t, 1.0, 0.0, 0.1)):
    """Step a NavSensor over a ramp truth; yield (t, sample)."""
    s = NavSensor(cond, H, n, lanes)
    for k in range(int(round(seconds / H)) + 1):
        t = k * H
        yield t, s.observe(t, *truth(t))


def test_presets_are_what_the_issue_names():
    ins, dvl = PRESETS["ins"], PRESETS["dvl"]
    assert (ins.rate_hz, ins.latency_s, ins.velocity_rate_hz, ins.velocity_latency_s) == (50, 0.02, 50, 0.02)
    assert (ins.heading_sigma_deg, ins.velocity_sigma_ms, ins.yaw_rate_sigma_dps) == (0.2, 0.01, 0.2)
    assert (dvl.rate_hz, dvl.latency_s, dvl.heading_sigma_deg, dvl.yaw_rate_sigma_dps) == (50, 0.02, 0.2, 0.2)
    assert (dvl.velocity_rate_hz, dvl.velocity_latency_s, dvl.velocity_sigma_ms) == (5, 0.06, 0.02)
    assert IDEAL.is_ideal and not ins.is_ideal and not dvl.is_ideal


def test_a_late_slow_sample_is_the_truth_at_its_measurement_instant():
    # 5 Hz, 60 ms late, no noise: at t the pilot holds the sample measured at floor((t - 0.06) / 0.2) * 0.2
    cond = NavConditions("x", velocity_rate_hz=5.0, velocity_latency_s=0.06, rate_hz=50.0, latency_s=0.02)
    for t, nav in drive(cond, 3.0):
        k = math.floor((t - 0.06) / 0.2 + 1e-9)
        ts = max(k, 0) * 0.2
        assert nav.t_s == pytest.approx(ts, abs=1e-9)
        assert nav.x_m == pytest.approx(ts, abs=1e-9) and nav.y_m == pytest.approx(2 * ts, abs=1e-9)
        ka = math.floor((t - 0.02) / 0.02 + 1e-9)
        ta = max(ka, 0) * 0.02
        assert nav.att_t_s == pytest.approx(ta, abs=1e-9) and nav.psi_rad == pytest.approx(0.1 * ta, abs=1e-9)


def test_sample_instants_between_steps_are_interpolated():
    cond = NavConditions("x", rate_hz=7.0, velocity_rate_hz=7.0, latency_s=0.013, velocity_latency_s=0.013)
    for t, nav in drive(cond, 2.0):
        if nav.t_s > 0:
            assert nav.x_m == pytest.approx(nav.t_s, abs=1e-9)  # the truth is x = t: exact for a ramp
            assert t - nav.t_s >= 0.013 - 1e-9 and t - nav.t_s < 0.013 + 1 / 7 + 1e-9


def test_noise_is_drawn_once_per_sample_and_has_the_given_sigma():
    cond = NavConditions("x", velocity_rate_hz=5.0, velocity_sigma_ms=0.05, heading_sigma_deg=1.0)
    held, errs = {}, []
    for _, nav in drive(cond, 400.0, truth=lambda t: (0.0, 0.0, 0.0, 1.0, 0.0, 0.0)):
        if nav.t_s in held:
            assert held[nav.t_s] == nav.u_ms  # held between samples, not redrawn every step
        else:
            held[nav.t_s] = nav.u_ms
            errs.append(nav.u_ms - 1.0)
    errs = np.array(errs[1:])
    assert len(errs) > 1900 and abs(errs.std() - 0.05) < 0.005 and abs(errs.mean()) < 0.005


def test_bottom_lock_loss_holds_velocity_and_says_so():
    cond = NavConditions("x", bottom_lock_lost=((1.0, 1.0),))
    got = {round(t, 2): nav for t, nav in drive(cond, 3.0, truth=lambda t: (t, 0.0, 0.0, 1.0 + t, 0.0, 0.0))}
    assert got[0.98].vel_ok and got[0.98].u_ms == pytest.approx(1.98)
    assert not got[1.5].vel_ok and got[1.5].u_ms == pytest.approx(1.98) and got[1.5].x_m == pytest.approx(1.5)
    assert got[2.5].vel_ok and got[2.5].u_ms == pytest.approx(3.5)


def test_dropouts_deliver_nothing_new():
    cond = NavConditions("x", dropouts=((1.0, 0.5),))
    got = {round(t, 2): nav for t, nav in drive(cond, 2.0)}
    assert got[1.4].t_s == pytest.approx(0.98) and got[1.4].att_t_s == pytest.approx(0.98)
    assert got[1.6].t_s == pytest.approx(1.6)


def test_heading_bias_and_random_walk():
    cond = NavConditions("x", heading_bias_deg=2.0)
    for _, nav in drive(cond, 1.0, truth=lambda t: (0, 0, 0.0, 1, 0, 0)):
        assert nav.psi_rad == pytest.approx(math.radians(2.0))
    walk = NavConditions("x", heading_walk_deg_per_sqrt_s=1.0)
    ends = [nav.psi_rad for _, nav in drive(walk, 100.0, n=400, truth=lambda t: (0, 0, 0.0, 1, 0, 0))][-1]
    assert abs(np.degrees(ends).std() - 10.0) < 1.5  # 1 deg/sqrt(s) for 100 s: sigma 10 deg


def test_lanes_take_their_own_rates():
    lanes = {"velocity_rate_hz": np.array([50.0, 5.0]), "velocity_latency_s": np.array([0.0, 0.06])}
    last = None
    for _, nav in drive(IDEAL, 1.0, n=2, lanes=lanes):
        last = nav
    assert last.t_s[0] == pytest.approx(1.0) and last.t_s[1] == pytest.approx(0.8)


def test_draws_stay_between_ideal_and_dvl():
    d = draw_conditions(2000, np.random.default_rng(3))
    assert d["velocity_rate_hz"].min() >= 5.0 - 1e-9 and d["velocity_rate_hz"].max() <= 50.0
    assert 0 <= d["velocity_latency_s"].min() and d["velocity_latency_s"].max() <= 0.06
    assert d["velocity_sigma_ms"].max() <= 0.02 and d["heading_sigma_deg"].max() <= 0.2


@pytest.mark.parametrize(
    "spec, field",
    [
        ({"rate_hz": 0}, "nav.rate_hz"),
        ({"velocity_rate_hz": "fast"}, "nav.velocity_rate_hz"),
        ({"latency_s": -0.1}, "nav.latency_s"),
        ({"velocity_sigma_ms": float("nan")}, "nav.velocity_sigma_ms"),
        ({"dropouts": [[1, -2]]}, "nav.dropouts"),
        ({"bottom_lock_lost": "yes"}, "nav.bottom_lock_lost"),
        ({"preset": "gps"}, "nav.preset"),
        ({"sigma": 1}, "unknown key 'sigma'"),
        ("fog", "unknown nav preset"),
        ({"seed": 1.5}, "nav.seed"),
    ],
)
def test_bad_nav_values_name_the_field(spec, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        nav_conditions(spec, "nav")


def test_a_scenario_carries_its_nav_section():
    base = {"path": [[5, 0], [10, 0]]}
    sc = scenario_from_mapping({**base, "nav": {"preset": "dvl", "velocity_rate_hz": 8}}, "s.yaml")
    assert sc.nav.velocity_rate_hz == 8 and sc.nav.velocity_latency_s == 0.06 and sc.nav.name == "dvl"
    with pytest.raises(ConfigError, match=r"s\.yaml: nav\.latency_s"):
        scenario_from_mapping({**base, "nav": {"latency_s": "late"}}, "s.yaml")


ODD = NavConditions(  # every effect at once: latency, noise, bias, walk, a dropout, a bottom-lock loss
    "odd",
    rate_hz=20.0,
    latency_s=0.03,
    velocity_rate_hz=4.0,
    velocity_latency_s=0.11,
    position_sigma_m=0.3,
    heading_sigma_deg=0.5,
    velocity_sigma_ms=0.02,
    yaw_rate_sigma_dps=0.3,
    heading_bias_deg=1.5,
    heading_walk_deg_per_sqrt_s=0.05,
    dropouts=((3.0, 1.2),),
    bottom_lock_lost=((6.0, 2.0),),
)


def test_one_vehicle_on_floats_is_the_one_lane_arrays_to_the_bit():
    """NavSensor's one-vehicle path (floats where the arrays had one element) against the lanes'
    path on one lane: the same samples, times and lock flags every step, through latency, noise,
    a heading bias and walk, a dropout, a loss of bottom lock and a heading across +-180 deg."""
    c = ODD
    one, lane = NavSensor(c, 0.02), NavSensor(c, 0.02, n=1)
    for i in range(600):
        t = i * 0.02
        psi = math.pi - 0.2 + 0.05 * t  # crosses +-180 deg at t = 4 s
        truth = (3.0 * t, -0.5 * t, psi, 1.0 + 0.1 * math.sin(t), 0.05, 0.05)
        a = one.observe(t, *truth, 0.1, 0.2)
        b = lane.observe(t, *(np.array([v]) for v in truth), 0.1, 0.2)
        got = (a.t_s, a.x_m, a.y_m, a.psi_rad, a.u_ms, a.v_ms, a.r_rads, a.att_time_s, a.vel_ok)
        want = tuple(
            x.item() for x in (b.t_s, b.x_m, b.y_m, b.psi_rad, b.u_ms, b.v_ms, b.r_rads, b.att_time_s, b.vel_ok)
        )
        assert repr(got) == repr(want), i
    assert one.delivered == lane.delivered and one.delivered["velocity"] < 4 * 12


@pytest.mark.parametrize("counter", [False, True])
def test_the_compiled_sample_taking_is_the_numpy_codes_to_the_bit(monkeypatch, counter):
    """NavSensor on lanes with numba's sample taking (sitl.plant.compiled_model.take_samples)
    against its numpy code: drawn rates and latencies per lane, a heading bias and walk, headings
    across +-180 deg, a dropout and a loss of bottom lock, noise from rng or from a LaneNoise.
    Every held value, time and flag at every step bitwise the same."""
    from sitl.plant import compiled_model
    from sitl.sim.counter_rng import LaneNoise

    pytest.importorskip("numba")
    c = ODD
    n = 37
    drawn = draw_conditions(n, np.random.default_rng(4))

    def run():
        noise = LaneNoise(3, np.arange(n)) if counter else None
        sensor = NavSensor(c, 0.02, n=n, lanes=drawn, seed=5, noise=noise)
        rows = []
        phase = np.linspace(0.0, 1.0, n)
        for i in range(500):
            t = i * 0.02
            psi = np.pi - 0.2 + (0.05 + 0.1 * phase) * t  # crosses +-180 deg
            truth = (3.0 * t + phase, -0.5 * t * phase, psi, 1.0 + 0.1 * np.sin(t + phase), 0.05 * phase, 0.05 + phase)
            s = sensor.observe(t, *truth, 0.1, 0.2)
            rows.append((s.t_s, s.x_m, s.y_m, s.psi_rad, s.u_ms, s.v_ms, s.r_rads, s.att_time_s, s.vel_ok))
        return rows, sensor.delivered

    got, delivered = run()
    monkeypatch.setattr(compiled_model, "AVAILABLE", False)
    ref, ref_delivered = run()
    for i, (a, b) in enumerate(zip(got, ref)):
        assert all(np.array_equal(x, y) for x, y in zip(a, b)), i
    assert delivered == ref_delivered and 0 < delivered["velocity"] < delivered["attitude"]
    assert not np.all(ref[350][8])  # (lanes without bottom lock at 7 s)
