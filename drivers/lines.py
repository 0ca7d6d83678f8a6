"""Line-framed sensor streams: bytes in any pieces -> one item per line. Pure.

:class:`LineParser` keeps the partial line between pieces, drops a "line" that grows past
``max_line`` bytes without an end (a stream that is not this protocol must not be buffered for
ever), skips blank lines, and hands each complete line (stripped of CR/LF and spaces) to
``parse_line``, which returns the item or None. A line it refuses is counted in
``counters["bad"]`` with its reason in ``last_error`` via :meth:`bad`; nothing is raised.
"""

from __future__ import annotations


class LineParser:
    max_line = 65536
    too_long = "a line longer than the protocol allows, dropped"

    def __init__(self, counters: dict[str, int]):
        self._buf = bytearray()
        self.counters = {**counters, "bad": 0}
        self.last_error = ""

    def parse_line(self, line: bytes):
        """The item in one complete, non-empty line, or None (counted by the subclass)."""
        raise NotImplementedError

    def feed(self, data: bytes) -> list:
        """The items completed by ``data`` (bytes as they arrived, any split)."""
        self._buf += data
        out = []
        while (end := self._buf.find(b"\n")) >= 0:
            line = bytes(self._buf[:end]).strip()
            del self._buf[: end + 1]
            if line and (item := self.parse_line(line)) is not None:
                out.append(item)
        if len(self._buf) > self.max_line:
            self.bad(self.too_long)
            self._buf.clear()
        return out

    def bad(self, why: str) -> None:
        self.counters["bad"] += 1
        self.last_error = why
