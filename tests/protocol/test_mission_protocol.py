"""Vehicle-side mission protocol against the MAVLink spec, driven by a GCS double and a fake clock."""

import pytest
from gcs_double import Gcs, events, of_type, sends, texts

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import Mission, MissionItem, Result
from autopilot.protocol.common import MAV, Reply
from autopilot.protocol.mission import (
    AUTO,
    MAX_RETRIES,
    RETRY_S,
    SPEC,
    UPLOAD_TIMEOUT_S,
    CurrentItemSet,
    MissionProtocol,
    MissionReplaced,
    MissionStore,
    StoreError,
)
from autopilot.protocol.mission import HOME as HOME_ITEM0

HOME = Home(59.88, 10.65)
PTS = [(59.88005, 10.65), (59.8804, 10.6508), (59.8804, 10.6517)]


def proto(item0=SPEC, mission=None):
    return MissionProtocol(MissionStore(mission, HOME), 1, 1, item0)


def upload(p, gcs, points, now=0.0, first_seq=0, with_home=False, kind="int"):
    """Answer every request the vehicle makes, as a GCS would; returns all outputs."""
    wire = ([("home", HOME.lat_deg, HOME.lon_deg)] if with_home else []) + [("wp", la, lo) for la, lo in points]
    out = p.handle(gcs.count(len(wire)), gcs.peer, now)
    log = out
    while True:
        reqs = of_type(out, "MISSION_REQUEST_INT") + of_type(out, "MISSION_REQUEST")
        if not reqs:
            return log
        seq = reqs[0].seq
        _, la, lo = wire[seq]
        msg = (
            gcs.item_int(seq, la, lo, frame=0 if seq == 0 and with_home else 6)
            if kind == "int"
            else gcs.item_float(seq, la, lo)
        )
        out = p.handle(msg, gcs.peer, now)
        log += out


def acks(out):
    return [m.type for m in of_type(out, "MISSION_ACK")]


def test_upload_happy_path_addresses_the_gcs_and_replaces_atomically():
    p, g = proto(), Gcs(link=3)
    out = p.handle(g.count(3), g.peer, 0.0)
    (req,) = sends(out)
    assert req.link == 3 and req.msg.get_type() == "MISSION_REQUEST_INT"
    assert (req.msg.target_system, req.msg.target_component, req.msg.seq) == (255, 190, 0)
    for seq in range(3):
        assert len(p.store.mission) == 0  # nothing replaced before the last item
        out = p.handle(g.item_int(seq, *PTS[seq]), g.peer, 0.1)
    assert acks(out) == [Result.ACCEPTED]
    ack = of_type(out, "MISSION_ACK")[0]
    assert (ack.target_system, ack.target_component) == (255, 190)
    (ev,) = events(out, MissionReplaced)
    assert len(ev.mission) == 3 and p.store.mission is ev.mission
    assert ev.mission.items[1].x == pytest.approx(PTS[1][0], abs=1e-7)
    assert not p.upload_in_progress


def test_legacy_mission_item_is_accepted():
    p, g = proto(), Gcs()
    out = upload(p, g, PTS, kind="float")
    assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 3
    assert p.store.mission.items[2].y == pytest.approx(PTS[2][1])


def test_home_item0_convention_drops_the_home_and_offsets_seq():
    p, g = proto(item0=HOME_ITEM0), Gcs()
    out = upload(p, g, PTS, with_home=True)
    assert acks(out) == [Result.ACCEPTED]
    assert len(p.store.mission) == 3 and p.store.mission.items[0].x == pytest.approx(PTS[0][0], abs=1e-7)
    out = p.handle(g.request_list(), g.peer, 1.0)
    assert of_type(out, "MISSION_COUNT")[0].count == 4
    home = of_type(p.handle(g.request_int(0), g.peer, 1.0), "MISSION_ITEM_INT")[0]
    assert home.x == round(HOME.lat_deg * 1e7) and home.command == 16
    first = of_type(p.handle(g.request_int(1), g.peer, 1.0), "MISSION_ITEM_INT")[0]
    assert first.x == round(PTS[0][0] * 1e7)


@pytest.mark.parametrize("with_home,count", [(True, 4), (False, 3)])
def test_auto_convention_takes_an_absolute_altitude_waypoint_0_as_the_home_and_downloads_as_it_was_sent(
    with_home, count
):
    """QGC (for ArduPilot), MAVProxy, Mission Planner write the home as item 0 in MAV_FRAME_GLOBAL;
    MAVSDK's Mission plugin sends its first waypoint as item 0 in GLOBAL_RELATIVE_ALT_INT."""
    p, g = proto(item0=AUTO), Gcs()
    out = upload(p, g, PTS, with_home=with_home)
    assert acks(out) == [Result.ACCEPTED]
    assert len(p.store.mission) == 3 and p.store.mission.items[0].x == pytest.approx(PTS[0][0], abs=1e-7)
    assert p.offset == int(with_home)
    assert of_type(p.handle(g.request_list(), g.peer, 1.0), "MISSION_COUNT")[0].count == count
    assert of_type(p.handle(g.request_int(0), g.peer, 1.0), "MISSION_ITEM_INT")[0].x == round(
        (HOME.lat_deg if with_home else PTS[0][0]) * 1e7
    )


def test_auto_convention_an_upload_of_the_home_alone_clears_the_mission():
    p, g = proto(item0=AUTO, mission=OLD), Gcs()
    out = upload(p, g, [], with_home=True)
    assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 0


@pytest.mark.parametrize("item0,cleared", [(AUTO, True), (HOME_ITEM0, True), (SPEC, False)])
def test_mavsdk_clear_mission_placeholder_clears_except_where_item_0_is_a_mission_item(item0, cleared):
    """MAVSDK's clear_mission for ArduPilot: one NAV_WAYPOINT, frame GLOBAL_RELATIVE_ALT (3),
    current 1, at latitude/longitude 0 (mission_raw_impl.cpp's empty_item)."""
    p, g = proto(item0=item0, mission=OLD), Gcs()
    out = p.handle(g.count(1), g.peer, 0.0)
    if of_type(out, "MISSION_REQUEST_INT"):
        out = p.handle(g.item_int(0, 0.0, 0.0, frame=3, current=1), g.peer, 0.0)
    if cleared:
        assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 0
        (count,) = of_type(p.handle(g.request_list(), g.peer, 1.0), "MISSION_COUNT")
        assert count.count == 1  # the home alone, as ArduPilot downloads an empty mission
    else:
        assert acks(out) == [Result.INVALID_PARAM5_X] and p.store.mission is OLD  # refused, nothing lost


def test_auto_a_single_real_waypoint_in_a_relative_frame_is_a_mission_not_a_clear():
    p, g = proto(item0=AUTO, mission=OLD), Gcs()
    p.handle(g.count(1), g.peer, 0.0)
    out = p.handle(g.item_int(0, *PTS[0], frame=6), g.peer, 0.0)
    assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 1


def test_spec_convention_keeps_item0():
    p, g = proto(item0=SPEC), Gcs()
    upload(p, g, PTS)
    assert len(p.store.mission) == 3
    assert of_type(p.handle(g.request_list(), g.peer, 1.0), "MISSION_COUNT")[0].count == 3


def test_mavproxy_style_upload_non_int_frames_inside_item_int_with_home_current():
    # MAVProxy: home as item 0 with current=1, frame 0; waypoints frame 3, all in MISSION_ITEM_INT
    p, g = proto(item0=HOME_ITEM0), Gcs()
    p.handle(g.count(3), g.peer, 0.0)
    p.handle(g.item_int(0, HOME.lat_deg, HOME.lon_deg, frame=0, current=1), g.peer, 0.0)
    p.handle(g.item_int(1, *PTS[0], frame=3), g.peer, 0.0)
    out = p.handle(g.item_int(2, *PTS[1], frame=3), g.peer, 0.0)
    assert acks(out) == [Result.ACCEPTED]
    assert [it.frame for it in p.store.mission.items] == [3, 3]


OLD = Mission((MissionItem(16, 6, x=59.9, y=10.7),))


@pytest.mark.parametrize(
    "item_kw,result,needle",
    [
        (dict(command=31000), Result.UNSUPPORTED, "command 31000"),
        (dict(command=2000), Result.UNSUPPORTED, "command 2000 not supported (IMAGE_START_CAPTURE)"),
        (dict(frame=10), Result.UNSUPPORTED_FRAME, "frame 10"),
        (dict(p=(-5, 0, 0, 0)), Result.INVALID_PARAM1, "hold time -5 s"),
        (dict(p=(0, -3, 0, 0)), Result.INVALID_PARAM2, "acceptance radius"),
    ],
)
def test_bad_item_is_rejected_with_its_result_and_the_old_mission_stays(item_kw, result, needle):
    p, g = proto(mission=OLD), Gcs()
    p.handle(g.count(2), g.peer, 0.0)
    p.handle(g.item_int(0, *PTS[0]), g.peer, 0.0)
    out = p.handle(g.item_int(1, *PTS[1], **item_kw), g.peer, 0.0)
    assert acks(out) == [result]
    said = "".join(texts(out))  # a long STATUSTEXT comes in 50-character chunks
    assert "item 1" in said and needle in said
    assert p.store.mission is OLD and not p.upload_in_progress


def test_bad_latitude_is_invalid_param5():
    p, g = proto(mission=OLD), Gcs()
    p.handle(g.count(1), g.peer, 0.0)
    out = p.handle(g.item_float(0, 123.0, 10.0), g.peer, 0.0)
    assert acks(out) == [Result.INVALID_PARAM5_X] and p.store.mission is OLD


def test_too_many_items_is_no_space():
    p, g = proto(mission=OLD), Gcs()
    out = p.handle(g.count(10000), g.peer, 0.0)
    assert acks(out) == [Result.NO_SPACE] and p.store.mission is OLD


def test_missing_item_is_re_requested_then_legacy_then_cancelled():
    p, g = proto(mission=OLD), Gcs()
    p.handle(g.count(3), g.peer, 0.0)
    assert p.tick(RETRY_S * 0.9) == Reply()
    out = p.tick(RETRY_S)
    # no answer to _INT: ask again with both kinds (MAVProxy answers only the legacy one)
    assert [m.seq for m in of_type(out, "MISSION_REQUEST_INT")] == [0]
    assert [m.seq for m in of_type(out, "MISSION_REQUEST")] == [0]
    t = RETRY_S
    for _ in range(MAX_RETRIES - 1):
        t += RETRY_S
        assert of_type(p.tick(t), "MISSION_REQUEST_INT")
    out = p.tick(t + RETRY_S)
    assert acks(out) == [Result.OPERATION_CANCELLED] and texts(out)
    assert p.store.mission is OLD and not p.upload_in_progress


def test_slow_but_steady_upload_completes_and_silence_is_cancelled():
    # 12 items, one every 0.9 s: 10.8 s in all, longer than the 8 s without-progress limit
    p, g = proto(mission=OLD), Gcs()
    pts = [(59.88 + 1e-4 * k, 10.65) for k in range(12)]
    p.handle(g.count(12), g.peer, 0.0)
    t = 0.0
    for seq, (la, lo) in enumerate(pts):
        t += 0.9
        assert not acks(p.tick(t))
        out = p.handle(g.item_int(seq, la, lo), g.peer, t)
    assert acks(out) == [Result.ACCEPTED]
    # a GCS that goes quiet after two items is cancelled within the 8 s limit
    p.handle(g.count(3), g.peer, 20.0)
    p.handle(g.item_int(0, *PTS[0]), g.peer, 20.1)
    p.handle(g.item_int(1, *PTS[1]), g.peer, 20.2)
    got = []
    t = 20.2
    while t < 20.2 + UPLOAD_TIMEOUT_S + 0.01:
        t += 0.05
        got += acks(p.tick(t))
    assert got == [Result.OPERATION_CANCELLED] and len(p.store.mission) == 12


def test_an_upload_that_keeps_talking_without_progress_is_cancelled_after_8_s_exactly():
    """The no-progress limit on its own: a GCS that answers every request with an item ahead of
    the one asked for keeps the retry path from running out (each answer is re-requested), so
    only UPLOAD_TIMEOUT_S can end it -- at 8 s after the last item that counted, not before."""
    assert UPLOAD_TIMEOUT_S == 8.0
    p, g = proto(mission=OLD), Gcs()
    p.handle(g.count(5), g.peer, 0.0)
    p.handle(g.item_int(0, *PTS[0]), g.peer, 0.1)
    p.handle(g.item_int(1, *PTS[1]), g.peer, 0.2)  # the last progress
    cancelled_at = None
    t = 0.2
    while t < 20.0 and cancelled_at is None:
        t = round(t + 0.05, 2)
        if round(t * 100) % 50 == 0:  # every 0.5 s: item 4, while 2 is wanted
            assert [m.seq for m in of_type(p.handle(g.item_int(4, *PTS[2]), g.peer, t), "MISSION_REQUEST_INT")] == [2]
        if acks(out := p.tick(t)):
            assert acks(out) == [Result.OPERATION_CANCELLED]
            cancelled_at = t
    assert cancelled_at == pytest.approx(0.2 + UPLOAD_TIMEOUT_S, abs=0.051)
    assert p.store.mission is OLD and not p.upload_in_progress


def test_duplicate_ignored_and_out_of_order_re_requests():
    p, g = proto(), Gcs()
    p.handle(g.count(3), g.peer, 0.0)
    p.handle(g.item_int(0, *PTS[0]), g.peer, 0.0)
    assert p.handle(g.item_int(0, *PTS[0]), g.peer, 0.0) == Reply()  # duplicate
    out = p.handle(g.item_int(2, *PTS[2]), g.peer, 0.0)  # ahead of the one we asked for
    assert [m.seq for m in of_type(out, "MISSION_REQUEST_INT")] == [1]
    p.handle(g.item_int(1, *PTS[1]), g.peer, 0.0)
    out = p.handle(g.item_int(2, *PTS[2]), g.peer, 0.0)
    assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 3


def test_second_uploader_is_denied_and_the_first_completes():
    p, a, b = proto(mission=OLD), Gcs(link=0), Gcs(link=1, sysid=254, compid=191)
    p.handle(a.count(2), a.peer, 0.0)
    out = p.handle(b.count(5), b.peer, 0.1)
    (ack,) = of_type(out, "MISSION_ACK")
    assert ack.type == Result.DENIED and (ack.target_system, ack.target_component) == (254, 191)
    assert sends(out)[0].link == 1
    assert p.handle(b.item_int(0, *PTS[0]), b.peer, 0.2) == Reply()  # items from the intruder are ignored
    p.handle(a.item_int(0, *PTS[0]), a.peer, 0.3)
    out = p.handle(a.item_int(1, *PTS[1]), a.peer, 0.4)
    assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 2


def test_same_gcs_restarts_its_upload():
    p, g = proto(), Gcs()
    p.handle(g.count(3), g.peer, 0.0)
    p.handle(g.item_int(0, *PTS[0]), g.peer, 0.0)
    out = p.handle(g.count(1), g.peer, 0.1)
    assert of_type(out, "MISSION_REQUEST_INT")[0].seq == 0
    out = p.handle(g.item_int(0, *PTS[2]), g.peer, 0.2)
    assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 1


@pytest.mark.parametrize("mtype", [MAV.MAV_MISSION_TYPE_FENCE, MAV.MAV_MISSION_TYPE_RALLY])
def test_the_mission_list_protocol_refuses_the_other_lists_never_silent(mtype):
    """(The endpoint hands MISSION_TYPE_FENCE to protocol.fence; rally stays unsupported.)"""
    p, g = proto(mission=OLD), Gcs()
    for msg in (g.count(3, mtype), g.request_list(mtype), g.clear_all(mtype), g.request_int(0, mtype)):
        (ack,) = of_type(p.handle(msg, g.peer, 0.0), "MISSION_ACK")
        assert ack.type == Result.UNSUPPORTED and ack.mission_type == mtype
    assert p.store.mission is OLD


def test_download_int_and_legacy_and_bad_seq():
    p, g = proto(), Gcs()
    upload(p, g, PTS)
    (count,) = of_type(p.handle(g.request_list(), g.peer, 1.0), "MISSION_COUNT")
    assert count.count == 3 and (count.target_system, count.target_component) == (255, 190)
    items_int = [of_type(p.handle(g.request_int(s), g.peer, 1.0), "MISSION_ITEM_INT")[0] for s in range(3)]
    items_flt = [of_type(p.handle(g.request(s), g.peer, 1.0), "MISSION_ITEM")[0] for s in range(3)]
    for s, (la, lo) in enumerate(PTS):
        assert items_int[s].seq == s and items_int[s].x == round(la * 1e7) and items_int[s].y == round(lo * 1e7)
        assert items_flt[s].x == pytest.approx(la, abs=1e-7)
    assert items_int[0].current == 1 and items_int[1].current == 0
    assert acks(p.handle(g.request_int(3), g.peer, 1.0)) == [Result.INVALID_SEQUENCE]


def test_clear_all_and_set_current():
    p, g = proto(), Gcs()
    upload(p, g, PTS)
    out = p.handle(g.set_current(2), g.peer, 1.0)
    assert events(out, CurrentItemSet)[0].index == 2
    assert of_type(out, "MISSION_CURRENT")[0].seq == 2 and p.store.current == 2
    out = p.handle(g.set_current(7), g.peer, 1.0)
    assert not events(out) and "does not exist" in texts(out)[0] and p.store.current == 2
    out = p.handle(g.clear_all(), g.peer, 2.0)
    assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 0 and events(out, MissionReplaced)


def test_messages_for_another_vehicle_are_ignored():
    p, g = proto(), Gcs(target=(7, 1))
    assert p.handle(g.count(3), g.peer, 0.0) == Reply()
    assert p.handle(Gcs(target=(1, 5)).request_list(), g.peer, 0.0) == Reply()
    assert of_type(p.handle(Gcs(target=(0, 0)).request_list(), g.peer, 0.0), "MISSION_COUNT")  # broadcast


def test_a_store_that_cannot_persist_keeps_the_old_mission():
    class Full(MissionStore):
        def replace(self, mission):
            raise StoreError("disk full")

    p, g = MissionProtocol(Full(OLD, HOME)), Gcs()
    out = upload(p, g, PTS)
    assert acks(out) == [Result.ERROR] and any("disk full" in t for t in texts(out))
    assert p.store.mission is OLD


def test_deferred_store_acks_only_after_the_write():
    class Disk:
        deferred = True
        written = []

        def write(self, home, mission):
            self.written.append(mission)

    from autopilot.protocol.mission import PersistMission

    p, g, other = MissionProtocol(MissionStore(OLD, HOME, Disk())), Gcs(), Gcs(link=1, sysid=254)
    out = upload(p, g, PTS)
    (req,) = events(out, PersistMission)
    assert not acks(out) and p.store.mission is OLD and p.upload_in_progress
    assert acks(p.handle(other.count(1), other.peer, 0.5)) == [Result.DENIED]  # still storing
    out = p.persisted(req, None)
    assert acks(out) == [Result.ACCEPTED] and len(p.store.mission) == 3 and not p.upload_in_progress
    out = upload(p, g, PTS[:1])
    out = p.persisted(events(out, PersistMission)[0], StoreError("disk full"))
    assert acks(out) == [Result.ERROR] and len(p.store.mission) == 3


def test_a_speed_above_the_limit_is_accepted_clamped_and_said():
    p, g = proto(), Gcs()
    p.handle(g.count(2), g.peer, 0.0)
    p.handle(g.item_int(0, 0, 0, frame=2, command=178, p=(1, 10.0, -1, 0)), g.peer, 0.0)
    out = p.handle(g.item_int(1, *PTS[0]), g.peer, 0.0)
    assert acks(out) == [Result.ACCEPTED] and any("speed 10 m/s clamped to 3" in t for t in texts(out))
