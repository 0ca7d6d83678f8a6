"""Corner paths (core.guidance.path) against their geometry, and the guidance flying them."""

import math

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.guidance.los import WaypointGuidance
from autopilot.core.guidance.path import FILLET, NONE, PIVOT, build_corners, path_error, planned_path

H = 0.02
RATE = math.radians(8.0)


def corners(pts, accept=2.0, speed=1.0, pivot_deg=0.0, fillet=True):
    pts = np.asarray(pts, float)
    m = len(pts)
    return build_corners(
        pts[:, 0], pts[:, 1], np.full(m, accept), np.full(m, speed), RATE, math.radians(pivot_deg), fillet
    )


def test_a_right_angle_gets_the_arc_that_cuts_exactly_the_acceptance_radius():
    c = corners([(0, 0), (50, 0), (50, 50)])
    r = 2.0 / (math.sqrt(2.0) - 1.0)  # R (1/cos 45 deg - 1) = R_accept
    assert list(c.kind) == [NONE, FILLET, NONE]
    assert c.sigma[1] == 1.0  # north, then east: a right turn
    assert c.radius[1] == pytest.approx(r)
    assert (c.in_x[1], c.in_y[1]) == pytest.approx((50.0 - r, 0.0))
    assert (c.out_x[1], c.out_y[1]) == pytest.approx((50.0, r))
    assert (c.cx[1], c.cy[1]) == pytest.approx((50.0 - r, r))
    assert math.hypot(50.0 - c.cx[1], 0.0 - c.cy[1]) - r == pytest.approx(2.0)  # the corner cut
    assert c.speed[1] == pytest.approx(RATE * r)  # 0.84 m/s: the turn rate allowed
    assert (c.mid_x[1], c.mid_y[1]) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))


def test_the_chords_of_a_circle_give_that_circle_back():
    radius, n = 15.0, 12
    a = np.linspace(0.0, math.pi, n + 1)
    pts = np.stack([radius * np.sin(a), radius - radius * np.cos(a)], axis=1)  # centre (0, 15)
    c = corners(pts)
    chord_angle = math.pi / n
    inner = slice(1, n)
    assert (c.kind[inner] == FILLET).all()
    np.testing.assert_allclose(c.radius[inner], radius * math.cos(chord_angle / 2.0), rtol=1e-12)
    np.testing.assert_allclose(c.cx[inner], 0.0, atol=1e-9)
    np.testing.assert_allclose(c.cy[inner], radius, atol=1e-9)
    # each arc ends where the next begins: the chord's middle
    np.testing.assert_allclose(c.out_x[1 : n - 1], c.in_x[2:n], atol=1e-9)
    np.testing.assert_allclose(c.out_y[1 : n - 1], c.in_y[2:n], atol=1e-9)
    np.testing.assert_allclose(c.in_x[2:n], 0.5 * (pts[1 : n - 1, 0] + pts[2:n, 0]), atol=1e-9)


def test_short_legs_bound_the_arc_to_half_of_each():
    c = corners([(0, 0), (4, 0), (4, 50)], accept=10.0)
    assert c.radius[1] == pytest.approx(2.0)  # t = R tan 45 deg <= 4 / 2
    assert c.in_x[1] == pytest.approx(2.0)


def test_pivots_straight_on_points_and_the_paper_s_legs():
    c = corners([(0, 0), (20, 0), (0, 1), (0, 20), (0, 40)], pivot_deg=120.0)
    assert c.kind[1] == PIVOT and c.speed[1] == 0.0  # ~177 deg: a reversal
    assert c.kind[3] == NONE  # straight on
    assert c.kind[0] == NONE and c.kind[4] == NONE  # the start and the last waypoint
    assert not corners([(0, 0), (50, 0), (50, 50)], fillet=False).any


def test_on_the_arc_the_guidance_heads_along_its_tangent_and_psi_d_is_continuous_through_the_switch():
    g = WaypointGuidance(Params().replace(WP_RADIUS=2.0, LOS_SS_TAU=0.0))
    g.start(0.0, 0.0, [50.0, 50.0], [0.0, 50.0])
    c = g.corners
    r, cx, cy = c.radius[1], c.cx[1], c.cy[1]
    before = after = last = None
    for phi in np.linspace(-math.pi / 2, 0.0, 181)[1:-1]:  # along the arc, from its entry to its exit
        x, y = cx + r * math.cos(phi), cy + r * math.sin(phi)
        i = g.step(x, y, 1.0, 0.0, H)
        assert i.on_arc and i.xtrack_m == pytest.approx(0.0, abs=1e-9)
        assert i.psi_d == pytest.approx(phi + math.pi / 2, abs=1e-9)  # the tangent: no LOS correction
        assert i.speed_d == pytest.approx(c.speed[1])
        if i.switched:
            before, after = last, i.psi_d
            assert phi == pytest.approx(-math.pi / 4, abs=math.pi / 180)  # at the arc's middle
        last = i.psi_d
    assert after - before == pytest.approx(math.pi / 360, abs=1e-6)  # one 0.5 deg sample's worth
    inside = g.step(cx + (r - 0.5) * math.cos(-0.3), cy + (r - 0.5) * math.sin(-0.3), 1.0, 0.0, H)
    assert inside.xtrack_m == pytest.approx(0.5)  # towards the centre of a right turn: right of the path


def test_the_speed_brakes_to_the_corner_at_wp_accel():
    g = WaypointGuidance(Params().replace(WP_RADIUS=2.0, WP_ACCEL=0.1, WP_SPEED=1.0))
    g.start(0.0, 0.0, [50.0, 50.0], [0.0, 50.0])
    c = g.corners
    v_c = c.speed[1]
    for to_go in (0.25, 0.5, 1.0):
        i = g.step(c.in_x[1] - to_go, 0.0, 1.0, 0.0, H)
        assert i.speed_d == pytest.approx(math.sqrt(v_c**2 + 2.0 * 0.1 * to_go))
    assert g.step(10.0, 0.0, 1.0, 0.0, H).speed_d == 1.0  # far from it: the leg's speed


def test_a_pivot_stops_turns_at_the_pivot_rate_and_sets_off_within_10_deg():
    g = WaypointGuidance(Params().replace(WP_RADIUS=2.0, WP_PIVOT_ANGLE=120.0, WP_PIVOT_RATE=10.0, LOS_SS_TAU=0.0))
    g.start(0.0, 0.0, [20.0, 0.0], [0.0, 1.0])  # out and (nearly) back
    i = g.step(19.0, 0.0, 0.5, 0.0, H, psi=0.0)
    assert i.switched and i.pivoting and i.speed_d == 0.0
    refs = [i.psi_d]
    psi = 0.0
    for _ in range(100):
        i = g.step(19.0, 0.0, 0.0, 0.0, H, psi=psi)
        refs.append(i.psi_d)
    steps = np.diff(np.unwrap(refs))
    np.testing.assert_allclose(np.abs(steps), math.radians(10.0) * H, rtol=1e-9)  # the pivot rate
    leg = g.info.beta_i
    i = g.step(19.0, 0.0, 0.0, 0.0, H, psi=leg + math.radians(11.0))
    assert i.pivoting
    g.step(19.0, 0.0, 0.0, 0.0, H, psi=leg + math.radians(9.0))
    assert not g.pivoting
    assert g.step(19.0, 0.0, 0.0, 0.0, H, psi=leg).speed_d == pytest.approx(math.sqrt(2.0 * 0.1 * 1.0), rel=0.01)


def test_an_out_and_back_reversal_is_a_plain_corner_not_an_arc_to_a_point():
    """With pivots off, a reversal's arc (cut within R_accept) shrinks to a point: braked to a
    standstill there, with no direction across its middle, the vehicle never passed it (SITL: an
    out-and-back mission stood beside its far end for 500 s). It is switched as a plain corner."""
    for back in ((0.0, 0.0), (0.0, 0.5)):  # exactly back, and nearly
        c = corners([(0, 0), (20, 0), back], accept=2.0)
        assert c.kind[1] == NONE
    assert corners([(0, 0), (20, 0), (0, 10)], accept=2.0).kind[1] == FILLET  # 153 deg keeps its arc (0.6 m)
    g = WaypointGuidance(Params().replace(WP_RADIUS=2.0, LOS_SS_TAU=0.0))
    g.start(0.0, 0.0, [20.0, 0.0], [0.0, 0.0])
    i = g.step(18.0, 4.7, 0.5, 0.0, H, psi=0.0)  # braking in, a current set it 4.7 m off
    assert not i.switched and i.speed_d > 0.5
    assert g.step(20.01, 4.7, 0.5, 0.0, H, psi=0.0).switched  # past the perpendicular: the way back


def test_set_off_the_leg_while_braking_to_a_pivot_the_vehicle_still_reaches_it():
    """A current sets the vehicle 4.7 m off the leg as it brakes into an out-and-back pivot (seen in
    SITL: an out-and-back mission in paper-current stood still beside its pivot for 500 s). Abreast
    of the waypoint, outside its acceptance radius, the leg still asks for the pivot's approach
    speed (braking to a standstill it asked for ~0 and the line was never crossed); once across
    the line the pivot starts."""
    from autopilot.core.guidance.los import PIVOT_APPROACH_MS

    g = WaypointGuidance(Params().replace(WP_RADIUS=2.0, WP_PIVOT_ANGLE=120.0, LOS_SS_TAU=0.0))
    g.start(0.0, 0.0, [20.0, 0.0], [0.0, 0.0])  # out and straight back
    i = g.step(19.999, 4.7, 0.0, 0.0, H, psi=0.0)  # abreast, 4.7 m off, stopped, heading out
    assert not i.switched and not i.pivoting and i.speed_d == pytest.approx(PIVOT_APPROACH_MS, rel=0.01)
    i = g.step(20.001, 4.7, PIVOT_APPROACH_MS, 0.0, H, psi=0.0)
    assert i.switched and i.pivoting and i.speed_d == 0.0


def test_path_error_is_what_the_guidance_reports():
    pts = [(0, 0), (30, 0), (30, 30), (0, 45)]
    g = WaypointGuidance(Params().replace(WP_RADIUS=3.0, LOS_SS_TAU=0.0))
    g.start(0.0, 0.0, [p[0] for p in pts[1:]], [p[1] for p in pts[1:]])
    rng = np.random.default_rng(4)
    path = planned_path([p[0] for p in pts], [p[1] for p in pts], g.corners, 0.05)
    xs, ys, ks, eps, arcs = [], [], [], [], []
    for s in range(len(path) - 1):
        x, y = path[s] + rng.normal(0.0, 0.3, 2)
        i = g.step(float(x), float(y), 1.0, 0.0, H)
        xs.append(x), ys.append(y), ks.append(int(g.k)), eps.append(i.xtrack_m), arcs.append(i.on_arc)
    got, on_arc = path_error([p[0] for p in pts], [p[1] for p in pts], g.corners, ks, xs, ys)
    np.testing.assert_allclose(got, eps, atol=1e-12)
    assert list(on_arc) == arcs and any(arcs) and not all(arcs)
    from autopilot.core.guidance.path import distance_to_path

    # beyond the first metre (before the start point a line's distance is not the segment's)
    np.testing.assert_allclose(distance_to_path(xs[20:], ys[20:], path), np.abs(eps[20:]), atol=0.01)
