"""Link.feed on a byte stream cut anywhere (what TCP delivers): every frame decoded once, and
the parser's buffer bounded however long the stream runs."""

from pymavlink.dialects.v20 import common as mavlink

from autopilot.runtime.links import Link, LinkSpec


def _frames(n: int) -> bytes:
    sender = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    return b"".join(
        bytes(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, k).pack(sender)) for k in range(n)
    )


def test_stream_cut_mid_frame_decodes_every_frame_and_keeps_the_buffer_bounded():
    got = []
    link = Link(
        0, LinkSpec.parse("tcpin:127.0.0.1:5760"), 1, 1, None, lambda m, p: got.append(m.param7), write=lambda b: None
    )
    stream = _frames(20000)  # 980 kB
    peak = 0
    cuts = [7, 4096, 97, 1, 300, 45]  # reads that end mid-frame, as TCP under backlog delivers them
    i = k = 0
    while i < len(stream):
        link.feed(stream[i : i + cuts[k % len(cuts)]])
        i += cuts[k % len(cuts)]
        k += 1
        peak = max(peak, len(link.mav.buf))
    assert got == [float(k) for k in range(20000)]
    assert link.counters["bad"] == 0
    assert peak <= 4096 + 280, f"parser buffer reached {peak} bytes (one read and one partial frame at most)"


def test_a_broken_frame_at_a_datagrams_end_does_not_swallow_the_next_datagrams():
    """UDP: a datagram holds whole frames, so what is left of one is junk. A run of 0xFD bytes
    (each a v2 start byte with a length of 253) kept in the parser ate every GCS frame after it:
    pymavlink waits for the 265-byte frame the header claims, and on its bad CRC restarts at the
    next 0xFD of the run. Each good frame in a later datagram is decoded at once, and a TCP
    stream still carries a frame cut across reads."""
    good = _frames(3)
    third = len(good) // 3  # one frame
    for url in ("udpin:127.0.0.1:14550", "udpout:127.0.0.1:14550"):
        got = []
        link = Link(0, LinkSpec.parse(url), 1, 1, None, lambda m, p: got.append(m.param7), write=lambda b: None)
        link.feed(b"\xfd" * 40 + good[3:third])  # the fuzz test's kind of junk: a mangled frame
        for k in range(3):
            link.feed(good[k * third : (k + 1) * third])
            assert got == [0.0, 1.0, 2.0][: k + 1], (url, k, got)
        assert link.mav.buf == bytearray() and link.mav.buf_index == 0
    # a stream keeps the partial frame: the same frame cut in two reads is one message
    got = []
    link = Link(
        0, LinkSpec.parse("tcpin:127.0.0.1:5760"), 1, 1, None, lambda m, p: got.append(m.param7), write=lambda b: None
    )
    link.feed(good[:10])
    link.feed(good[10:])
    assert got == [0.0, 1.0, 2.0]
