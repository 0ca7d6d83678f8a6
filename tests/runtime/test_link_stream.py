"""Link.feed on a byte stream cut anywhere (what TCP delivers): every frame decoded once, and
the parser's buffer bounded however long the stream runs."""

from pymavlink.dialects.v20 import common as mavlink

from autopilot.runtime.links import Link, LinkSpec


def _frames(n: int) -> bytes:
    sender = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    return b"".join(bytes(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, k).pack(sender))
                    for k in range(n))


def test_stream_cut_mid_frame_decodes_every_frame_and_keeps_the_buffer_bounded():
    got = []
    link = Link(0, LinkSpec.parse("tcpin:127.0.0.1:5760"), 1, 1, None, lambda m, p: got.append(m.param7),
                write=lambda b: None)
    stream = _frames(20000)  # 980 kB
    peak = 0
    cuts = [7, 4096, 97, 1, 300, 45]  # reads that end mid-frame, as TCP under backlog delivers them
    i = k = 0
    while i < len(stream):
        link.feed(stream[i:i + cuts[k % len(cuts)]])
        i += cuts[k % len(cuts)]
        k += 1
        peak = max(peak, len(link.mav.buf))
    assert got == [float(k) for k in range(20000)]
    assert link.counters["bad"] == 0
    assert peak <= 4096 + 280, f"parser buffer reached {peak} bytes (one read and one partial frame at most)"
