"""Which system a stream on a shared MAVLink link is read from. Pure.

A nav link carries what every process sending to its port sends: the AHRS, a DVL bridge, and
anything else pointed there by mistake (another vehicle's GCS stream: its ATTITUDE is as well
formed as the AHRS's). Each stream (ATTITUDE, ODOMETRY, SCALED_PRESSURE2) is therefore read from
one sender: the configured system id (any of its components), else the first system and
component heard, for as long as the process runs. Another sender's messages are refused,
counted, and named in :attr:`StreamSender.last_refusal`; the stream going silent is then the
reader's staleness to report, never a switch to whoever else is talking.
"""

from __future__ import annotations


class StreamSender:
    def __init__(self, what: str, sysid: int = 0):
        self.what = what  # what the stream is from, for the refusal text ("the AHRS")
        self.sysid = sysid  # 0: the first system heard
        self.source: tuple[int, int] | None = None  # (sysid, compid) the stream is read from
        self.refused = 0
        self.last_refusal = ""

    def admits(self, msg) -> bool:
        """True if ``msg`` is from the stream's sender (the first message picks it)."""
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if self.sysid:
            ok = sender[0] == self.sysid
        else:
            self.source = self.source or sender
            ok = sender == self.source
        if ok:
            self.source = sender
            return True
        self.refused += 1
        chosen = f"system {self.sysid} (configured)" if self.sysid else "{}/{} (the first heard)".format(*self.source)
        self.last_refusal = f"{msg.get_type()} from {sender[0]}/{sender[1]} ignored: {self.what} is {chosen}"
        return False
