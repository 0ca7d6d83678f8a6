"""Hypothesis: the vehicle's protocol state machines fed arbitrary message sequences and clocks.

Invariants: nothing raises; the accepted mission changes only through a complete upload whose
every item is valid, a clear, or a count of 0; every upload gets an ACK or a timeout; the
parameters stay within their declared ranges; memory (queued work) stays bounded.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "protocol"))
from gcs_double import Gcs  # noqa: E402

from autopilot.config import PARAMS  # noqa: E402
from autopilot.core.geometry.geo import Home  # noqa: E402
from autopilot.core.mission.items import Mission, MissionItem  # noqa: E402
from autopilot.core.vehicle.vehicle_state import Health  # noqa: E402
from autopilot.protocol.common import MAV, Send  # noqa: E402
from autopilot.protocol.endpoint import VehicleEndpoint  # noqa: E402
from autopilot.protocol.mission import MissionReplaced, MissionStore  # noqa: E402
from autopilot.protocol.params import ParamStore  # noqa: E402

HOME = Home(59.88, 10.65)
OLD = Mission((MissionItem(16, 6, x=59.8801, y=10.6501),))
floats = st.floats(allow_nan=True, allow_infinity=True, width=32)
small = st.integers(-3, 300)
u8 = st.integers(0, 255)
targets = st.sampled_from([(1, 1), (0, 0), (1, 0), (2, 1), (1, 7)])


@st.composite
def messages(draw):
    ts, tc = draw(targets)
    g = Gcs(link=draw(st.integers(0, 2)), sysid=draw(st.sampled_from([255, 254])), compid=190, target=(ts, tc))
    kind = draw(st.integers(0, 13))
    mt = draw(st.sampled_from([0, 0, 0, 1, 2, 255]))
    seq = draw(small)
    if kind == 0:
        m = g.count(draw(st.integers(0, 70000)), mt)
    elif kind == 1:
        m = MAV.MAVLink_mission_item_int_message(
            ts,
            tc,
            seq,
            draw(u8),
            draw(st.integers(0, 65535)),
            draw(u8),
            draw(u8),
            draw(floats),
            draw(floats),
            draw(floats),
            draw(floats),
            draw(st.integers(-(2**31), 2**31 - 1)),
            draw(st.integers(-(2**31), 2**31 - 1)),
            draw(floats),
            mt,
        )
    elif kind == 2:
        m = MAV.MAVLink_mission_item_message(
            ts,
            tc,
            seq,
            draw(u8),
            draw(st.integers(0, 65535)),
            0,
            1,
            draw(floats),
            draw(floats),
            draw(floats),
            draw(floats),
            draw(floats),
            draw(floats),
            draw(floats),
            mt,
        )
    elif kind == 3:
        m = g.request_list(mt)
    elif kind == 4:
        m = g.request_int(seq, mt)
    elif kind == 5:
        m = g.request(seq)
    elif kind == 6:
        m = g.clear_all(mt)
    elif kind == 7:
        m = g.set_current(draw(st.integers(0, 65535)))
    elif kind == 8:
        m = MAV.MAVLink_mission_ack_message(ts, tc, draw(u8), mt)
    elif kind == 9:
        name = draw(st.sampled_from([s.name for s in PARAMS] + ["", "X" * 16, "LOS_DELT"]))
        m = MAV.MAVLink_param_set_message(ts, tc, name.encode(), draw(floats), draw(u8))
    elif kind == 10:
        m = MAV.MAVLink_param_request_read_message(
            ts, tc, draw(st.sampled_from([b"WP_RADIUS", b"", b"NOPE"])), draw(st.integers(-1, 200))
        )
    elif kind == 11:
        m = MAV.MAVLink_param_request_list_message(ts, tc)
    elif kind == 12:
        m = MAV.MAVLink_command_long_message(
            ts,
            tc,
            draw(st.sampled_from([400, 176, 300, 224, 179, 192, 178, 20, 512, 511, 520, 31000])),
            draw(u8),
            *[draw(floats) for _ in range(7)],
        )
    else:
        m = MAV.MAVLink_command_int_message(
            ts,
            tc,
            draw(u8),
            draw(st.sampled_from([192, 179, 400, 176])),
            0,
            0,
            *[draw(floats) for _ in range(4)],
            draw(st.integers(-(2**31), 2**31 - 1)),
            draw(st.integers(-(2**31), 2**31 - 1)),
            draw(floats),
        )
    return m, g.peer


class Ledger(MissionStore):
    """A store that records every replacement for the invariant checks."""

    def __init__(self):
        super().__init__(OLD, HOME)
        self.replaced: list[Mission] = []

    def replace(self, mission):
        super().replace(mission)
        self.replaced.append(mission)


def check_outputs(out):
    mav = MAV.MAVLink(None, 1, 1)
    assert all(isinstance(o, Send) for o in out.sends) and not any(isinstance(e, Send) for e in out.events)
    for o in out.sends:
        o.msg.pack(mav)  # every reply is a well-formed message


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(messages(), st.floats(0.0, 3.0)), max_size=60), st.sampled_from((0, 1, 2)), st.booleans())
@example([], 0, False)
def test_endpoint_never_raises_and_keeps_its_invariants(seq, item0, healthy):
    store = Ledger()
    ep = VehicleEndpoint(ParamStore(), store, item0=item0)
    ep.health = Health(healthy, healthy, True, True)
    now = 0.0
    for (msg, peer), dt in seq:
        now += dt
        out = ep.handle(msg, peer, now)
        check_outputs(out)
        out = ep.tick(now)
        check_outputs(out)
        for ev in out.events:
            assert not isinstance(ev, MissionReplaced)  # tick never replaces a mission
        assert len(ep.params._queue) <= 3 and len(ep.missions._legacy) <= 2
    for mission in store.replaced:
        assert not mission.errors(), "only valid missions are ever accepted"
    p = ep.params.store.params
    for s in PARAMS:
        assert s.min <= p[s.name] <= s.max and math.isfinite(p[s.name])
    # an upload in flight always ends: ACK or timeout within 8 s of silence
    for k in range(1, 200):
        ep.tick(now + 0.05 * k)
    assert not ep.missions.upload_in_progress


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 2.0), min_size=1, max_size=30), st.integers(1, 20))
def test_an_upload_is_acked_or_timed_out_whatever_the_timing(gaps, count):
    """A GCS that answers requests after arbitrary delays, or stops: the uploader always gets an ACK."""
    store = Ledger()
    ep = VehicleEndpoint(ParamStore(), store)
    g = Gcs()
    now = 0.0
    acks = []
    out = ep.handle(g.count(count), g.peer, now)
    for gap in gaps:
        reqs = [o.msg for o in out.sends if o.msg.get_type() == "MISSION_REQUEST_INT"]
        acks += [o.msg.type for o in out.sends if o.msg.get_type() == "MISSION_ACK"]
        now += gap
        out = ep.tick(now)
        if reqs:
            out += ep.handle(g.item_int(reqs[-1].seq, 59.88 + 1e-4 * reqs[-1].seq, 10.65), g.peer, now)
    acks += [o.msg.type for o in out.sends if o.msg.get_type() == "MISSION_ACK"]
    t = now
    while ep.missions.upload_in_progress and t < now + 20:
        t += 0.1
        acks += [o.msg.type for o in ep.tick(t).sends if o.msg.get_type() == "MISSION_ACK"]
    assert acks and acks[-1] in (MAV.MAV_MISSION_ACCEPTED, MAV.MAV_MISSION_OPERATION_CANCELLED)
    if acks[-1] == MAV.MAV_MISSION_ACCEPTED:
        assert len(store.mission) == count
    else:
        assert store.mission is OLD  # a cancelled upload left the old mission alone
