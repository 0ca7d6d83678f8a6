"""Depth in the vehicle (core.vehicle.depth_keeping through the modes): what each mode holds, a
mission's depths as ArduSub reads them, surfacing, and the checks that refuse a depth mode
without a depth. The vehicle is ticked by hand against the heave plant."""

from __future__ import annotations

import math
import random

from autopilot.config import Params
from autopilot.core.control.depth import DepthSample
from autopilot.core.mission.items import Mission, MissionItem
from autopilot.core.model.heave import Heave
from autopilot.core.vehicle.failsafes import Failsafe as F
from autopilot.core.vehicle.modes import Mode
from autopilot.core.vehicle.requests import GuidedTarget
from sitl.plant.heave import heave_step
from sitl.plant.thrusters import VerticalThruster
from tests.unit.test_behaviour import ORIGIN, Sim

H = 0.02


def wp(north, east, alt=0.0):
    lat, lon = ORIGIN.to_latlon(north, east)
    return MissionItem(16, 6, x=lat, y=lon, z=alt)


class DivingSim(Sim):
    """Sim with a depth that follows the vertical thruster through the heave plant (10 Hz samples)."""

    def __init__(self, mission=None, params=None, z0=0.0, sensor=True):
        super().__init__(mission or Mission((wp(200.0, 0.0),)), params or Params())
        self.z, self.w, self.hv, self.thruster = z0, 0.0, Heave(), VerticalThruster()
        self.sensor, self.sample, self.k = sensor, DepthSample(z0, self.t), 0
        self.out = None

    def tick(self, **kw):
        if self.k % 5 == 0:
            self.sample = DepthSample(self.z, self.t)
        self.k += 1
        kw.setdefault("depth", self.sample if self.sensor else None)
        out = super().tick(**kw)
        self.w, self.z = heave_step(self.hv, self.w, self.z, self.thruster.step(out.rpm_vert, H), H, 30.0)
        self.out = out
        return out

    def run(self, seconds, **kw):
        for _ in range(int(round(seconds / H))):
            self.tick(**kw)
        return self


def test_a_2d_mission_at_the_surface_never_turns_the_vertical_thruster():
    """The depth measured at the surface is noise about 0 (+-2 mm here): still the surface."""
    s = DivingSim().armed_in(Mode.AUTO)
    rng = random.Random(3)
    rpms = []
    for _ in range(500):
        rpms.append(s.tick(depth=DepthSample(rng.gauss(0.0, 0.002), s.t)).rpm_vert)
    assert rpms == [0.0] * 500 and s.z == 0.0 and s.b.depth.held == 0.0


def test_auto_dives_to_each_waypoints_depth_and_a_zero_altitude_keeps_it():
    """Waypoint 1 at -4 m (4 m down), waypoint 2 at altitude 0: still 4 m."""
    mission = Mission((wp(60.0, 0.0, -4.0), wp(400.0, 0.0, 0.0)))
    s = DivingSim(mission).armed_in(Mode.AUTO)
    s.run(40.0)
    assert s.out.vertical.target_m == 4.0
    s.run(60.0)
    assert abs(s.z - 4.0) < 0.05
    s.x = 61.0  # past waypoint 1: the leg to waypoint 2 keeps the depth
    s.run(5.0)
    assert s.b.pilot.guidance.k == 2 and s.out.vertical.target_m == 4.0


def test_manual_has_no_depth_hold_alt_hold_holds_where_it_began():
    s = DivingSim(z0=3.0).armed_in(Mode.MANUAL)
    s.run(2.0)
    assert s.out.rpm_vert == 0.0 and s.out.vertical.target_m != s.out.vertical.target_m  # NaN: none
    why, _ = s.b.vehicle.set_mode(Mode.ALT_HOLD, s.b.health)
    assert why is None
    z_then = s.z
    s.run(60.0)
    assert abs(s.out.vertical.target_m - z_then) < 0.01 and abs(s.z - z_then) < 0.05  # (a 10 Hz sample of it)


def test_alt_hold_and_a_mission_with_depths_are_refused_without_a_depth():
    s = DivingSim(sensor=False)
    s.tick()
    why, _ = s.b.vehicle.set_mode(Mode.ALT_HOLD, s.b.health)
    assert why.endswith("depth sensor not connected or stale")
    deep = DivingSim(Mission((wp(60.0, 0.0, -4.0),)), sensor=False)
    deep.tick()
    deep.b.vehicle.set_mode(Mode.AUTO, deep.b.health)
    why, _ = deep.b.vehicle.arm(deep.b.health)
    assert why == "Arm: Depth sensor not connected or stale, the mission has depths"
    # a stale depth is no depth
    stale = DivingSim(Mission((wp(60.0, 0.0, -4.0),)))
    stale.tick(depth=DepthSample(2.0, stale.t - 5.0))
    stale.b.vehicle.set_mode(Mode.AUTO, stale.b.health)
    assert stale.b.vehicle.arm(stale.b.health)[0] is not None


def test_surface_climbs_at_the_ascent_speed_and_stops_at_the_top():
    p = Params()
    s = DivingSim(z0=5.0).armed_in(Mode.ALT_HOLD)
    s.run(5.0)
    s.b.vehicle.set_mode(Mode.SURFACE, s.b.health)
    s.run(10.0)
    v2 = s.out.vertical.loop.info.v2
    assert v2 == -p["DEPTH_SPD_UP"]  # the reference climbs at the allowed speed
    s.run(60.0)
    assert s.z <= 0.1 and s.out.rpm_vert == 0.0  # at the top: the thruster off
    assert s.out.rpm_port == s.out.rpm_stbd == 0.0  # no horizontal route


def test_surfacing_without_a_depth_pushes_up_open_loop_never_down():
    s = DivingSim(z0=5.0).armed_in(Mode.ALT_HOLD)
    s.run(2.0)
    s.b.vehicle.set_mode(Mode.SURFACE, s.b.health)
    stale = DepthSample(5.0, s.t)
    rpms = [s.tick(depth=stale).rpm_vert for _ in range(int(30.0 / H))]
    assert max(rpms[int(1.0 / H) + 1 :]) < 0.0  # after FS_DEPTH_TOUT: up, open loop
    assert max(rpms) <= 0.0 and s.z < 5.0


def test_a_stale_depth_below_the_surface_surfaces_and_never_pushes_down():
    """FS_DEPTH_ACT surface (default): the DEPTH failsafe takes ALT_HOLD to SURFACE, which pushes
    up open loop; with hold, HOLD keeps station and the vertical thruster stays off."""
    s = DivingSim(z0=5.0).armed_in(Mode.ALT_HOLD)
    s.run(5.0)
    stale = DepthSample(5.0, s.t)
    outs = [s.tick(depth=stale) for _ in range(int(5.0 / H))]
    assert all(o.rpm_vert <= 0.0 for o in outs[int(1.0 / H) :]) and outs[-1].rpm_vert < 0.0
    assert s.b.vehicle.mode is Mode.SURFACE and F.DEPTH in s.b.failsafes.active
    texts = [e.text for o in outs for e in o.events if hasattr(e, "text")]
    assert any("depth not measured (last 5.0 m), action surface" in t for t in texts), texts
    h = DivingSim(z0=5.0, params=Params().replace(FS_DEPTH_ACT="hold")).armed_in(Mode.ALT_HOLD)
    h.run(5.0)
    stale = DepthSample(5.0, h.t)
    outs = [h.tick(depth=stale) for _ in range(int(5.0 / H))]
    assert h.b.vehicle.mode is Mode.HOLD and all(o.rpm_vert == 0.0 for o in outs[int(1.0 / H) :])


def test_deeper_than_depth_max_surfaces():
    s = DivingSim(Mission((wp(300.0, 0.0, -8.0),)), Params().replace(DEPTH_MAX=6.0)).armed_in(Mode.AUTO)
    s.run(80.0)
    assert F.DEPTH_LIMIT in s.b.failsafes.active or s.b.vehicle.mode is Mode.SURFACE
    assert s.b.vehicle.mode is Mode.SURFACE and s.z <= 6.3


def test_too_close_to_the_seabed_surfaces():
    s = DivingSim(z0=5.0).armed_in(Mode.ALT_HOLD)
    s.run(2.0, altitude_m=3.0)
    assert s.b.vehicle.mode is Mode.ALT_HOLD
    s.run(1.0, altitude_m=0.8)
    assert s.b.vehicle.mode is Mode.SURFACE


def test_a_depth_that_cannot_be_held_surfaces_after_fs_depth_err_t():
    """A thruster that gives nothing (its RPM ignored): the vehicle floats up off its 5 m."""
    s = DivingSim(z0=5.0).armed_in(Mode.ALT_HOLD)
    s.thruster.step = lambda rpm, h: 0.0
    s.run(40.0)
    assert s.b.vehicle.mode is Mode.SURFACE


def test_guided_goes_to_the_targets_depth():
    s = DivingSim().armed_in(Mode.GUIDED)
    s.b.request(GuidedTarget(100.0, 0.0, -1.0, 3.0), s.t)
    s.run(50.0)
    assert s.out.vertical.target_m == 3.0 and abs(s.z - 3.0) < 0.1


def test_rtl_comes_home_on_the_surface():
    s = DivingSim(z0=4.0).armed_in(Mode.ALT_HOLD)
    s.run(1.0)
    s.x = 100.0
    why, _ = s.b.vehicle.set_mode(Mode.RTL, s.b.health)
    assert why is None
    s.run(60.0)
    assert s.out.vertical.target_m == 0.0 and s.z <= 0.1


def test_the_vertical_thruster_health_is_counted():
    s = DivingSim(Mission((wp(300.0, 0.0, -5.0),))).armed_in(Mode.AUTO)
    s.run(60.0)
    assert s.b.depth.health.figures().reversals[0] == 0
    assert math.isfinite(s.b.depth.health.figures().step_rms_n[0])
