"""Station keeping (core.guidance.station_keeping) and the mixer's bounded astern thrust it uses: the law's
geometry by hand, the mixer against its limits, and the closed loop in a current."""

import math

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.guidance.station_keeping import R_STOP_FRACTION, StationKeeping
from autopilot.core.model.mixer import Mixer
from autopilot.core.pilot import LOITER_REVERSE_MAX, Pilot
from autopilot.core.vehicle.thruster_health import ThrusterHealth

P = Params()
R, GAIN, VMIN, VMAX = P["LOIT_RADIUS"], P["LOIT_SPEED_GAIN"], P["LOIT_SPEED_MIN"], P["WP_SPEED"]


def test_inside_the_radius_the_vehicle_drifts():
    sk = StationKeeping(P)
    sk.start(10.0, 0.0)
    i = sk.step(10.0 - 0.9 * R, 0.0, 0.3)
    assert not i.approach and i.speed_d == 0.0 and i.psi_d == 0.3  # heading left as it is
    assert i.dist_m == pytest.approx(0.9 * R)


def test_outside_it_drives_to_the_point_at_a_speed_that_grows_with_distance():
    sk = StationKeeping(P)
    sk.start(0.0, 0.0)
    i = sk.step(-1.5 * R, 0.0, 0.0)  # south of the point, bow north, at rest: straight at it
    assert i.approach and i.started and i.psi_d == pytest.approx(0.0)
    assert i.speed_d == pytest.approx(min(max(GAIN * 1.5 * R, VMIN), VMAX))
    i = sk.step(-1.5 * R, 0.0, 0.0)
    assert i.approach and not i.started
    far = sk.step(-50.0, 0.0, 0.0)
    assert far.speed_d == pytest.approx(VMAX)


def test_turning_to_the_point_halves_the_speed_at_90_degrees_off():
    sk = StationKeeping(P)
    sk.start(0.0, 0.0)
    i = sk.step(0.0, -3.0 * R, 0.0)  # the point is due east, bow north
    assert i.psi_d == pytest.approx(math.pi / 2)
    assert i.speed_d == pytest.approx(0.5 * min(max(GAIN * 3.0 * R, VMIN), VMAX))


def test_an_approach_ends_close_to_the_point_or_once_past_it():
    sk = StationKeeping(P)
    sk.start(0.0, 0.0)
    sk.step(-1.5 * R, 0.0, 0.0)
    assert sk.step(-1.1 * R_STOP_FRACTION * R, 0.0, 0.0).approach
    assert not sk.step(-0.9 * R_STOP_FRACTION * R, 0.0, 0.0).approach
    sk.start(0.0, 0.0)
    sk.step(-1.5 * R, 0.3, 0.0)
    assert not sk.step(0.6 * R, 0.3, 0.0).approach  # drove past it (the point is astern now)


def test_a_point_astern_is_approached_stern_first_slowly_as_rovers_loit_type_0():
    sk = StationKeeping(P)
    sk.start(0.0, 0.0)
    for _ in range(3):
        i = sk.step(1.5 * R, 0.0, 0.0)  # north of the point, bow north: the point is astern
        assert i.approach and i.astern
        assert i.psi_d == pytest.approx(0.0)  # the stern already points at it: keep the heading
        assert i.speed_d == pytest.approx(-VMIN)  # astern, at the slowest approach speed
    assert not sk.step(0.2 * R, 0.0, 0.0).approach  # close enough


def test_a_stern_first_approach_that_loses_ground_turns_round():
    sk = StationKeeping(P)
    sk.start(0.0, 0.0)
    assert sk.step(1.5 * R, 0.0, 0.0).astern  # the point astern: backing towards it
    i = sk.step(2.5 * R, 0.0, 0.0)  # the current carried it further away meanwhile
    assert i.approach and not i.astern and i.speed_d > 0.0 and i.psi_d == pytest.approx(math.pi)  # bow first


def test_entered_at_speed_it_brakes_first_holding_its_heading():
    sk = StationKeeping(P)
    sk.start(0.0, 0.0)
    i = sk.step(0.0, 0.0, 0.4, u=1.0)
    assert i.approach and i.started and i.speed_d == 0.0 and i.psi_d == 0.4
    i = sk.step(0.8, 0.0, 0.45, u=0.5)
    assert i.approach and not i.started and i.psi_d == 0.4  # the heading it had when braking began
    i = sk.step(1.0, 0.0, 0.45, u=0.05)
    assert not i.approach and not sk.braking  # stopped inside the radius: drift


@pytest.mark.parametrize(
    "tau_u,tau_r", [(0.0, 40.0), (0.0, -40.0), (-200.0, 0.0), (50.0, 30.0), (200.0, -5.0), (-20.0, 10.0)]
)
def test_bounded_astern_thrust_surge_first(tau_u, tau_r):
    m = Mixer(P)
    tmax, arm, f = m.max_thrust_n, m.arm_m, LOITER_REVERSE_MAX
    out = m.mix(tau_u, tau_r, f)
    for t in (out.thrust_port_n, out.thrust_stbd_n):
        assert -f * tmax - 1e-9 <= t <= tmax + 1e-9
    tu = min(max(tau_u, -2 * f * tmax), 2 * tmax)  # surge is cut first ...
    assert out.tau_u_n == pytest.approx(tu)
    room = arm * min(2 * tmax - tu, tu + 2 * f * tmax)  # ... then the moment to what is left
    assert out.tau_r_nm == pytest.approx(min(max(tau_r, -room), room))
    assert out.tau_u_n == pytest.approx(out.thrust_port_n + out.thrust_stbd_n)


def test_full_reverse_keeps_the_steering_first_mixer():
    m = Mixer(P)
    a, b = m.mix(10.0, 35.0), m.mix(10.0, 35.0, 1.0)
    assert (a.thrust_port_n, a.thrust_stbd_n) == (b.thrust_port_n, b.thrust_stbd_n)


@pytest.mark.parametrize("towards,nav,disturbance", [(90.0, None, False), (135.0, "ins", True)])
def test_loiter_in_half_a_metre_per_second_of_current_stays_near_the_point_without_reversals(towards, nav, disturbance):
    """The closed loop (Pilot + MkII model), 2 min in 0.5 m/s of current; also from astern with
    10 Hz navigation and the paper's yaw disturbance (which once drove a stern-first approach
    away for ever). The issue's bar is 3 m RMS over 5 min (bench/bench_loiter.py measures that)."""
    from sitl.plant.sensors import PRESETS, NavSensor
    from sitl.plant.thrusters import ThrusterBank, ThrusterSpec
    from sitl.scenarios.scenario import scenario_from_mapping
    from sitl.sim.closed_loop import _fly, _initial_state, _nav

    env = {"current": {"speed_ms": 0.5, "direction_deg": towards}}
    if disturbance:
        env["yaw_disturbance"] = {"amplitude_nm": 0.2, "period_s": 62.83185307179586}
    sc = scenario_from_mapping(
        {
            "name": "loiter",
            "description": "",
            "path": [[1e6, 0]],
            "speed_ms": 1.0,
            "start": {"x_m": 0, "y_m": 0, "psi_deg": 0, "u_ms": 0, "v_ms": 0, "r_dps": 0},
            "environment": env,
            "max_time_s": 120.0,
        }
    )
    pilot = Pilot(P)
    cn, ce = sc.environment.current_ne(0.0)
    s = _initial_state(sc, cn, ce)
    pilot.start_loiter(_nav(0.0, s, cn, ce), 0.0, 0.0)
    health = ThrusterHealth(pilot.mixer.max_thrust_n, pilot.h)
    dist = []

    def keep(i, t, s, truth, got, out, tp, ts, esc):
        dist.append(math.hypot(s[3], s[4]))
        health.update(out.mix.thrust_port_n, out.mix.thrust_stbd_n)

    sensor = None if nav is None else NavSensor(PRESETS[nav], pilot.h)
    _fly(
        pilot,
        sc.make_hull(),
        ThrusterBank(ThrusterSpec()),
        sc,
        s,
        sc.environment.current_ne,
        sensor,
        P["MIX_ARM"],
        keep,
        None,
    )
    d = np.asarray(dist)
    assert len(d) >= 6000
    assert np.sqrt(np.mean(d**2)) <= 3.0 and d.max() <= 4 * R
    assert health.figures().worst_reversals_per_min <= 3.0
    drift_only = 0.5 * 120.0  # what the current alone would have carried it
    assert d[-1] < 0.1 * drift_only
