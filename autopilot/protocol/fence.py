"""The geofence over the mission protocol (MISSION_TYPE_FENCE), vehicle side. Sans-I/O.

The same transfer as the mission (protocol.mission: requests, retries, timeouts, one upload at a
time, atomic replacement, every reply to its sender), for the other list a GCS keeps on the
vehicle: QGroundControl's GeoFence editor and MAVSDK's Geofence plugin upload inclusion /
exclusion polygons and circles this way (core.mission.geofence says what they mean). Item 0 is the
first fence item (no home in this list); a list that is not a fence (a polygon whose vertex
count does not match its items, a circle without a radius, a mission command) is refused with
the MAV_MISSION_RESULT that says why, and the old fence stays.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.core.mission.geofence import FenceStore, fence_error
from autopilot.core.mission.items import Mission, MissionItem
from autopilot.protocol.common import MAV, Peer
from autopilot.protocol.mission import SPEC, MissionProtocol

TYPE_FENCE = MAV.MAV_MISSION_TYPE_FENCE


@dataclass(frozen=True)
class FenceReplaced:
    """A new fence was accepted (uploaded or cleared) and is now the store's."""

    items: Mission
    source: object


class FenceProtocol(MissionProtocol):
    mission_type = TYPE_FENCE
    list_name = "Fence"

    def __init__(self, store: FenceStore, sysid: int = 1, compid: int = 1):
        super().__init__(store, sysid, compid, SPEC)

    def _check_item(self, item: MissionItem, index: int, count: int):
        return self.store.check(item, index, count)

    def _check_list(self, items: Mission):
        return fence_error(items.items)

    def _replaced(self, mission: Mission, peer: Peer):
        return FenceReplaced(mission, peer)
