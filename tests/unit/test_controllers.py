"""Heading and surge controllers against analytic closed-loop results."""

import math

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.control.ds_adrc import DsAdrcHeading, DsAdrcSurge
from autopilot.core.control.dsc import DscHeading
from autopilot.core.control.pid import PidHeading, PidSurge
from autopilot.core.model.hull import Hull
from sitl.plant.model import rk4_components

H = 0.02
HULL = Hull()


def yaw_plant(controller_step, t_end, tau_ext=0.0, limit=None, psi0=0.0):
    """The MkII hull at zero surge (sway-yaw dynamics, eq. 1-2) under the controller."""
    s = (0.0, 0.0, 0.0, 0.0, 0.0, psi0)
    applied = 0.0
    log = []
    for k in range(int(t_end / H)):
        u_r, v_r, r, _x, _y, psi = s
        cmd = controller_step(psi, r, v_r, applied)
        applied = cmd if limit is None else max(-limit, min(limit, cmd))
        s = rk4_components(HULL, s, 0.0, applied + tau_ext, 0.0, 0.0, H)
        log.append((k * H, math.remainder(s[5], 2 * math.pi), cmd, applied))
    return np.array(log)


def test_ds_adrc_heading_rejects_an_unknown_constant_moment():
    c = DsAdrcHeading(Params())
    c.reset(0.0, 0.0)
    ref = math.radians(30.0)
    log = yaw_plant(lambda psi, r, v, applied: c.step(ref, psi, r, applied, H), 40.0, tau_ext=0.5)
    assert abs(log[-1, 1] - ref) < 1e-4  # zero steady error despite 0.5 N m nobody told it about
    assert c.eso.z3 == pytest.approx(HULL.b_yaw * 0.5, rel=0.05)  # and it knows what it cancelled


def test_dsc_heading_keeps_the_analytic_offset_under_an_unknown_moment():
    # model cancelled exactly, so psi'' = u0 + b tau_ext; at rest u0 = k12 alpha = -k11 k12 s1:
    # s1 = psi - ref = b tau_ext / (k11 k12)
    p = Params().replace(DSC_K11=0.5, DSC_K12=1.0, DSC_TAU=0.4)
    c = DscHeading(p, HULL)
    c.reset(0.0, 0.0)
    ref = math.radians(30.0)
    log = yaw_plant(lambda psi, r, v, applied: c.step(ref, psi, r, 0.0, v, 0.0, 0.0, H), 120.0, tau_ext=0.2)
    assert log[-1, 1] - ref == pytest.approx(HULL.b_yaw * 0.2 / (0.5 * 1.0), rel=0.01)


def test_ds_adrc_surge_reaches_speed_with_unknown_drag():
    c = DsAdrcSurge(Params())
    c.reset(0.0)
    u, applied = 0.0, 0.0
    for _ in range(1500):
        applied = c.step(1.0, u, applied, H)
        du = rk4_components(HULL, (u, 0.0, 0.0, 0.0, 0.0, 0.0), applied, 0.0, 0.0, 0.0, H)
        u = du[0]
    assert u == pytest.approx(1.0, abs=1e-4)
    assert applied == pytest.approx(HULL.X_u + HULL.X_uu, rel=1e-3)  # d11(1) * 1: the drag it found


def test_nan_input_gives_zero_and_leaves_the_state_alone():
    c = DsAdrcHeading(Params())
    c.reset(0.3, 0.01)
    c.step(0.5, 0.3, 0.01, 0.0, H)
    before = (c.td.v1, c.td.v2, c.eso.z1, c.eso.z2, c.eso.z3, c.alpha)
    for bad in [
        (math.nan, 0.3, 0.01, 0.0),
        (0.5, math.nan, 0.01, 0.0),
        (0.5, 0.3, math.inf, 0.0),
        (0.5, 0.3, 0.0, math.nan),
    ]:
        assert c.step(*bad, H) == 0.0
        assert not c.info.valid
        assert (c.td.v1, c.td.v2, c.eso.z1, c.eso.z2, c.eso.z3, c.alpha) == before
    s = DsAdrcSurge(Params())
    s.reset(0.5)
    assert s.step(math.nan, 0.5, 0.0, H) == 0.0 and s.eso.z1 == 0.5


def test_reset_is_bumpless():
    c = DsAdrcHeading(Params())
    c.reset(1.2, 0.0)
    assert c.step(1.2, 1.2, 0.0, 0.0, H) == pytest.approx(0.0, abs=1e-12)
    s = DsAdrcSurge(Params())
    s.reset(0.7)
    assert s.step(0.7, 0.7, 0.0, H) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("law", ["ds-adrc", "dsc"])
@pytest.mark.parametrize("r0", [0.1, -0.25])
def test_engaging_while_turning_starts_the_virtual_rate_at_the_turn_rate(law, r0):
    """Eq. 19's alpha11(0) = v12(0) = r at engagement: the second surface s12 = r - alpha starts at
    exactly 0 when the vehicle is already turning, so the first moment does not fight the turn.
    (A reset to alpha = 0 gives s12 = r0 and a kick of -k12 r0 / b10.)"""
    c = DsAdrcHeading(Params()) if law == "ds-adrc" else DscHeading(Params(), HULL)
    c.reset(0.4, r0)
    assert c.alpha == r0 and c.td.v1 == 0.4 and c.td.v2 == r0
    step = (
        (lambda: c.step(0.4 + r0 * H, 0.4 + r0 * H, r0, 0.0, H))
        if law == "ds-adrc"
        else (lambda: c.step(0.4 + r0 * H, 0.4 + r0 * H, r0, 0.0, 0.0, 0.0, 0.0, H))
    )
    step()
    assert c.info.s2 == 0.0
    # the TD moves v12 by at most r h (fhan's acceleration bound), so alpha stays near r0
    assert c.info.alpha == pytest.approx(r0, abs=Params()["ADH_TD_R"] * H + Params()["ADH_K1"] * abs(c.info.s1) + 1e-9)


def test_feeding_the_applied_moment_prevents_windup():
    # a 2 N m actuator limit: the ESO must see what the hull got, or z3 "explains" the missing
    # moment as a disturbance and winds up
    def run(feed_applied):
        c = DsAdrcHeading(Params())
        c.reset(0.0, 0.0)
        log = yaw_plant(
            lambda psi, r, v, applied: c.step(ref, psi, r, applied if feed_applied else c.info.out, H), 60.0, limit=2.0
        )
        return log, c

    ref = math.radians(90.0)
    good, cg = run(True)
    bad, cb = run(False)
    assert abs(good[-1, 1] - ref) < 1e-4 and abs(cg.eso.z3) < 0.01
    assert abs(cb.eso.z3) > 10.0 and np.abs(bad[-500:, 1] - ref).max() > math.radians(5.0)


def test_lanes_agree_with_scalar():
    rng = np.random.default_rng(5)
    n = 32
    refs, psis, rs = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.normal(0, 0.2, n)
    vec = DsAdrcHeading(Params())
    vec.reset(psis, rs)
    out_v = [vec.step(refs, psis + 0.01 * k, rs, 0.3 * np.ones(n), H) for k in range(5)][-1]
    for j in range(n):
        one = DsAdrcHeading(Params())
        one.reset(float(psis[j]), float(rs[j]))
        out = [one.step(float(refs[j]), float(psis[j]) + 0.01 * k, float(rs[j]), 0.3, H) for k in range(5)][-1]
        assert out_v[j] == pytest.approx(out, rel=1e-12, abs=1e-12)


def test_pid_integrators_freeze_in_a_saturated_direction():
    p = Params()
    c = PidHeading(p)
    c.reset(0.0, 0.0)
    for _ in range(100):
        c.step(0.5, 0.0, 0.0, True, False, H)  # wants more moment, mixer says the top is hit
    assert c.i_term == 0.0
    for _ in range(100):
        c.step(0.5, 0.0, 0.0, False, False, H)
    assert c.i_term > 0.0
    s = PidSurge(p)
    s.reset(0.0)
    for _ in range(10000):
        s.step(1.0, 0.0, False, False, H)
    assert s.i_term == pytest.approx(p["PID_SPD_IMAX"])  # clamped
