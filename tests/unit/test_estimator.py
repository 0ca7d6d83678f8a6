"""Dead reckoning (core.navigation.estimator) against hand results: straight lines, the DVL's mounting, a
heading bias's drift, figure-of-merit gating, a GPS fix's Kalman blend, the variance's growth,
bottom lock lost."""

import math

import pytest

from autopilot.core.navigation.estimator import DeadReckoning, EstimatorSettings, RefusalNotice


def run(est, seconds, dvl_hz=5.0, ahrs_hz=50.0, psi=0.0, vx=1.0, vy=0.0, fom=0.01, valid=True, t0=0.0):
    """Feed AHRS at ahrs_hz and DVL at dvl_hz for ``seconds``; returns the end time."""
    steps = int(round(seconds * ahrs_hz))
    k_dvl = int(round(ahrs_hz / dvl_hz))
    for i in range(steps + 1):
        t = t0 + i / ahrs_hz
        est.ahrs(t, psi, 0.0)
        if i % k_dvl == 0:
            est.dvl(t, vx, vy, fom, valid)
    return t0 + seconds


def test_a_straight_line_at_1_m_s_for_10_s_is_10_m():
    est = DeadReckoning()
    t = run(est, 10.0)
    n = est.nav(t)
    assert (n.x_m, n.y_m) == (pytest.approx(10.0, abs=1e-9), pytest.approx(0.0, abs=1e-9))
    assert (n.u_ms, n.v_ms, n.vel_ok) == (1.0, 0.0, True)


def test_the_dvls_mounting_turns_its_velocity_into_the_body_frame():
    est = DeadReckoning(EstimatorSettings(mount_yaw_rad=math.pi / 2))  # DVL x points to starboard
    t = run(est, 5.0, vx=1.0)  # "forward" for the DVL is starboard for the hull
    n = est.nav(t)
    assert n.u_ms == pytest.approx(0.0, abs=1e-12) and n.v_ms == pytest.approx(1.0)
    assert n.y_m == pytest.approx(5.0) and n.x_m == pytest.approx(0.0, abs=1e-9)  # heading north: sway is east


def test_a_heading_bias_drifts_sideways_by_distance_times_its_sine():
    bias = math.radians(0.2)
    est = DeadReckoning()
    t = run(est, 100.0, psi=bias)  # truly north, the AHRS says 0.2 deg east of it
    n = est.nav(t)
    assert n.y_m == pytest.approx(100.0 * math.sin(bias), rel=1e-9)  # 0.35 m: 0.35 % of the 100 m run
    assert n.x_m == pytest.approx(100.0 * math.cos(bias), rel=1e-9)


def test_samples_without_bottom_lock_or_with_a_poor_figure_of_merit_are_not_used():
    est = DeadReckoning(EstimatorSettings(max_fom_ms=0.05))
    assert est.dvl(0.0, 1.0, 0.0, 0.01, True)
    assert not est.dvl(0.2, 5.0, 0.0, 0.2, True)  # fom 0.2 m/s: not trusted
    assert not est.dvl(0.4, 5.0, 0.0, 0.01, False)  # no bottom lock
    assert not est.dvl(0.6, math.nan, 0.0, 0.01, True)
    assert est.counters["rejected"] == 3 and est.u == 1.0


def test_bottom_lock_lost_keeps_dead_reckoning_on_the_last_velocity_and_says_so():
    est = DeadReckoning(EstimatorSettings(lock_timeout_s=1.0))
    t = run(est, 2.0)
    t = run(est, 3.0, valid=False, t0=t + 0.02)  # 3 s without lock
    n = est.nav(t)
    assert not n.vel_ok and n.x_m == pytest.approx(5.0 + 0.02, abs=0.03)  # kept going at the last 1 m/s
    assert not est.health(t).velocity_ok


AT_ONCE = EstimatorSettings(spread_s=0.0)  # the blend's arithmetic, without the feeding-in


def test_a_gps_fix_is_blended_by_its_uncertainty():
    est = DeadReckoning(EstimatorSettings(spread_s=0.0, fix_gate=0.0), position_sigma_m=2.0)
    est.ahrs(0.0, 0.0, 0.0)
    est.fix(0.0, 10.0, -4.0, sigma_m=2.0)  # P = R: halfway
    assert (est.x, est.y) == (pytest.approx(5.0), pytest.approx(-2.0)) and est.P[0, 0] == est.P[1, 1] == pytest.approx(
        2.0
    )
    est.fix(0.0, 5.0, -2.0, sigma_m=1e-3)  # a precise fix: taken
    assert est.health(0.0).position_sigma_m < 2e-3


def test_the_variance_is_a_random_walk_of_held_dvl_errors_plus_a_heading_error_that_grows_with_distance():
    s = EstimatorSettings(heading_sigma_rad=math.radians(0.5), heading_walk_rads=0.0, position_walk_ms=0.03)
    est = DeadReckoning(s)
    t = run(est, 10.0, fom=0.02)  # north at 1 m/s: 51 samples at 5 Hz, each replaced one held 0.2 s
    walk = 50 * (0.02 * 0.2) ** 2 + 0.03**2 * 10.0  # ... and the unmodelled errors' walk over 10 s
    side = (math.radians(0.5) * 10.0) ** 2  # a heading bias turns 10 m run into a sideways error b x 10 m
    assert est.P[0, 0] == pytest.approx(walk) and est.P[1, 1] == pytest.approx(walk + side)
    assert est.P[1, 4] == pytest.approx(-(math.radians(0.5) ** 2) * 10.0)  # east error = -b x distance north
    assert est.health(t).position_sigma_m == pytest.approx(math.sqrt(walk + side / 2.0))  # each axis: the mean


def test_a_late_dvl_sample_gives_the_position_at_its_own_time_and_redoes_the_stretch_since():
    est = DeadReckoning()
    for i in range(11):  # AHRS to 0.2 s heading north, DVL 1 m/s at 0
        if i == 0:
            est.ahrs(0.0, 0.0, 0.0)
            est.dvl(0.0, 1.0, 0.0, 0.01, True)
        else:
            est.ahrs(i * 0.02, 0.0, 0.0)
    est.ahrs(0.26, 0.0, 0.0)  # x = 0.26 at 1 m/s
    assert est.dvl(0.2, 2.0, 0.0, 0.01, True)  # measured at 0.2, arrives after the AHRS at 0.26
    n = est.nav(0.26)
    # the position at the sample's time, the stretch from 0 to 0.2 s on the mean of 1 and 2 m/s
    assert (n.t_s, n.x_m, n.u_ms) == (0.2, pytest.approx(0.3), 2.0)
    assert est.x == pytest.approx(0.3 + 2.0 * 0.06)  # and now, with the new velocity since 0.2
    assert not est.dvl(0.1, 1.0, 0.0, 0.01, True)  # older than the one taken: refused


def test_without_lock_the_uncertainty_grows_with_the_time_lost_and_the_nav_time_moves_on():
    s = EstimatorSettings(heading_sigma_rad=0.0, lock_timeout_s=1.0, lost_sigma_ms=0.1, position_walk_ms=0.0)
    est = DeadReckoning(s)
    t = run(est, 2.0, fom=1e-6)
    t = run(est, 11.0, valid=False, t0=t + 0.02)
    n = est.nav(t)
    assert not n.vel_ok and n.t_s == pytest.approx(t)  # the dead-reckoned position, now
    lost_s = 11.0 + 0.02 - 1.0  # from lock_timeout_s after the last sample
    assert est.lost_sd == pytest.approx(0.1 * lost_s, abs=0.003)
    assert est.health(t).position_sigma_m == pytest.approx(est.lost_sd, rel=1e-3)


def test_a_fix_is_weighed_against_the_whole_uncertainty_and_tells_the_heading_bias():
    est = DeadReckoning(
        EstimatorSettings(
            heading_sigma_rad=math.radians(1.0),
            heading_walk_rads=0.0,
            velocity_sigma_ms=0.0,
            spread_s=0.0,
            position_walk_ms=0.0,
        )
    )
    t = run(est, 100.0, fom=1e-6)  # 100 m north: 1.75 m sideways (east) from the heading alone
    side2 = est.P[1, 1]
    assert math.sqrt(side2) == pytest.approx(math.radians(1.0) * 100.0, rel=1e-3)
    x0, y0 = est.x, est.y
    est.fix(t, x0, y0 + 4.0, sigma_m=math.sqrt(side2))  # 4 m east, as uncertain as the estimate: halfway
    assert (est.x, est.y) == (pytest.approx(x0), pytest.approx(y0 + 2.0))
    assert est.P[1, 1] == pytest.approx(side2 / 2.0)
    # the offset is the heading bias's doing: b -= 2 m / 100 m (the AHRS read west of the truth)
    assert est.b == pytest.approx(-0.02, rel=1e-3) and est.heading == pytest.approx(0.02, rel=1e-3)
    # all of the sideways variance was the bias's, and the fix as good: its variance halves too
    assert est.health(t).heading_bias_sigma_rad == pytest.approx(math.radians(1.0) / math.sqrt(2.0), rel=1e-3)


def test_without_lock_the_held_velocity_is_the_average_since_the_last_turn():
    """Noisy samples averaged (one sample's noise held for a minute is metres); a turn of more than
    hold_turn_rad restarts the average (the body-frame velocity over ground is another after it)."""
    est = DeadReckoning(EstimatorSettings(hold_tau_s=20.0, lock_timeout_s=0.5))
    for k in range(50):  # heading 0, vy alternating +-0.1 around 0.3
        est.ahrs(0.2 * k, 0.0, 0.0)
        est.dvl(0.2 * k, 1.0, 0.3 + (0.1 if k % 2 else -0.1), 0.02, True)
    assert est.held.v == pytest.approx(0.3, abs=0.01) and est.v == pytest.approx(0.4)
    for k in range(50, 60):  # turned 90 deg: a new average from the first sample after the turn
        est.ahrs(0.2 * k, math.pi / 2, 0.0)
        est.dvl(0.2 * k, 1.0, -0.2, 0.02, True)
    assert (est.held.u, est.held.v) == (pytest.approx(1.0), pytest.approx(-0.2))
    n = est.nav(0.2 * 59 + 2.0)  # lock lost: the average is what is held
    assert not n.vel_ok and (n.u_ms, n.v_ms) == (pytest.approx(1.0), pytest.approx(-0.2))


def test_values_no_vehicle_has_are_refused_so_one_corrupt_report_cannot_ruin_the_estimate():
    est = DeadReckoning()
    est.ahrs(0.0, 0.0, 0.0)
    assert est.dvl(0.0, 1.0, 0.0, 0.01, True)
    assert not est.dvl(0.2, 1e308, 0.0, 0.01, True) and not est.dvl(0.4, 0.0, -50.0, 0.01, True)
    est.ahrs(0.5, 0.0, 1e300)  # refused: the last good rate stays
    n = est.nav(0.5)
    assert (n.u_ms, n.r_rads) == (1.0, 0.0) and est.counters["rejected"] == 3


# -- fixes at their measurement time, the innovation gate, the correction fed in ---------------
def test_a_late_fix_is_compared_with_where_the_vehicle_was_when_it_was_measured():
    est = DeadReckoning(AT_ONCE, position_sigma_m=1.0)
    t = run(est, 10.0)  # 1 m/s north: at 10 m now
    x_now = est.x
    assert est.fix(t - 1.5, x_now - 1.5, 0.0, sigma_m=1.0)  # true 1.5 s ago: no innovation
    assert est.x == pytest.approx(x_now, abs=1e-9) and est.fix_ratio == pytest.approx(0.0, abs=1e-9)
    assert est.fix(t - 1.5, x_now - 1.5 + 0.8, 0.0, sigma_m=1e-3)  # 0.8 m ahead of where it was: 0.8 m now too
    assert est.x == pytest.approx(x_now + 0.8, abs=1e-3)


def test_a_fix_older_than_the_history_is_not_placed_and_the_notice_says_why():
    est = DeadReckoning(EstimatorSettings(history_s=2.0))
    t = run(est, 10.0)
    assert not est.fix(t - 3.0, 7.0, 0.0, 1.0) and est.counters["fixes_late"] == 1
    assert est.health(t).fixes_refused == 1
    assert RefusalNotice().news(t, est) == "1 (1 in all), measured 3.0 s ago, before the 2.0 s of estimate kept"


def test_the_position_at_the_tick_moves_on_through_a_lock_loss_without_a_freeze_or_a_step():
    """The DVL's pings stop at 0.74 m/s: the position carried to each 50 Hz tick (what the ground
    station is sent) moves 0.74 m/s x 20 ms a tick through the lock timeout (1 s) and after it;
    carried by the sample's age it froze for the second and then stepped by 0.74 m."""
    from autopilot.protocol.telemetry import Snapshot

    est, snap = DeadReckoning(EstimatorSettings(lock_timeout_s=1.0)), Snapshot()
    t = run(est, 5.0, vx=0.74)
    xs = []
    for i in range(1, 150):  # 3 s of ticks after the last ping, the AHRS going on
        now = t + 0.02 * i
        est.ahrs(now, 0.0, 0.0)
        snap.time_s = now
        snap.take_nav(est.nav(now))
        xs.append(snap.nav.x_m)
    steps = [b - a for a, b in zip(xs, xs[1:])]
    assert min(steps) == pytest.approx(0.74 * 0.02, abs=2e-3) and max(steps) == pytest.approx(0.0148, abs=2e-3)


def test_outliers_beyond_the_gate_are_refused_and_counted():
    est = DeadReckoning(AT_ONCE, position_sigma_m=0.5)
    t = run(est, 5.0)
    x = est.x
    sigma_fix = 1.0
    gate_m = 3.0 * math.sqrt(est.variance() + sigma_fix**2)
    assert not est.fix(t, x + gate_m + 0.1, 0.0, sigma_fix)  # just outside: a multipath outlier
    assert est.x == x and est.counters["fixes_refused"] == 1 and est.fix_ratio > 1.0
    assert est.fix(t, x + gate_m - 0.1, 0.0, sigma_fix)  # just inside: taken
    assert est.x > x


def test_refused_fixes_that_agree_with_each_other_reset_a_drifted_estimate():
    est = DeadReckoning(AT_ONCE, position_sigma_m=0.2)
    t = run(est, 2.0)
    x = est.x
    for k in range(4):  # the estimate is 15 m off: four fixes refused ...
        assert not est.fix(t, x + 15.0 + 0.1 * k, 0.0, 1.0)
    assert est.fix(t, x + 15.0, 0.0, 1.0)  # ... the fifth agreeing one resets to them
    assert est.x == pytest.approx(x + 15.0, abs=0.5)


def test_scattered_outliers_never_reset_the_estimate():
    est = DeadReckoning(AT_ONCE, position_sigma_m=0.2)
    t = run(est, 2.0)
    x = est.x
    for k in range(20):  # 5-20 m off in every direction
        d = 5.0 + 15.0 * ((k * 7) % 10) / 10.0
        a = 2.0 * math.pi * ((k * 3) % 8) / 8.0
        assert not est.fix(t, x + d * math.cos(a), d * math.sin(a), 1.0)
    assert est.x == x


def test_a_correction_is_fed_in_with_no_step_into_the_pilot():
    s = EstimatorSettings(spread_s=2.0, spread_max_ms=0.5)
    est = DeadReckoning(s, position_sigma_m=3.0)
    t = run(est, 2.0, vx=0.0)  # at rest
    assert est.fix(t, 2.0, 0.0, sigma_m=0.01)  # 2 m north of the estimate
    xs = []
    for i in range(1, 501):  # 10 s of 50 Hz AHRS
        est.ahrs(t + i * 0.02, 0.0, 0.0)
        est.dvl(t + i * 0.02, 0.0, 0.0, 0.01, True) if i % 10 == 0 else None
        xs.append(est.nav(t + i * 0.02).x_m)
    steps = [b - a for a, b in zip([0.0] + xs, xs)]
    assert max(abs(d) for d in steps) <= 0.5 * 0.02 + 1e-9  # never more than spread_max_ms x tick
    # capped at 0.01 m a tick while 1 % of what is left is more (the first metre, 2 s), then 1 % a tick
    assert xs[99] == pytest.approx(1.0, abs=1e-3) and xs[-1] == pytest.approx(2.0 - 0.99**400, abs=1e-3)


def test_a_second_late_fix_sees_the_first_ones_correction_even_while_it_is_still_being_fed_in():
    """The history holds the estimate with every correction taken: a fix measured before the last
    one's correction was fed in must not take that correction again."""
    est = DeadReckoning(EstimatorSettings(spread_s=2.0), position_sigma_m=1.0)
    t = run(est, 5.0, vx=0.0)  # at rest at the origin; truth: 1 m north
    assert est.fix(t - 1.0, 1.0, 0.0, sigma_m=1e-3)  # ~1 m correction, now being fed in
    t2 = run(est, 0.5, vx=0.0, t0=t + 0.02)  # half a second later ...
    assert abs(est.corrections.pending_n) > 0.1  # ... much of it still to come
    assert est.fix(t2 - 1.0, 1.0, 0.0, sigma_m=1e-3)  # measured after the first, the same truth
    assert est.fix_ratio < 0.05 and est.x + est.corrections.pending_n == pytest.approx(1.0, abs=1e-2)


def test_a_reset_after_agreeing_refusals_is_fed_in_not_stepped():
    est = DeadReckoning(EstimatorSettings(spread_s=2.0, spread_max_ms=1.0), position_sigma_m=0.2)
    t = run(est, 2.0, vx=0.0)
    x = est.x
    for _ in range(5):  # the estimate is 12 m off: five agreeing fixes reset it ...
        est.fix(t, x + 12.0, 0.0, 1.0)
    assert est.corrections.pending_n == pytest.approx(12.0, abs=0.5) and est.x == x  # ... fed in, not stepped
    est.ahrs(t + 0.02, 0.0, 0.0)
    assert est.x - x == pytest.approx(0.02, abs=1e-9)  # 1 m/s x one tick


def _turn_in_a_current(est, hull, cur=(0.0, 0.5), lost=(60.0, 120.0), t_end=120.0, bias=None, watch=None):
    """The MkII (sitl.plant.model's RK4 of eq. 1-2) driven at 40 N surge for t_end s, a 90 deg turn to
    port 70-85 s (tau_r -6 N m) in a cross-current ``cur``; AHRS at 50 Hz, bottom track at 5 Hz
    (truth, fom 0.01) except inside ``lost``, the thrust told to the estimator each tick.
    Returns the truth's (x, y) at t_end and the true error at the end of the loss."""
    from sitl.plant.model import over_ground, rk4_components

    s = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    h = 0.02
    err_end = None
    for k in range(int(round(t_end / h)) + 1):
        t = k * h
        tau_u, tau_r = 40.0, (-6.0 if 70.0 <= t < 85.0 else 0.0)
        est.thrust(t, tau_u, tau_r)
        u_r, v_r, r, x, y, psi = s
        est.ahrs(t, psi, r)
        if k % 10 == 0:
            cs = (math.cos(psi), math.sin(psi))
            u, v = over_ground(s, *cur, cs) if bias is None else bias(s)
            est.dvl(t, u, v, 0.01, not (lost[0] <= t < lost[1]))
        if abs(t - lost[1]) < h / 2:
            err_end = math.hypot(est.x - x, est.y - y)
        if watch is not None:
            watch(t, est)
        s = rk4_components(hull, s, tau_u, tau_r, *cur, h)
    return s, err_end


def test_without_lock_it_dead_reckons_on_the_hull_model_plus_the_current_it_learnt_across_a_turn():
    from autopilot.core.model.hull import Hull

    hull = Hull()
    est = DeadReckoning(EstimatorSettings(heading_sigma_rad=0.0), hull=hull)
    _, err = _turn_in_a_current(est, hull)
    assert est.cn == pytest.approx(0.0, abs=0.02) and est.ce == pytest.approx(0.5, abs=0.02)
    assert err < 1.0  # the bar: <= 1 m at the end of a 60 s loss across a 90 deg turn
    assert est.counters["current"] > 250  # learnt from every bottom-track sample with the thrust known
    # the body-frame velocity over ground held from before the turn is 20+ m off by then
    held = DeadReckoning(EstimatorSettings(heading_sigma_rad=0.0))
    _, err_held = _turn_in_a_current(held, hull)
    assert err_held > 10.0 * max(err, 0.5)


def test_a_current_learnt_wrong_shows_in_the_position_uncertainty_while_lock_is_lost():
    from autopilot.core.model.hull import Hull

    hull = Hull()
    s = EstimatorSettings(heading_sigma_rad=0.0, water_sigma_ms=0.0, position_walk_ms=0.0)
    est = DeadReckoning(s, hull=hull)
    at_loss = {}

    def watch(t, e):
        if abs(t - 61.0) < 0.01:  # lock_timeout_s into the loss: dead reckoning on the water model
            at_loss.update(pp=0.5 * (e.P[0, 0] + e.P[1, 1]), cc=e.current_sigma() ** 2, on_water=e.on_water)

    _turn_in_a_current(est, hull, lost=(60.0, 1e9), t_end=101.0, watch=watch)
    assert at_loss["on_water"] and 0.0 < at_loss["cc"] < 0.02**2
    # 40 s on the current alone: its error integrates into the position, with the current's random
    # walk on top: P_pp(T) = P_pp(0) + P_cc(0) T^2 + q T^3 / 3 (a random walk integrated)
    T, q = 40.0, s.current_walk_ms**2
    expected = at_loss["pp"] + at_loss["cc"] * T**2 + q * T**3 / 3.0
    assert est.health(101.0).position_sigma_m ** 2 == pytest.approx(expected, rel=0.03)


def test_no_thrust_told_no_water_model():
    from autopilot.core.model.hull import Hull

    est = DeadReckoning(EstimatorSettings(), hull=Hull())
    t = run(est, 10.0, fom=0.01)  # the DVL, never the thrust
    assert est.counters["current"] == 0 and not est.current_known()
    run(est, 5.0, valid=False, t0=t + 0.02)
    assert not est.on_water


def test_refused_fixes_are_told_at_the_first_then_at_most_every_10_s_with_how_many():
    from autopilot.core.navigation.estimator import RefusalNotice

    est = DeadReckoning(EstimatorSettings(spread_s=0.0), position_sigma_m=1.0)
    note = RefusalNotice(10.0)
    est.ahrs(0.0, 0.0, 0.0)
    assert note.news(0.0, est) is None
    told = []
    for k in range(25):  # one multipath outlier a second, 15 m off (never 5 in a row that agree: alternating)
        t = 1.0 + k
        est.ahrs(t, 0.0, 0.0)
        est.fix(t, 15.0 if k % 2 else -15.0, 0.0, 1.0)
        text = note.news(t, est)
        if text is not None:
            told.append((t, text))
    assert [t for t, _ in told] == [1.0, 11.0, 21.0]
    assert told[0][1] == "1 (1 in all), 15.0 m off, 3.5x gate"  # 15 m / (3 sqrt(1 + 1)) m
    assert told[1][1].startswith("10 (11 in all), 15.0 m off")
    assert len("Fix refused: " + told[1][1]) <= 50  # one STATUSTEXT


def test_the_status_ratios_are_the_filters_innovations():
    """EKF_STATUS_REPORT's ratios as ArduPilot's: innovation over its gate (a fix 3 sigma off is 1.0)."""
    from autopilot.core.navigation.estimator import estimator_status

    est = DeadReckoning(EstimatorSettings(spread_s=0.0, fix_gate=3.0, heading_sigma_rad=0.0), position_sigma_m=0.0)
    est.ahrs(0.0, 0.0, 0.0)
    est.fix(0.0, 1.5 * math.sqrt(2.0), 0.0, 1.0)  # S = 0 + 1^2 each axis: 1.5 sqrt 2 sigma off... of a 3 sigma gate
    st = estimator_status(est, 1.0, 0.5, 20.0)
    assert st.position_ratio == pytest.approx(1.5 * math.sqrt(2.0) / 3.0)
    assert estimator_status(est, 20.0, 100.0, 20.0).position_ratio == pytest.approx(
        est.health(20.0).position_sigma_m / 20.0
    )  # no fix for 10 s: the sigma over FS_POS_SIGMA


def test_one_vehicles_nav_state_stays_in_floats_through_fixes_and_current_updates():
    """The pilot takes floats as one vehicle and arrays as lanes (core.lanes.elementwise): a numpy scalar
    leaking from the filter's matrices into x made SITL's pilot stop its thrusters."""
    from autopilot.core.model.hull import Hull

    est = DeadReckoning(EstimatorSettings(), hull=Hull())
    for i in range(200):
        t = i * 0.02
        est.thrust(t, 20.0, 0.0)
        est.ahrs(t, 0.0, 0.0)
        if i % 10 == 0:
            est.dvl(t, 0.5, 0.1, 0.01, i < 150)
        if i % 50 == 49:
            est.fix(t - 1.0, 1.0, 0.5, 1.0)
        n = est.nav(t)
        assert all(
            type(getattr(n, f)) is float
            for f in ("t_s", "x_m", "y_m", "psi_rad", "u_ms", "v_ms", "r_rads", "current_n_ms", "current_e_ms")
        ), n


def test_a_shared_fix_error_keeps_the_sigma_from_shrinking_below_it():
    """Five minutes of 1 Hz acoustic fixes whose topside GNSS puts them all 0.4 m north of the truth
    (its error wanders over a minute: constant over these few), each with 0.3 m of its own noise.
    Taken as independent (their GNSS part added to each one's sigma) the filter averages the bias
    in and believes itself to ~0.13 m: the truth 3 sigma off. With the shared part in its
    covariance, its sigma stays at the shared error's and the truth lies within 2 sigma; the
    position is the fixes' mean either way (nothing else tells the bias)."""
    import random

    rng = random.Random(5)
    gnss = 0.9 * 0.5  # HDOP x UERE: the shared part's sigma (m)
    results = {}
    for shared in (False, True):
        est = DeadReckoning(EstimatorSettings(spread_s=0.0))
        t = 0.0
        for _ in range(300):
            t = run(est, 1.0, t0=t) + 0.02  # 1 m/s north, DVL and AHRS; the truth's north is t
            n, e = est.t + 0.4 + rng.gauss(0.0, 0.3), rng.gauss(0.0, 0.3)
            if shared:
                est.fix(est.t, n, e, 0.3, shared_sigma_m=gnss)
            else:
                est.fix(est.t, n, e, math.hypot(0.3, gnss))
        results[shared] = (math.hypot(est.x - est.t, est.y), est.position_sigma())
    (err_i, sig_i), (err_s, sig_s) = results[False], results[True]
    assert err_i == pytest.approx(0.4, abs=0.1) and err_i > 2.5 * sig_i  # overconfident: 3 sigma off
    assert err_s == pytest.approx(0.4, abs=0.1) and sig_s == pytest.approx(gnss, rel=0.25) and err_s < 2.0 * sig_s
