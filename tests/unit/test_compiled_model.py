"""sitl.plant.compiled_model (numba) against the reference RK4 of sitl.plant.model, to 1e-12."""

import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from autopilot.core.model.hull import COEFFICIENTS, Hull
from sitl.plant import compiled_model
from sitl.plant.model import rk4_components, rk4_step

pytestmark = pytest.mark.skipif(not compiled_model.AVAILABLE, reason="numba not installed (pip install .[jit])")
H = 0.02


def lanes(n=257, seed=5):
    rng = np.random.default_rng(seed)
    s = (
        rng.uniform(-0.5, 2.5, n),
        rng.uniform(-0.8, 0.8, n),
        rng.uniform(-1.0, 1.0, n),
        rng.uniform(-300, 300, n),
        rng.uniform(-300, 300, n),
        rng.uniform(-7.0, 7.0, n),
    )
    inputs = (rng.uniform(-150, 150, n), rng.uniform(-40, 40, n), rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n))
    factors = {name: rng.uniform(0.7, 1.3, n) for name in COEFFICIENTS}
    return s, inputs, factors


def close(a, b):
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("paper", [True, False])
def test_lanes_with_a_perturbed_hull_each_equal_the_reference(paper):
    s, (tau_u, tau_r, cn, ce), factors = lanes()
    hull = replace(Hull(), paper_current_term=paper).scaled(factors)
    got = compiled_model.rk4_lanes(compiled_model.pack(hull, len(s[0])), paper, s, tau_u, tau_r, cn, ce, H)
    close(got, rk4_components(hull, s, tau_u, tau_r, cn, ce, H))


def test_lanes_given_the_headings_cos_and_sin_step_to_the_bit_as_without():
    s, (tau_u, tau_r, cn, ce), factors = lanes()
    k = compiled_model.pack(Hull().scaled(factors), len(s[0]))
    given = compiled_model.rk4_lanes(k, True, s, tau_u, tau_r, cn, ce, H, (np.cos(s[5]), np.sin(s[5])))
    own = compiled_model.rk4_lanes(k, True, s, tau_u, tau_r, cn, ce, H)
    assert all(np.array_equal(a, b) for a, b in zip(given, own))
    wrong = compiled_model.rk4_lanes(k, True, s, tau_u, tau_r, cn, ce, H, (np.cos(s[5] + 0.1), np.sin(s[5] + 0.1)))
    assert not np.array_equal(wrong[3], own[3])  # (the given pair is the one used)


def test_lanes_stepped_in_blocks_and_stages_equal_one_lane_at_a_time_to_the_bit():
    """More lanes than a block and not a multiple of one: each lane what the one-vehicle step gives."""
    n = 2 * compiled_model._RK4_BLOCK + 37
    s, (tau_u, tau_r, cn, ce), factors = lanes(n, seed=9)
    k = compiled_model.pack(Hull().scaled(factors), n)
    got = compiled_model.rk4_lanes(k, True, s, tau_u, tau_r, cn, ce, H)
    for j in range(n):
        one = compiled_model.rk4_one(
            k[j].copy(), True, tuple(float(a[j]) for a in s), *(float(v[j]) for v in (tau_u, tau_r, cn, ce)), H
        )
        assert one == tuple(float(a[j]) for a in got), j


def test_lanes_of_one_hull_and_scalar_inputs_equal_the_reference():
    s, (tau_u, tau_r, _, _), _ = lanes(33)
    hull = Hull()
    got = compiled_model.rk4_lanes(compiled_model.pack(hull, 33), True, s, tau_u, 3.0, 0.2, -0.1, H)
    close(got, rk4_components(hull, s, tau_u, 3.0, 0.2, -0.1, H))


def test_one_vehicle_on_floats_equals_the_reference_over_a_thousand_steps():
    hull = Hull()
    s_ref = s_jit = (0.0, 0.0, 0.0, 0.0, 0.0, 0.3)
    for i in range(1000):  # a turning, accelerating vehicle in a current: every term of eq. 1-2 active
        tau_u, tau_r = 40.0 + 20.0 * np.sin(i / 50.0), 8.0 * np.cos(i / 30.0)
        s_ref = rk4_components(hull, s_ref, tau_u, tau_r, 0.3, -0.2, H)
        s_jit = rk4_step(hull, s_jit, tau_u, tau_r, 0.3, -0.2, H)
    assert all(type(v) is float for v in s_jit)
    close(s_jit, s_ref)


def test_rk4_step_on_lanes_follows_a_new_hull():
    s, (tau_u, tau_r, cn, ce), factors = lanes(8)
    a, b = Hull(), Hull().scaled({k: v[:8] for k, v in factors.items()})
    for hull in (a, b, a):  # the packed coefficients are cached per hull: a new hull must not reuse them
        close(rk4_step(hull, s, tau_u, tau_r, cn, ce, H), rk4_components(hull, s, tau_u, tau_r, cn, ce, H))


def test_uuv_numba_0_runs_the_reference():
    code = "from sitl.plant import compiled_model; print(compiled_model.AVAILABLE)"
    out = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, "UUV_NUMBA": "0"},
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    ).stdout
    assert out.strip() == "False"


def test_the_thrusters_lag_on_lanes_equals_the_reference(monkeypatch):
    from sitl.plant.thrusters import ThrusterBank, ThrusterSpec

    rng = np.random.default_rng(11)
    commands = [(rng.uniform(-2600, 2600, 70), rng.uniform(-2600, 2600, 70)) for _ in range(50)]
    commands[10][0][:3] = (np.nan, np.inf, -np.inf)

    def run():
        bank = ThrusterBank(ThrusterSpec(), 70)
        out = []
        for port, stbd in commands:  # commands beyond max_rpm are clipped; a NaN stays NaN
            out.extend(bank.step(port, stbd, H))
        return out + [bank.rpm_port, bank.rpm_stbd]

    got = run()
    monkeypatch.setattr(compiled_model, "AVAILABLE", False)
    ref = run()
    for a, b in zip(ref, got):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12, equal_nan=True)


def test_the_kept_normals_are_numpys_draw_of_every_lane_and_leave_its_state():
    """normals_kept: rng.standard_normal((rows, n))[:, lanes] to the bit, for any lanes (none,
    some, all), and the generator where that draw leaves it (the next draws the same)."""
    pytest.importorskip("numba")
    pick = np.random.default_rng(0)
    ours, numpys = np.random.default_rng(9), np.random.default_rng(9)
    for trial in range(60):
        n, rows = int(pick.integers(1, 2000)), int(pick.integers(1, 5))
        lanes = np.flatnonzero(pick.random(n) < (0.0 if trial == 0 else 1.0 if trial == 1 else pick.random()))
        got, want = compiled_model.normals_kept(ours, rows, n, lanes), numpys.standard_normal((rows, n))[:, lanes]
        assert got.shape == want.shape == (rows, len(lanes)) and np.array_equal(got, want), trial
    assert np.array_equal(ours.standard_normal(50), numpys.standard_normal(50))
