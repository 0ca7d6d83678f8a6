"""LOS guidance geometry (paper eq. 3-5), leg switching and the ILOS / ALOS laws."""

import math

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.geometry.angles import wrap_pi as wrap
from autopilot.core.guidance.los import WaypointGuidance, los_angle, sideslip

H = 0.02
DELTA = 6.0


def guidance(**kw):
    g = WaypointGuidance(Params().replace(**{"LOS_DELTA": DELTA, "LOS_SS_TAU": 0.0, **kw}))
    return g


def north_leg(g, start=(0.0, 0.0), end=(100.0, 0.0)):
    g.start(start[0], start[1], [end[0]], [end[1]])


def test_the_law_and_the_crab_angle_on_one_float_are_eq_4_and_the_faded_atan2_to_the_bit():
    """One vehicle's branch-only forms against the formulas with both sides evaluated (numpy's
    arcsin and arctan2 round differently from libm's: the lanes agree to ~1e-16, not the bit)."""
    rng = np.random.default_rng(2)
    for e in [0.0, -0.0, 3.0, -3.0, 3.0000001, -3.0000001, math.nan] + list(rng.normal(0.0, 4.0, 200)):
        e = float(e)
        q = min(max(e / 3.0, -1.0), 1.0)
        want = math.asin(q) if abs(e) <= 3.0 else math.pi / 2 * ((e > 0.0) - (e < 0.0))
        assert repr(los_angle(e, 3.0)) == repr(want), e
    for u in [0.0, -0.1, 0.05, 0.1, 0.3, 0.2] + list(rng.uniform(-0.5, 2.0, 200)):
        u, v = float(u), float(rng.normal(0.0, 0.2))
        fade = min(max((u - 0.05) / (0.3 - 0.05), 0.0), 1.0)
        assert repr(sideslip(u, v, 0.05, 0.3)) == repr(fade * math.atan2(v, u if u > 0.0 else 1.0)), u


def test_on_the_path_heads_along_it():
    g = guidance()
    north_leg(g)
    i = g.step(20.0, 0.0, 1.0, 0.0, H)
    assert i.xtrack_m == pytest.approx(0.0, abs=1e-12) and i.psi_d == pytest.approx(0.0, abs=1e-12)
    assert i.dist_m == pytest.approx(80.0) and i.beta_i == pytest.approx(0.0)


@pytest.mark.parametrize("east,sign", [(2.0, +1), (-2.0, -1)])
def test_right_and_left_of_the_path(east, sign):
    g = guidance()
    north_leg(g)
    i = g.step(50.0, east, 1.0, 0.0, H)
    # eps = d sin(delta) is exactly the perpendicular offset, > 0 to starboard of the leg
    assert i.xtrack_m == pytest.approx(east, rel=1e-12)
    assert i.alpha == pytest.approx(math.asin(east / DELTA))
    assert i.psi_d == pytest.approx(-math.asin(east / DELTA))  # steer back towards the path
    assert sign * i.psi_d < 0


def test_beyond_the_lookahead_steers_perpendicular():
    g = guidance()
    north_leg(g)
    i = g.step(50.0, 10.0, 1.0, 0.0, H)
    assert i.alpha == pytest.approx(math.pi / 2) and i.psi_d == pytest.approx(-math.pi / 2)
    assert los_angle(-7.0, DELTA) == pytest.approx(-math.pi / 2)
    assert los_angle(DELTA, DELTA) == pytest.approx(math.pi / 2)  # continuous at |eps| = Delta


def test_sideslip_is_subtracted_and_faded_in_with_speed():
    g = guidance()
    north_leg(g)
    i = g.step(50.0, 0.0, 1.0, 0.2, H)  # crabbing to starboard at atan(0.2)
    assert i.beta == pytest.approx(math.atan2(0.2, 1.0))
    assert i.psi_d == pytest.approx(-math.atan2(0.2, 1.0))  # head to port so the course is north
    assert sideslip(0.0, 0.5, 0.2, 0.5) == 0.0  # undefined at rest: off
    assert sideslip(0.35, 0.1, 0.2, 0.5) == pytest.approx(0.5 * math.atan2(0.1, 0.35))
    assert sideslip(-1.0, 0.1, 0.2, 0.5) == 0.0  # going astern: off


def test_sideslip_filter_converges_to_the_measured_value():
    g = WaypointGuidance(Params().replace(LOS_SS_TAU=0.5))
    north_leg(g)
    betas = [g.step(50.0, 0.0, 1.0, 0.2, H).beta for _ in range(200)]
    assert betas[0] < 0.1 * math.atan(0.2)
    assert betas[24] == pytest.approx((1 - math.exp(-1.0)) * math.atan(0.2), rel=0.05)  # one time constant
    assert betas[-1] == pytest.approx(math.atan(0.2), rel=1e-3)


def test_wrap_at_180_deg():
    # leg due south: beta_i = pi; a vehicle slightly east (to port of the leg) must be told to
    # turn a few degrees, not spun round through north
    g = guidance()
    north_leg(g, start=(0.0, 0.0), end=(-100.0, 0.0))
    i = g.step(-50.0, 1.0, 1.0, 0.0, H)
    assert i.beta_i == pytest.approx(math.pi)
    assert i.xtrack_m == pytest.approx(-1.0)
    expected = math.pi + math.asin(1.0 / DELTA)  # wraps to -pi + 0.167
    assert i.psi_d == pytest.approx(math.remainder(expected, 2 * math.pi))
    assert -math.pi < i.psi_d <= math.pi


def test_leg_switch_at_acceptance_radius_and_end_of_mission():
    g = guidance(WP_RADIUS=2.0, WP_PASS=0, WP_FILLET=0)
    g.start(0.0, 0.0, [10.0, 10.0], [0.0, 10.0])
    i = g.step(7.9, 0.0, 1.0, 0.0, H)
    assert i.wp_index == 0 and not i.switched
    i = g.step(8.1, 0.0, 1.0, 0.0, H)  # d = 1.9 < 2
    assert i.switched and i.wp_index == 1
    assert i.beta_i == pytest.approx(math.pi / 2)  # now heading east along the second leg
    assert i.xtrack_m == pytest.approx(10.0 - 8.1)  # south of an eastward leg is to starboard
    i = g.step(10.0, 8.5, 1.0, 0.0, H)
    assert i.complete and i.speed_d == 0.0
    assert g.step(10.0, 30.0, 1.0, 0.0, H).complete  # stays complete


def test_missed_waypoint_is_passed_not_chased():
    for passed, expect in ((1, 1), (0, 0)):
        g = guidance(WP_RADIUS=2.0, WP_PASS=passed, WP_FILLET=0)
        g.start(0.0, 0.0, [10.0, 10.0], [0.0, 10.0])
        i = g.step(10.01, -3.0, 1.0, 0.0, H)  # 3 m off, just past the perpendicular
        assert i.wp_index == expect


def test_per_waypoint_radius_and_speed():
    g = guidance(WP_RADIUS=2.0)
    g.start(0.0, 0.0, [10.0, 20.0], [0.0, 0.0], radius=[5.0, np.nan], speed=[0.5, np.nan])
    i = g.step(4.0, 0.0, 1.0, 0.0, H)
    assert i.speed_d == 0.5
    assert g.step(5.5, 0.0, 1.0, 0.0, H).wp_index == 1  # d = 4.5 < 5
    assert g.step(5.5, 0.0, 1.0, 0.0, H).speed_d == 1.0  # the parameter again


def test_ilos_integral_removes_a_constant_offset_bias():
    g = guidance(LOS_LAW="ilos", ILOS_SIGMA=0.5)
    north_leg(g, end=(1e4, 0.0))
    first = g.step(50.0, 1.0, 1.0, 0.0, H).psi_d  # the info record is reused: keep the number
    for _ in range(500):
        last = g.step(50.0, 1.0, 1.0, 0.0, H).psi_d
    # the integral grows while eps > 0 and turns the vehicle further towards the path
    assert last < first < 0.0
    assert first == pytest.approx(-math.atan(1.0 / DELTA))


def test_alos_estimate_grows_with_offset_and_is_bounded():
    g = guidance(LOS_LAW="alos", ALOS_GAMMA=0.5, ALOS_BMAX=20.0)
    north_leg(g, end=(1e4, 0.0))
    for _ in range(2000):
        i = g.step(50.0, 1.0, 1.0, 0.0, H)
    assert i.beta == pytest.approx(math.radians(20.0))


def test_batch_lanes_agree_with_single_vehicle():
    rng = np.random.default_rng(2)
    n = 64
    xs, ys = rng.uniform(-5, 60, n), rng.uniform(-10, 10, n)
    us, vs = rng.uniform(0, 1.5, n), rng.uniform(-0.3, 0.3, n)
    wx, wy = [10.0, 50.0, 50.0], [0.0, 5.0, 40.0]
    batch = guidance(WP_RADIUS=3.0)
    batch.start(np.zeros(n), np.zeros(n), wx, wy)
    for _ in range(3):
        b = batch.step(xs, ys, us, vs, H)
    for j in range(n):
        one = guidance(WP_RADIUS=3.0)
        one.start(0.0, 0.0, wx, wy)
        for _ in range(3):
            s = one.step(float(xs[j]), float(ys[j]), float(us[j]), float(vs[j]), H)
        assert b.psi_d[j] == pytest.approx(s.psi_d, abs=1e-12) and b.wp_index[j] == s.wp_index
        assert bool(b.complete[j]) == s.complete


def test_without_measured_velocity_los_learns_the_crab_from_the_cross_track_error_and_hands_back_smoothly():
    """LOS with learn_crab (bottom lock lost): starts from the last measured sideslip (no jump in
    psi_d), then moves it as ALOS does (d beta/dt = gamma Delta eps / sqrt(Delta^2 + eps^2)); when
    velocity returns, the measured sideslip's filter starts from the learned value."""
    g = WaypointGuidance(Params().replace(LOS_DELTA=DELTA, LOS_SS_TAU=1.0, ALOS_GAMMA=0.1))
    north_leg(g)
    u, v = 1.0, 0.3  # a crab of atan(0.3) measured
    for _ in range(2000):
        i = g.step(10.0, 0.0, u, v, H)
    measured = i.beta
    assert measured == pytest.approx(math.atan2(v, u), abs=1e-6)
    psi_before = i.psi_d
    i = g.step(10.0, 0.0, u, v, H, learn_crab=True)  # on the path: nothing to learn yet
    assert i.psi_d == pytest.approx(psi_before, abs=1e-9) and i.beta == pytest.approx(measured)
    i = g.step(10.0, 1.0, u, v, H, learn_crab=True)  # 1 m right of the path
    grown = measured + H * 0.1 * DELTA * 1.0 / math.sqrt(DELTA**2 + 1.0)
    assert g.beta_hat == pytest.approx(grown) and i.alpha == pytest.approx(math.atan2(1.0, DELTA))
    i = g.step(10.0, 1.0, 1.0, 0.0, H)  # velocity back (a different crab): filtered from the learned one
    assert i.beta == pytest.approx(grown + (1.0 - math.exp(-H / 1.0)) * (0.0 - grown))


def test_the_learning_is_per_lane():
    g = guidance(ALOS_GAMMA=0.1)
    g.start(np.zeros(2), np.zeros(2), [100.0], [0.0])
    g.step(np.array([10.0, 10.0]), np.array([1.0, 1.0]), np.ones(2), np.full(2, 0.3), H)
    i = g.step(
        np.array([10.0, 10.0]), np.array([1.0, 1.0]), np.ones(2), np.full(2, 0.3), H, learn_crab=np.array([True, False])
    )
    assert i.beta[1] == pytest.approx(math.atan2(0.3, 1.0)) and i.beta[0] > i.beta[1]


def _crabbing(psi, water_body, current):
    """Over-ground body velocity (u, v) of a hull at heading psi moving through the water at
    water_body (body axes) in a current (NED), and the course it makes good (rad)."""
    c, s = math.cos(psi), math.sin(psi)
    vn = c * water_body[0] - s * water_body[1] + current[0]
    ve = s * water_body[0] + c * water_body[1] + current[1]
    return c * vn + s * ve, -s * vn + c * ve, math.atan2(ve, vn)


def _on_course(chi, **kw):
    """A guidance on a leg along chi from the origin (LOS_SS_TAU 0), and a point on it."""
    g = guidance(**kw)
    g.start(0.0, 0.0, [200.0 * math.cos(chi)], [200.0 * math.sin(chi)])
    return g, 50.0 * math.cos(chi), 50.0 * math.sin(chi)


def test_the_current_crab_is_the_triangle_s_angle():
    from autopilot.core.guidance.los import current_crab

    # heading north through water at 1 m/s, a 0.5 m/s current from the west: bow 30 deg to port
    assert current_crab(0.0, 0.5, 0.0, 1.0) == pytest.approx(math.asin(0.5))
    assert current_crab(0.0, -0.5, 0.0, 1.0) == pytest.approx(-math.asin(0.5))
    assert current_crab(0.5, 0.0, 0.0, 1.0) == pytest.approx(0.0)  # along the course: no crab
    assert current_crab(0.0, 2.0, 0.0, 1.0) == pytest.approx(math.asin(0.95))  # too strong: capped


@pytest.mark.parametrize("estimate_error", [(0.0, 0.0), (0.1, -0.15)])
def test_on_the_course_the_triangle_asks_the_heading_the_vehicle_has(estimate_error):
    """A hull crabbing along its leg (on the path, on course): with LOS_SS_SRC = 1 psi_d is its
    heading, as with the measured crab, also when the current estimate is wrong (the error lands
    in the water sideslip: the course made good is the same), once the triangle's low-passes have
    settled (LOS_SS_WTAU, 10 s: 200 s of steps)."""
    current = (0.35, 0.35)
    psi = math.radians(100.0)
    u, v, chi = _crabbing(psi, (0.8, 0.03), current)
    for src in (0, 1):
        g, x, y = _on_course(chi, LOS_SS_SRC=src)
        for _ in range(10000):
            i = g.step(
                x, y, u, v, H, psi=psi, cur_n=current[0] + estimate_error[0], cur_e=current[1] + estimate_error[1]
            )
        assert i.xtrack_m == pytest.approx(0.0, abs=1e-9)
        assert i.psi_d == pytest.approx(psi, abs=1e-9)


def test_a_heading_change_moves_the_measured_crab_by_the_current_s_share_but_not_the_triangle():
    """The loop LOS_SS_SRC = 1 removes: the hull turns by d (its water velocity turns with it), the
    current stays. Measured over ground, psi_d follows the heading by c_along / U_og (the first
    order of atan2(v, u) in d); from the triangle it does not move."""
    current = (0.5, 0.0)  # along the leg (north), as on the survey pod's leg with the current
    water = (0.5, 0.0)
    _, _, chi = _crabbing(0.0, water, current)
    d = math.radians(2.0)
    u, v, _ = _crabbing(d, water, current)  # the same water velocity, the hull turned by d
    moved = {}
    for src in (0, 1):
        g, x, y = _on_course(chi, LOS_SS_SRC=src)
        u0, v0, _ = _crabbing(0.0, water, current)
        for _ in range(2000):  # the water speed's low-pass settled
            before = g.step(x, y, u0, v0, H, psi=0.0, cur_n=current[0], cur_e=current[1]).psi_d
        moved[src] = g.step(x, y, u, v, H, psi=d, cur_n=current[0], cur_e=current[1]).psi_d - before
    assert moved[0] == pytest.approx(0.5 / 1.0 * d, rel=0.01)  # c_along / U_og = 0.5 / 1.0
    assert moved[1] == pytest.approx(0.0, abs=1e-9)


def test_the_triangle_on_lanes_agrees_with_single_vehicles():
    rng = np.random.default_rng(3)
    n = 16
    xs, ys = rng.uniform(5, 60, n), rng.uniform(-5, 5, n)
    us, vs, psis = rng.uniform(0.3, 1.5, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-1, 1, n)
    cn, ce = rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n)
    kw = dict(WP_RADIUS=3.0, LOS_SS_SRC=1, LOS_SS_TAU=0.5)
    batch = guidance(**kw)
    batch.start(np.zeros(n), np.zeros(n), [100.0], [0.0])
    for _ in range(5):
        b = batch.step(xs, ys, us, vs, H, psi=psis, cur_n=cn, cur_e=ce)
    for j in range(n):
        one = guidance(**kw)
        one.start(0.0, 0.0, [100.0], [0.0])
        for _ in range(5):
            s = one.step(
                float(xs[j]),
                float(ys[j]),
                float(us[j]),
                float(vs[j]),
                H,
                psi=float(psis[j]),
                cur_n=float(cn[j]),
                cur_e=float(ce[j]),
            )
        assert b.psi_d[j] == pytest.approx(s.psi_d, abs=1e-12)


def test_the_triangle_waits_for_speed_through_the_water():
    """Drifting at rest in a 0.35 m/s current across a leg to the north (no way through the water):
    the triangle must not ask for the crab that current needs at no water speed (asin capped:
    72 deg); it fades in with the water speed. Heading east, with the current, the over-ground
    surge is the current's (above LOS_SS_U0), and still nothing is asked."""
    g, x, y = _on_course(0.0, LOS_SS_SRC=1)
    for _ in range(50):
        i = g.step(x, y, 0.0, 0.35, H, psi=0.0, cur_n=0.0, cur_e=0.35)  # heading north: the current on the beam
    assert abs(i.beta) < 1e-9
    for _ in range(50):
        i = g.step(x, y, 0.35, 0.0, H, psi=math.pi / 2, cur_n=0.0, cur_e=0.35)  # heading along it
    assert abs(i.beta) < 1e-9


@pytest.mark.parametrize("psi_deg", [178.0, -178.0])
def test_the_triangle_fading_in_near_south_stays_near_the_course(psi_deg):
    """Heading about south (the course's angle wraps at +/-180 deg) at a water speed inside the
    fade (half weight): the triangle's crab at the heading is an angle near zero, not near 360
    deg, so the half-weighted sum stays where the measured crab's fade puts it, as with
    LOS_SS_SRC = 0 (found: psi_d spun the vehicle round at a mission's start in SITL)."""
    current = (0.0, 0.05)
    psi = math.radians(psi_deg)
    u, v, chi = _crabbing(psi, (0.35, 0.0), current)
    psi_d = {}
    for src in (0, 1):
        g, x, y = _on_course(chi, LOS_SS_SRC=src)
        for _ in range(3):
            psi_d[src] = g.step(x, y, u, v, H, psi=psi, cur_n=current[0], cur_e=current[1]).psi_d
    assert abs(wrap(psi_d[1] - psi_d[0])) < math.radians(1.0), psi_d
