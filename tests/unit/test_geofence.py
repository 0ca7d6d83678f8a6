"""The geofence: geometry by hand, the MAVLink fence items (mavlink.io geofence service), the
upload through the endpoint with MISSION_TYPE_FENCE, the failsafe, SYS_STATUS and persistence."""

import sys
from pathlib import Path

import pytest

from autopilot.config import Params
from autopilot.core.geometry.geo import Home
from autopilot.core.mission.geofence import Fence, FenceCmd, FenceStore, Zone, fence_error, fence_from_items
from autopilot.core.mission.items import Mission, MissionItem, Result
from autopilot.core.mission.store import MissionStore
from autopilot.core.vehicle.behaviour import VehicleBehaviour
from autopilot.core.vehicle.events import Kind
from autopilot.core.vehicle.failsafes import Failsafe
from autopilot.core.vehicle.modes import Mode
from autopilot.core.vehicle.tick import TickInput
from autopilot.protocol.common import MAV
from autopilot.protocol.endpoint import VehicleEndpoint
from autopilot.protocol.fence import FenceReplaced
from autopilot.protocol.params import ParamStore
from autopilot.protocol.telemetry import Snapshot, Telemetry
from autopilot.runtime.storage import FenceFile, file_fence_store
from autopilot.types import NavState

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "protocol"))
from gcs_double import Gcs, events, of_type  # noqa: E402

HOME = Home(59.88, 10.65)
P = Params()


def ll(n, e):
    return HOME.to_latlon(n, e)


def square(cmd, half, n0=0.0, e0=0.0):
    """A square of side 2*half m around (n0, e0) as fence vertex items."""
    pts = [(n0 - half, e0 - half), (n0 - half, e0 + half), (n0 + half, e0 + half), (n0 + half, e0 - half)]
    return tuple(MissionItem(int(cmd), 0, param1=4.0, x=ll(*p)[0], y=ll(*p)[1]) for p in pts)


def circle(cmd, radius, n0=0.0, e0=0.0):
    lat, lon = ll(n0, e0)
    return MissionItem(int(cmd), 0, param1=radius, x=lat, y=lon)


AREA = square(FenceCmd.POLYGON_INCLUSION, 100.0) + (circle(FenceCmd.CIRCLE_EXCLUSION, 10.0, 50.0, 50.0),)


@pytest.mark.parametrize(
    "n,e,inside", [(0, 0, True), (99, -99, True), (101, 0, False), (0, -100.5, False), (50, 50, False), (50, 61, True)]
)
def test_inside_every_inclusion_zone_and_outside_every_exclusion_zone(n, e, inside):
    fence = fence_from_items(AREA)
    assert fence.contains(*ll(n, e)) is inside


def test_a_concave_polygon_by_ray_casting():
    # an L: the notch (north-east quarter) is outside
    pts = [(0, 0), (0, 100), (50, 100), (50, 50), (100, 50), (100, 0)]
    z = Zone(True, tuple(ll(*p) for p in pts))
    assert Fence((z,)).contains(*ll(25, 75)) and not Fence((z,)).contains(*ll(75, 75))
    assert Fence().contains(*ll(1e4, 1e4))  # no zone: nothing to leave


@pytest.mark.parametrize(
    "items,result,needle",
    [
        (AREA[:3], Result.INVALID_PARAM1, "polygon of 4 vertices"),
        ((circle(FenceCmd.CIRCLE_INCLUSION, 0.0),), Result.INVALID_PARAM1, "radius"),
        ((MissionItem(16, 0, x=59.9, y=10.7),), Result.UNSUPPORTED, "not a fence item"),
        ((MissionItem(5003, 1, param1=5.0, x=10.0, y=10.0),), Result.UNSUPPORTED_FRAME, "frame 1"),
        (
            tuple(MissionItem(5001, 0, param1=2.0, x=59.9, y=10.7 + k * 1e-3) for k in range(2)),
            Result.INVALID_PARAM1,
            ">= 3",
        ),
    ],
)
def test_items_that_are_not_a_fence_say_why(items, result, needle):
    err = fence_error(items)
    assert err.result == result and needle in err.text


def test_qgc_style_fence_upload_and_download_through_the_endpoint_and_a_bad_one_changes_nothing():
    store = FenceStore()
    ep = VehicleEndpoint(ParamStore(), MissionStore(Mission(), HOME), fence=store)
    g = Gcs()
    ft = MAV.MAV_MISSION_TYPE_FENCE

    def upload(items):
        out = ep.handle(g.count(len(items), ft), g.peer, 0.0)
        for _ in items:
            (req,) = of_type(out, "MISSION_REQUEST_INT")
            assert req.mission_type == ft
            it = items[req.seq]
            out = ep.handle(
                g.item_int(
                    req.seq, it.x, it.y, command=it.command, frame=it.frame, p=(it.param1, 0, 0, 0), mission_type=ft
                ),
                g.peer,
                0.0,
            )
        return out

    out = upload(AREA)
    (ack,) = of_type(out, "MISSION_ACK")
    assert ack.type == Result.ACCEPTED and ack.mission_type == ft and events(out, FenceReplaced)
    assert len(store.fence.zones) == 2 and len(ep.missions.store.mission) == 0  # the mission untouched
    (count,) = of_type(ep.handle(g.request_list(ft), g.peer, 1.0), "MISSION_COUNT")
    assert count.count == 5 and count.mission_type == ft
    (item,) = of_type(ep.handle(g.request_int(4, ft), g.peer, 1.0), "MISSION_ITEM_INT")
    assert item.command == 5004 and item.param1 == 10.0 and item.mission_type == ft
    out = upload(AREA[:3])  # a polygon short of a vertex
    assert of_type(out, "MISSION_ACK")[0].type == Result.INVALID_PARAM1 and len(store.fence.zones) == 2
    (ack,) = of_type(ep.handle(g.count(1, MAV.MAV_MISSION_TYPE_RALLY), g.peer, 2.0), "MISSION_ACK")
    assert ack.type == Result.UNSUPPORTED  # rally points: answered at once, not kept


class Sim:
    def __init__(self, params=P, fence_items=AREA):
        self.b = VehicleBehaviour(params, MissionStore(Mission(), HOME), HOME, fence=FenceStore(Mission(fence_items)))
        self.t, self.x, self.y = 0.0, 0.0, 0.0

    def tick(self):
        self.t += 0.02
        return self.b.tick(TickInput(self.t, NavState(self.t, self.x, self.y, 0.0, 0.0, 0.0, 0.0), True, True))


@pytest.mark.parametrize("action,mode", [(0, Mode.MANUAL), (1, Mode.RTL), (2, Mode.HOLD), (3, Mode.LOITER)])
def test_a_breach_takes_fence_action(action, mode):
    s = Sim(P.replace(FENCE_ACTION=action))
    s.b.missions.home = HOME
    s.tick()
    v = s.b.vehicle
    assert v.arm(s.b.health)[0] is None
    v.set_mode(Mode.MANUAL, s.b.health)
    s.x = 120.0
    out = s.tick()
    assert any(e.kind is Kind.FAILSAFE and e.failsafe is Failsafe.FENCE for e in out.events) and v.mode is mode
    assert s.b.fence_breached


def test_arming_outside_the_fence_is_refused_and_fence_enable_0_ignores_it():
    s = Sim()
    s.x = 120.0
    s.tick()
    assert "Outside the geofence" in s.b.vehicle.arm(s.b.health)[0]
    off = Sim(P.replace(FENCE_ENABLE=0))
    off.x = 120.0
    off.tick()
    assert off.b.vehicle.arm(off.b.health)[0] is None and not off.b.fence_breached


def test_sys_status_geofence_bits_are_true():
    tel = Telemetry()
    bit = MAV.MAV_SYS_STATUS_GEOFENCE
    (st,) = tel.build(MAV.MAVLINK_MSG_ID_SYS_STATUS, Snapshot())
    assert not st.onboard_control_sensors_present & bit and st.onboard_control_sensors_health & bit  # none: healthy
    (st,) = tel.build(
        MAV.MAVLINK_MSG_ID_SYS_STATUS, Snapshot(fence_present=True, fence_enabled=True, fence_breached=True)
    )
    assert st.onboard_control_sensors_present & bit and st.onboard_control_sensors_enabled & bit
    assert not st.onboard_control_sensors_health & bit
    (st,) = tel.build(MAV.MAVLINK_MSG_ID_SYS_STATUS, Snapshot(fence_present=True, fence_enabled=False))
    assert not st.onboard_control_sensors_enabled & bit


def test_the_fence_survives_a_restart_and_a_broken_file_is_no_fence(tmp_path):
    store = file_fence_store(tmp_path)
    store.replace(Mission(AREA))
    again = file_fence_store(tmp_path)
    assert again.mission.items == AREA and len(again.fence.zones) == 2
    (tmp_path / "fence.json").write_text("{not json")
    assert FenceFile(tmp_path).load() == Mission()
