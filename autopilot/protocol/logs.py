"""MAVLink log download (https://mavlink.io/en/services/log.html), vehicle side. Sans-I/O.

The logs are the vehicle's own files (tlogs, control logs: ``LogSource``, given by the runtime),
numbered 1..N oldest first. Behaviour as ArduPilot's AP_Logger_MAVLinkLogTransfer.cpp, which
QGroundControl's Log Download page and MAVProxy's ``log`` module are written against:

- LOG_REQUEST_LIST(start, end): one LOG_ENTRY per log in start..end clamped to 1..N (start 0:
  from 1), each with num_logs N and last_log_num the last listed; no logs: one LOG_ENTRY with
  id 0 and num_logs 0 (MAVProxy prints "No logs").
- LOG_REQUEST_DATA(id, ofs, count): LOG_DATA of 90 bytes from ofs until count bytes or the end
  of the log; a short (or empty, at or past the end) LOG_DATA ends it -- MAVProxy finishes on
  one and re-requests what it missed, so a request at the end is answered with count 0. An id
  outside 1..N ends any transfer, unanswered.
- LOG_REQUEST_END stops sending; LOG_ERASE erases every log but the ones being written.
- While armed, requests are ignored with one STATUSTEXT "Disarm for log download" (ArduPilot's
  rule: a download must not take time from control), and a transfer in progress pauses.
- One transfer at a time: a request from another link while one streams gets "Log download in
  progress".
- Paced: ``tick`` sends at most ``rate_bps`` (LOG_DATA payload bytes per second) a call's worth,
  so the control loop keeps its timing; the runtime ticks it with the GCS service.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from autopilot.protocol.common import MAV, Peer, Reply, Send, addressed_to_us, statustext

CHUNK = 90  # LOG_DATA's data field
DEFAULT_RATE_BPS = 300_000.0
BANK_S = 0.1  # credit banked at most: a call never sends more than this long's worth


@dataclass(frozen=True)
class LogFile:
    size: int  # bytes
    time_utc: int  # s since 1970 (its last change), 0 if not known


class LogSource(Protocol):
    def logs(self) -> list[LogFile]: ...  # 1..N, oldest first
    def read(self, log_id: int, offset: int, n: int) -> bytes: ...
    def erase(self) -> int: ...  # how many were removed


@dataclass
class _Transfer:
    peer: Peer
    log_id: int
    offset: int
    remaining: int


class NoLogs:
    """A LogSource without logs (a vehicle that keeps none, or tests)."""

    def logs(self) -> list[LogFile]:
        return []

    def read(self, log_id: int, offset: int, n: int) -> bytes:
        return b""

    def erase(self) -> int:
        return 0


class LogProtocol:
    def __init__(self, source: LogSource, sysid: int = 1, compid: int = 1, rate_bps: float = DEFAULT_RATE_BPS):
        self.source = source
        self.sysid, self.compid = sysid, compid
        self.rate_bps = rate_bps
        self.armed = False  # set by the endpoint each tick
        self._sending: _Transfer | None = None
        self._warned_armed = False
        self._last_tick: float | None = None
        self._credit = 0.0  # bytes allowed and not yet sent
        self.counters = {"lists": 0, "downloads": 0, "bytes": 0, "refused_armed": 0}

    @property
    def sending(self) -> bool:
        return self._sending is not None

    def handle(self, msg, peer: Peer, now: float) -> Reply:
        kind = msg.get_type()
        if kind not in ("LOG_REQUEST_LIST", "LOG_REQUEST_DATA", "LOG_REQUEST_END", "LOG_ERASE") or not addressed_to_us(
            msg, self.sysid, self.compid
        ):
            return Reply()
        if self.armed:
            self.counters["refused_armed"] += 1
            if self._warned_armed:
                return Reply()
            self._warned_armed = True
            return Reply(statustext(MAV.MAV_SEVERITY_ERROR, "Disarm for log download", peer.link))
        self._warned_armed = False
        if kind == "LOG_REQUEST_END":
            self._sending = None
            return Reply()
        if kind == "LOG_ERASE":
            self._sending = None
            n = self.source.erase()
            return Reply(statustext(MAV.MAV_SEVERITY_INFO, f"Logs erased: {n}", peer.link))
        if self._sending is not None and self._sending.peer.link != peer.link:
            return Reply(statustext(MAV.MAV_SEVERITY_INFO, "Log download in progress", peer.link))
        if kind == "LOG_REQUEST_LIST":
            return self._list(msg, peer)
        return self._request_data(msg, peer, now)

    def _list(self, msg, peer: Peer) -> Reply:
        self.counters["lists"] += 1
        logs = self.source.logs()
        n = len(logs)
        if n == 0:
            return Reply([Send(MAV.MAVLink_log_entry_message(0, 0, 0, 0, 0), peer.link)])
        first, last = max(1, int(msg.start)), min(n, int(msg.end))
        return Reply(
            [
                Send(MAV.MAVLink_log_entry_message(i, n, last, logs[i - 1].time_utc, logs[i - 1].size), peer.link)
                for i in range(first, last + 1)
            ]
        )

    def _request_data(self, msg, peer: Peer, now: float) -> Reply:
        logs = self.source.logs()
        log_id = int(msg.id)
        if not 1 <= log_id <= len(logs):
            self._sending = None
            return Reply()
        if self._sending is None or self._sending.log_id != log_id:
            self.counters["downloads"] += 1
        size, offset = logs[log_id - 1].size, int(msg.ofs)
        remaining = min(max(0, size - offset), int(msg.count))
        self._sending = _Transfer(peer, log_id, offset, remaining)
        return self._send(now, first=True)

    def tick(self, now: float) -> Reply:
        if self._sending is None or self.armed:
            self._last_tick = now
            return Reply()
        return self._send(now)

    def _send(self, now: float, first: bool = False) -> Reply:
        """LOG_DATA while the pacing allows: ``rate_bps`` of credit per second since the last
        tick, at most BANK_S's worth banked; a new request may always send one chunk."""
        t = self._sending
        if self._last_tick is not None:
            self._credit = min(self.rate_bps * BANK_S, self._credit + self.rate_bps * max(0.0, now - self._last_tick))
        self._last_tick = now
        if first:
            self._credit = max(self._credit, float(CHUNK))
        out = []
        while t is not None and self._credit >= CHUNK:
            n = min(CHUNK, t.remaining)
            data = self.source.read(t.log_id, t.offset, n) if n else b""
            out.append(
                Send(MAV.MAVLink_log_data_message(t.log_id, t.offset, len(data), data.ljust(CHUNK, b"\0")), t.peer.link)
            )
            self._credit -= CHUNK
            self.counters["bytes"] += len(data)
            t.offset += len(data)
            t.remaining -= len(data)
            if len(data) < CHUNK or t.remaining == 0:
                self._sending = t = None
        return Reply(out)
