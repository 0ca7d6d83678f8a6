"""MAVLink mission protocol, vehicle side (https://mavlink.io/en/services/mission.html). Sans-I/O.

Rules of this file:
- Upload: MISSION_COUNT -> we request each item (MISSION_REQUEST_INT, or the legacy
  MISSION_REQUEST for a GCS that did not answer _INT) -> MISSION_ITEM_INT or MISSION_ITEM ->
  MISSION_ACK. The new mission is checked item by item and replaces the old one only after
  the last item, all at once, through the store (which persists it); any failure leaves the
  old mission untouched and the uploader gets the MAV_MISSION_RESULT that names why, plus a
  STATUSTEXT naming the item.
- Timing (ArduPilot's numbers, inside the spec's): a missing item is re-requested after
  1.0 s, 5 times at most; an upload without progress for 8 s is abandoned with
  OPERATION_CANCELLED. A duplicate of the item just received is ignored; an item ahead of the
  one requested makes us request the right one again.
- One upload at a time: a MISSION_COUNT from another GCS (or another link) while one is in
  flight gets MAV_MISSION_DENIED; one from the same GCS restarts its upload.
- Download: MISSION_REQUEST_LIST -> MISSION_COUNT; each MISSION_REQUEST_INT / MISSION_REQUEST
  is answered with MISSION_ITEM_INT / MISSION_ITEM; a bad seq gets INVALID_SEQUENCE.
- MISSION_CLEAR_ALL clears (ACK ACCEPTED); MISSION_SET_CURRENT answers MISSION_CURRENT.
- Mission types other than MISSION (FENCE, RALLY) get MAV_MISSION_UNSUPPORTED, never silence.
- Every reply goes to the sender's sysid/compid on the link it came from (MAVProxy ignores
  replies not addressed to it exactly).
- Item 0 (``item0``, MIS_ITEM0_HOME): SPEC, the spec/PX4 convention (item 0 is the first mission
  item); HOME, ArduPilot's (item 0 is the home position: dropped on upload, sent as the home on
  download, every seq on the wire is the mission index + 1); AUTO (the default), per upload:
  item 0 is the home when it is a NAV_WAYPOINT in an absolute-altitude global frame (GLOBAL or
  GLOBAL_INT), which is how QGroundControl (for ArduPilot), MAVProxy, Mission Planner and
  MAVSDK's MissionRaw import write the home, and never how a spec-convention client writes its
  first waypoint (MAVSDK's Mission plugin: GLOBAL_RELATIVE_ALT_INT). Downloads, MISSION_CURRENT
  and MISSION_ITEM_REACHED then use the convention of the upload that gave the mission
  (Mission.home_item0, kept with it across restarts; with no mission ever uploaded,
  ArduPilot's). A clear keeps the convention it came in: MISSION_CLEAR_ALL or a count-0 upload
  downloads as count 0 (MAVSDK's Mission plugin cannot read a home item: "Waypoint frame not
  supported"), a clear by the home alone as count 1 (the home, as ArduPilot answers).
- Clearing, every way a client does it: MISSION_CLEAR_ALL; an upload of count 0; with HOME, any
  one-item upload (ArduPilot: item 0 is the home whatever it holds); with AUTO, a one-item
  upload of a NAV_WAYPOINT at latitude/longitude 0 (MAVSDK's clear_mission for ArduPilot, whose
  placeholder is in frame GLOBAL_RELATIVE_ALT: not AUTO's home test) or in a home frame. SPEC
  takes item 0 as a mission item, so the placeholder is refused there (latitude 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from autopilot.core.mission.items import (
    GLOBAL_FRAMES,
    MAX_ITEMS,
    Cmd,
    Frame,
    Mission,
    MissionItem,
    Result,
    check_item,
    clamped_speed,
)
from autopilot.core.mission.store import MissionStore, StoreError
from autopilot.core.vehicle.requests import CurrentItemSet, MissionReplaced
from autopilot.protocol.common import MAV, Peer, Reply, Send, addressed_to_us, statustext

RETRY_S = 1.0
MAX_RETRIES = 5
UPLOAD_TIMEOUT_S = 8.0
TYPE_MISSION = MAV.MAV_MISSION_TYPE_MISSION
__all__ = ["CurrentItemSet", "MissionProtocol", "MissionReplaced", "MissionStore", "PersistMission", "StoreError"]


@dataclass(frozen=True)
class PersistMission:
    """Ask the runtime to write ``mission`` (thread) and then call ``persisted``."""

    mission: Mission
    source: Peer


@dataclass
class _Upload:
    peer: Peer
    count: int  # items on the wire (a home item 0 included)
    offset: int | None  # 1: item 0 is the home; None: AUTO, decided by item 0
    started: float
    items: list = field(default_factory=list)
    last_progress: float = 0.0
    last_request: float = 0.0
    retries: int = 0


SPEC, HOME, AUTO = 0, 1, 2  # MIS_ITEM0_HOME


def looks_like_home(item: MissionItem) -> bool:
    """How ArduPilot-convention GCSs write the home as item 0 (AUTO's test)."""
    return item.command == Cmd.NAV_WAYPOINT and item.frame in (Frame.GLOBAL, Frame.GLOBAL_INT)


def is_clear_placeholder(item: MissionItem, count: int) -> bool:
    """MAVSDK's mission clear for ArduPilot (``clear_mission``: MissionRaw and Mission, its
    ``empty_item``): a one-item upload of a NAV_WAYPOINT at latitude and longitude 0 (frame
    GLOBAL_RELATIVE_ALT), relying on ArduPilot taking item 0 as the home whatever it holds.
    Latitude and longitude 0 is never a waypoint here (check_item refuses it), so AUTO reads
    such an upload as the home alone: an empty mission."""
    return count == 1 and item.command == Cmd.NAV_WAYPOINT and item.x == 0.0 and item.y == 0.0


class MissionProtocol:
    mission_type = TYPE_MISSION  # the list this protocol keeps (protocol.fence: MISSION_TYPE_FENCE)
    list_name = "Mission"

    def __init__(
        self, store: MissionStore, sysid: int = 1, compid: int = 1, item0: int = AUTO, max_depth_m=lambda: math.inf
    ):
        """``max_depth_m()``: the deepest a mission item may ask now (DEPTH_MAX), m."""
        self.store = store
        self.max_depth_m = max_depth_m
        self.sysid, self.compid = sysid, compid
        self.item0 = item0
        self._upload: _Upload | None = None
        self._persisting: PersistMission | None = None
        self._legacy: set[tuple[int, int]] = set()  # GCSs seen answering only MISSION_REQUEST
        self.counters = {"uploads_accepted": 0, "uploads_failed": 0, "downloads": 0}

    @property
    def offset(self) -> int:
        """1 when item 0 on the wire is the home (the mission index is seq - 1), else 0."""
        if self.item0 == AUTO:  # the convention the mission came in; ArduPilot's when there is none
            m = self.store.mission
            return int(m.home_item0 if m.home_item0 is not None else not m.items)
        return int(self.item0 == HOME)

    @property
    def upload_in_progress(self) -> bool:
        return self._upload is not None or self._persisting is not None

    # -- entry points ----------------------------------------------------------------
    def handle(self, msg, peer: Peer, now: float) -> Reply:
        kind = msg.get_type()
        handler = _HANDLERS.get(kind)
        if handler is None or not addressed_to_us(msg, self.sysid, self.compid):
            return Reply()
        return handler(self, msg, peer, now)

    def tick(self, now: float) -> Reply:
        up = self._upload
        if up is None:
            return Reply()
        if now - up.last_progress >= UPLOAD_TIMEOUT_S or (
            now - up.last_request >= RETRY_S and up.retries >= MAX_RETRIES
        ):
            self._upload = None
            self.counters["uploads_failed"] += 1
            return Reply(
                [
                    self._ack(up.peer, Result.OPERATION_CANCELLED),
                    *statustext(
                        MAV.MAV_SEVERITY_WARNING, f"Mission upload timed out at item {len(up.items)}", up.peer.link
                    ),
                ]
            )
        if now - up.last_request >= RETRY_S:
            up.retries += 1
            key = (up.peer.sysid, up.peer.compid)
            if up.retries >= 1 and key not in self._legacy:
                self._legacy.add(key)  # no answer to _INT: try the legacy request too
            return self._request(up, now)
        return Reply()

    # -- helpers ---------------------------------------------------------------------
    def _ack(self, peer: Peer, result: int, mission_type: int | None = None) -> Send:
        mt = self.mission_type if mission_type is None else mission_type
        return Send(MAV.MAVLink_mission_ack_message(peer.sysid, peer.compid, int(result), mt), peer.link)

    def _request(self, up: _Upload, now: float) -> Reply:
        up.last_request = now
        seq = len(up.items)
        p = up.peer
        mt = self.mission_type
        out = [Send(MAV.MAVLink_mission_request_int_message(p.sysid, p.compid, seq, mt), p.link)]
        if (p.sysid, p.compid) in self._legacy:
            out.append(Send(MAV.MAVLink_mission_request_message(p.sysid, p.compid, seq, mt), p.link))
        return Reply(out)

    def _fail(self, up: _Upload, result: Result, text: str) -> Reply:
        self._upload = None
        self.counters["uploads_failed"] += 1
        return Reply([self._ack(up.peer, result), *statustext(MAV.MAV_SEVERITY_ERROR, text, up.peer.link)])

    def _unsupported_type(self, msg, peer: Peer) -> Reply | None:
        mt = getattr(msg, "mission_type", TYPE_MISSION)
        if mt == self.mission_type:
            return None
        return Reply([self._ack(peer, Result.UNSUPPORTED, mt)])

    # -- upload ----------------------------------------------------------------------
    def _on_count(self, msg, peer: Peer, now: float) -> Reply:
        if (r := self._unsupported_type(msg, peer)) is not None:
            return r
        up = self._upload
        if self._persisting is not None:
            return Reply(
                [
                    self._ack(peer, Result.DENIED),
                    *statustext(
                        MAV.MAV_SEVERITY_WARNING, "Mission upload denied: still storing the last one", peer.link
                    ),
                ]
            )
        if up is not None and (up.peer.sysid, up.peer.compid, up.peer.link) != (peer.sysid, peer.compid, peer.link):
            return Reply(
                [
                    self._ack(peer, Result.DENIED),
                    *statustext(
                        MAV.MAV_SEVERITY_WARNING, "Mission upload denied: another upload in progress", peer.link
                    ),
                ]
            )
        count = int(msg.count)
        offset = None if self.item0 == AUTO else int(self.item0 == HOME)
        if count - (offset or 0) > MAX_ITEMS + (offset is None):
            self._upload = None
            return Reply(
                [
                    self._ack(peer, Result.NO_SPACE),
                    *statustext(MAV.MAV_SEVERITY_ERROR, f"Mission of {count} items: at most {MAX_ITEMS}", peer.link),
                ]
            )
        if count <= 0 or (offset == 1 and count == 1):  # nothing, or the home alone
            self._upload = None
            return self._accept(Mission(home_item0=count == 1), peer)
        self._upload = _Upload(peer, count, offset, now, last_progress=now)
        return self._request(self._upload, now)

    def _on_item(self, msg, peer: Peer, now: float) -> Reply:
        up = self._upload
        if getattr(msg, "mission_type", TYPE_MISSION) != self.mission_type:
            return Reply([self._ack(peer, Result.UNSUPPORTED, msg.mission_type)])
        if up is None or (up.peer.sysid, up.peer.compid, up.peer.link) != (peer.sysid, peer.compid, peer.link):
            return Reply()  # not uploading, or not from the uploader: nothing to answer (spec)
        expected = len(up.items)
        seq = int(msg.seq)
        if seq < expected:
            return Reply()  # a duplicate (e.g. answer to both request kinds): already have it
        if seq > expected:
            return self._request(up, now)  # out of order: ask again for the one we need
        if msg.get_type() == "MISSION_ITEM":
            # the legacy request worked; ask this GCS with both from now on
            self._legacy.add((peer.sysid, peer.compid))
        item = item_from_message(msg)
        if up.offset is None:  # AUTO, item 0
            up.offset = int(looks_like_home(item) or is_clear_placeholder(item, up.count))
            if up.count - up.offset > MAX_ITEMS:
                return self._fail(up, Result.NO_SPACE, f"Mission of {up.count - up.offset} items: at most {MAX_ITEMS}")
        index = seq - up.offset
        if index >= 0:
            err = self._check_item(item, index, up.count - up.offset)
            if err is not None:
                text = err.text
                if err.result == Result.UNSUPPORTED and (e := MAV.enums["MAV_CMD"].get(item.command)) is not None:
                    text += f" ({e.name.removeprefix('MAV_CMD_')})"
                return self._fail(up, err.result, f"Mission rejected: {text}")
        up.items.append(item)
        up.last_progress = now
        up.retries = 0
        if len(up.items) < up.count:
            return self._request(up, now)
        self._upload = None
        new = Mission(tuple(up.items[up.offset :]), home_item0=bool(up.offset))
        if (err := self._check_list(new)) is not None:
            self.counters["uploads_failed"] += 1
            return Reply(
                [
                    self._ack(up.peer, err.result),
                    *statustext(MAV.MAV_SEVERITY_ERROR, f"Rejected: {err.text}", up.peer.link),
                ]
            )
        return self._accept(new, peer)

    # -- what differs from one list to the other (protocol.fence overrides these) ------------
    def _check_item(self, item: MissionItem, index: int, count: int):
        return check_item(item, index, count, self.max_depth_m())

    def _check_list(self, items: Mission):
        """The whole list, once every item arrived (a mission's items are checked one by one)."""
        return None

    def _replaced(self, mission: Mission, peer: Peer):
        return MissionReplaced(mission, peer)

    def _accept(self, mission: Mission, peer: Peer) -> Reply:
        if self.store.deferred:
            self._persisting = PersistMission(mission, peer)
            return Reply(events=[self._persisting])
        try:
            self.store.replace(mission)
        except StoreError as exc:
            return self._store_failed(peer, exc)
        return self._accepted(mission, peer)

    def persisted(self, request: PersistMission, error: Exception | None) -> Reply:
        """The runtime wrote (or failed to write) ``request.mission``: commit and ACK."""
        if request is not self._persisting:
            return Reply()
        self._persisting = None
        if error is not None:
            return self._store_failed(request.source, error)
        self.store.commit(request.mission)
        return self._accepted(request.mission, request.source)

    def _store_failed(self, peer: Peer, exc: Exception) -> Reply:
        self.counters["uploads_failed"] += 1
        return Reply(
            [
                self._ack(peer, Result.ERROR),
                *statustext(MAV.MAV_SEVERITY_ERROR, f"Mission not stored: {exc}", peer.link),
            ]
        )

    def _accepted(self, mission: Mission, peer: Peer) -> Reply:
        self.counters["uploads_accepted"] += 1
        out = [
            self._ack(peer, Result.ACCEPTED),
            *statustext(MAV.MAV_SEVERITY_INFO, f"{self.list_name} accepted: {len(mission)} items", peer.link),
        ]
        for i, it in enumerate(mission.items):
            if it.command == Cmd.DO_CHANGE_SPEED and clamped_speed(it.param2) < it.param2:
                out += statustext(
                    MAV.MAV_SEVERITY_WARNING,
                    f"Item {i + self.offset}: speed {it.param2:g} m/s clamped to {clamped_speed(it.param2):g}",
                    peer.link,
                )
        return Reply(out, [self._replaced(mission, peer)])

    # -- download --------------------------------------------------------------------
    def _on_request_list(self, msg, peer: Peer, now: float) -> Reply:
        if (r := self._unsupported_type(msg, peer)) is not None:
            return r
        self.counters["downloads"] += 1
        count = len(self.store.mission) + self.offset
        return Reply(
            [Send(MAV.MAVLink_mission_count_message(peer.sysid, peer.compid, count, self.mission_type), peer.link)]
        )

    def _on_request(self, msg, peer: Peer, now: float) -> Reply:
        if (r := self._unsupported_type(msg, peer)) is not None:
            return r
        seq = int(msg.seq)
        index = seq - self.offset
        items = self.store.mission.items
        if seq < 0 or index >= len(items):
            return Reply([self._ack(peer, Result.INVALID_SEQUENCE)])
        if index < 0:
            home = self.store.home
            item = MissionItem(
                Cmd.NAV_WAYPOINT,
                Frame.GLOBAL,
                x=home.lat_deg if home else 0.0,
                y=home.lon_deg if home else 0.0,
                z=home.alt_m if home else 0.0,
            )
        else:
            item = items[index]
        as_int = msg.get_type() == "MISSION_REQUEST_INT"
        return Reply(
            [
                Send(
                    message_from_item(
                        item, seq, peer, as_int, current=index == self.store.current, mission_type=self.mission_type
                    ),
                    peer.link,
                )
            ]
        )

    def _on_ack(self, msg, peer: Peer, now: float) -> Reply:
        return Reply()  # the end of a download; nothing to do

    # -- clear / set current -----------------------------------------------------------
    def _on_clear_all(self, msg, peer: Peer, now: float) -> Reply:
        if (r := self._unsupported_type(msg, peer)) is not None:
            return r
        return self._accept(Mission(home_item0=False), peer)  # downloads as count 0 (no home item sent)

    def _on_set_current(self, msg, peer: Peer, now: float) -> Reply:
        return self.set_current(int(msg.seq), peer)

    def set_current(self, seq: int, peer: Peer | None) -> Reply:
        """Make wire seq ``seq`` the active item; MISSION_CURRENT to all, or a STATUSTEXT."""
        index = seq - self.offset
        n = len(self.store.mission)
        link = peer.link if peer else None
        if not 0 <= index < n:
            return Reply(
                statustext(
                    MAV.MAV_SEVERITY_WARNING, f"Mission item {seq} does not exist (0-{n - 1 + self.offset})", link
                )
            )
        self.store.set_current(index)
        return Reply([Send(self.mission_current_message())], [CurrentItemSet(index)])

    def mission_current_message(self):
        """MISSION_CURRENT: the current item, the item count and the mission state (MAVSDK reads
        COMPLETE as finished), on the wire's item-0 convention."""
        n = len(self.store.mission)
        return MAV.MAVLink_mission_current_message(
            self.store.current + self.offset if n else 0, n + self.offset if n else 0, int(self.store.state), 0
        )


_HANDLERS = {
    "MISSION_COUNT": MissionProtocol._on_count,
    "MISSION_ITEM_INT": MissionProtocol._on_item,
    "MISSION_ITEM": MissionProtocol._on_item,
    "MISSION_REQUEST_LIST": MissionProtocol._on_request_list,
    "MISSION_REQUEST_INT": MissionProtocol._on_request,
    "MISSION_REQUEST": MissionProtocol._on_request,
    "MISSION_ACK": MissionProtocol._on_ack,
    "MISSION_CLEAR_ALL": MissionProtocol._on_clear_all,
    "MISSION_SET_CURRENT": MissionProtocol._on_set_current,
}


def item_from_message(msg) -> MissionItem:
    """MISSION_ITEM_INT (x, y scaled: 1e7 deg for global frames, 1e4 m for local) or MISSION_ITEM."""
    x, y = float(msg.x), float(msg.y)
    if msg.get_type() == "MISSION_ITEM_INT":
        scale = 1e-7 if msg.frame in GLOBAL_FRAMES else 1e-4
        x, y = x * scale, y * scale
    return MissionItem(
        int(msg.command),
        int(msg.frame),
        float(msg.param1),
        float(msg.param2),
        float(msg.param3),
        float(msg.param4),
        x,
        y,
        float(msg.z),
        int(msg.autocontinue),
    )


def message_from_item(
    item: MissionItem, seq: int, peer: Peer, as_int: bool, current: bool = False, mission_type: int = TYPE_MISSION
):
    args = (
        peer.sysid,
        peer.compid,
        seq,
        item.frame,
        item.command,
        int(current),
        item.autocontinue,
        item.param1,
        item.param2,
        item.param3,
        item.param4,
    )
    if as_int:
        scale = 1e7 if item.frame in GLOBAL_FRAMES else 1e4
        return MAV.MAVLink_mission_item_int_message(
            *args, _int32(item.x * scale), _int32(item.y * scale), item.z, mission_type
        )
    return MAV.MAVLink_mission_item_message(*args, item.x, item.y, item.z, mission_type)


def _int32(v: float) -> int:
    return 0 if not math.isfinite(v) else max(-(2**31), min(2**31 - 1, int(round(v))))
