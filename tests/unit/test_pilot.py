"""The one control step: engagement, parameter changes, bad nav input, end of mission."""

import math

import pytest

from autopilot.core.pilot import Pilot
from autopilot.types import NavState


def nav(t=0.0, x=0.0, y=0.0, psi=0.0, u=0.0, v=0.0, r=0.0):
    return NavState(t, x, y, psi, u, v, r)


def test_no_mission_means_zero_thrust():
    p = Pilot()
    out = p.step(nav())
    assert out.command.rpm_port == 0.0 and out.command.rpm_stbd == 0.0 and not out.active


def test_mission_drives_forward_and_ends_with_zero_thrust():
    p = Pilot()
    p.start_mission(nav(), [50.0], [0.0])
    out = p.step(nav(0.02))
    assert out.active and out.command.rpm_port > 0 and out.command.rpm_stbd > 0
    out = p.step(nav(0.04, x=49.5, u=1.0))  # inside the acceptance radius
    assert p.complete and not out.active
    assert out.command.rpm_port == 0.0 and out.command.rpm_stbd == 0.0


def test_params_take_effect_when_set_and_the_next_step_flies_them():
    """Set between two steps, a parameter acts at once (armed or not: issue 38), so the next step
    is the first to fly it; a controller rebuilt by it is engaged on that step's navigation."""
    p = Pilot()
    p.start_mission(nav(), [50.0], [0.0])
    p.step(nav(0.0, y=1.0, u=1.0))
    p.set_params(p.params.replace(LOS_DELTA=2.0, THR_MAX_N=40.0))
    assert p.guidance.delta == 2.0 and p.mixer.max_thrust_n == 40.0
    out = p.step(nav(0.02, y=1.0, u=1.0))
    assert out.guidance.alpha == pytest.approx(math.asin(0.5))


def test_controller_switch_is_bumpless():
    p = Pilot()
    p.start_mission(nav(), [100.0], [0.0])
    for k in range(200):
        out = p.step(nav(0.02 * k, x=0.02 * k, u=1.0))
    p.set_params(p.params.replace(PILOT_CTRL="pid"))
    out = p.step(nav(4.02, x=4.02, u=1.0))
    assert p.controller == "pid"
    assert abs(out.tau_r_cmd) < 1e-9  # on the path, on heading, no jump


def test_non_finite_nav_gives_zero_thrust_not_an_exception():
    p = Pilot()
    p.start_mission(nav(), [50.0], [0.0])
    for bad in (nav(psi=math.nan), nav(u=math.inf), nav(r=math.nan)):
        out = p.step(bad)
        assert out.command.rpm_port == 0.0 and out.command.rpm_stbd == 0.0
    out = p.step(nav(0.1))  # and it recovers on the next good sample
    assert out.command.rpm_port > 0


def test_switching_nav_timing_rebuilds_the_controllers():
    """NAV_PRED set over MAVLink takes effect at the next step (controllers read it when built)."""
    pilot = Pilot()
    pilot.start_mission(nav(u=0.5), [50.0], [0.0])
    pilot.step(nav(u=0.5), 0.0)
    assert pilot.heading_ctl.timed and pilot.surge_ctl.timed
    pilot.set_params(pilot.params.replace(NAV_PRED=0))
    pilot.step(nav(t=0.02, x=0.01, u=0.5), 0.02)
    assert not pilot.heading_ctl.timed and not pilot.surge_ctl.timed
