"""The MAVLink log protocol against ArduPilot's behaviour (AP_Logger_MAVLinkLogTransfer.cpp)."""

import pytest
from gcs_double import Gcs, of_type, texts

from autopilot.protocol.common import MAV
from autopilot.protocol.logs import CHUNK, LogFile, LogProtocol


class Source:
    def __init__(self, *blobs):
        self.blobs = list(blobs)
        self.erased = 0

    def logs(self):
        return [LogFile(len(b), 1_700_000_000 + i) for i, b in enumerate(self.blobs)]

    def read(self, log_id, offset, n):
        return self.blobs[log_id - 1][offset : offset + n]

    def erase(self):
        n, self.blobs = len(self.blobs), []
        return n


def req_list(g, start=0, end=0xFFFF):
    return MAV.MAVLink_log_request_list_message(g.ts, g.tc, start, end)


def req_data(g, log_id, ofs=0, count=0xFFFFFFFF):
    return MAV.MAVLink_log_request_data_message(g.ts, g.tc, log_id, ofs, count)


def download(p, g, log_id, ofs=0, count=0xFFFFFFFF, t0=0.0, ticks=2000):
    """Every LOG_DATA of one request, ticking at 20 Hz as the GCS service does."""
    out = of_type(p.handle(req_data(g, log_id, ofs, count), g.peer, t0), "LOG_DATA")
    t = t0
    for _ in range(ticks):
        if not p.sending:
            break
        t += 0.05
        out += of_type(p.tick(t), "LOG_DATA")
    return out, t


def test_list_numbers_the_logs_1_to_n_as_ardupilot_and_clamps_the_range():
    p, g = LogProtocol(Source(b"a" * 10, b"b" * 20, b"c" * 30)), Gcs()
    entries = of_type(p.handle(req_list(g), g.peer, 0.0), "LOG_ENTRY")
    assert [(e.id, e.num_logs, e.last_log_num, e.size) for e in entries] == [
        (1, 3, 3, 10),
        (2, 3, 3, 20),
        (3, 3, 3, 30),
    ]
    assert entries[0].time_utc == 1_700_000_000
    assert [e.id for e in of_type(p.handle(req_list(g, 2, 2), g.peer, 0.0), "LOG_ENTRY")] == [2]


def test_no_logs_is_one_entry_with_id_0_and_num_logs_0():
    p, g = LogProtocol(Source()), Gcs()
    (e,) = of_type(p.handle(req_list(g), g.peer, 0.0), "LOG_ENTRY")
    assert (e.id, e.num_logs, e.last_log_num, e.size) == (0, 0, 0, 0)


@pytest.mark.parametrize("size", [0, 1, 89, 90, 91, 1000, 9000])
def test_data_comes_in_90_byte_chunks_byte_for_byte_and_ends_short(size):
    blob = bytes((i * 7) & 0xFF for i in range(size))
    p, g = LogProtocol(Source(blob)), Gcs()
    got, _ = download(p, g, 1)
    assert b"".join(bytes(m.data[: m.count]) for m in got) == blob
    assert [m.ofs for m in got] == list(range(0, len(got) * CHUNK, CHUNK))
    assert all(m.count == CHUNK for m in got[:-1]) and all(len(m.data) == CHUNK for m in got)
    if size % CHUNK == 0:  # ArduPilot ends on the last full chunk; MAVProxy asks from the end and gets 0
        assert not p.sending
        (end,) = of_type(p.handle(req_data(g, 1, size), g.peer, 9.0), "LOG_DATA")
        assert end.count == 0 and end.ofs == size
    else:
        assert got[-1].count == size % CHUNK


def test_a_gap_request_sends_exactly_that_range():
    blob = bytes(range(256)) * 10
    p, g = LogProtocol(Source(blob)), Gcs()
    got, _ = download(p, g, 1, ofs=180, count=270)
    assert [(m.ofs, m.count) for m in got] == [(180, 90), (270, 90), (360, 90)]
    assert bytes(got[1].data) == blob[270:360]


def test_pacing_sends_the_rate_per_second_not_all_at_once():
    blob = bytes(300_000)
    p, g = LogProtocol(Source(blob), rate_bps=90_000.0), Gcs()
    got, t = download(p, g, 1)
    assert b"".join(bytes(m.data[: m.count]) for m in got) == blob
    assert t == pytest.approx(300_000 / 90_000.0, abs=0.15)  # 3.3 s at 90 kB/s in 50 ms ticks
    first = of_type(LogProtocol(Source(blob), rate_bps=90_000.0).handle(req_data(g, 1), g.peer, 0.0), "LOG_DATA")
    assert len(first) == 1  # a request is answered at once, then paced


def test_armed_requests_are_refused_once_with_a_statustext_and_a_transfer_pauses():
    p, g = LogProtocol(Source(bytes(9000))), Gcs()
    p.handle(req_data(g, 1), g.peer, 0.0)
    p.armed = True
    assert not of_type(p.tick(0.05), "LOG_DATA") and p.sending  # paused, not lost
    out = p.handle(req_list(g), g.peer, 0.1)
    assert texts(out) == ["Disarm for log download"] and not of_type(out, "LOG_ENTRY")
    assert not texts(p.handle(req_list(g), g.peer, 0.2))  # said once
    p.armed = False
    assert of_type(p.tick(0.3), "LOG_DATA")


def test_end_erase_bad_id_and_a_second_link():
    src = Source(bytes(9000), bytes(100))
    p, g, other = LogProtocol(src), Gcs(), Gcs(link=2)
    p.handle(req_data(g, 1), g.peer, 0.0)
    assert texts(p.handle(req_list(other), other.peer, 0.01)) == ["Log download in progress"]
    p.handle(MAV.MAVLink_log_request_end_message(g.ts, g.tc), g.peer, 0.02)
    assert not p.sending and not of_type(p.tick(0.1), "LOG_DATA")
    assert p.handle(req_data(g, 3), g.peer, 0.2).sends == [] and not p.sending  # no log 3: ended, unanswered
    out = p.handle(MAV.MAVLink_log_erase_message(g.ts, g.tc), g.peer, 0.3)
    assert src.blobs == [] and "Logs erased: 2" in texts(out)[0]
