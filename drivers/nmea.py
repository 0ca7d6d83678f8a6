"""NMEA 0183 position and heading (GGA, RMC, HDT, THS) with pynmea2: a pure parser and the links.

:class:`NmeaParser` takes bytes in any pieces and returns, for every sentence whose checksum
holds,
- :class:`GpsFix` from GGA (fix quality, satellites, HDOP) and RMC (status A/V): latitude and
  longitude in degrees, the UTC time of the fix (seconds of the day) and whether it is a fix;
- :class:`Heading` from HDT (true heading) and THS (true heading with a mode: A autonomous,
  E estimated, M manual, S simulator, V not valid; only A counts as valid).
A sentence that is not NMEA, fails its checksum, is of another type or has an empty or garbled
field is counted in ``counters["bad"]`` (other types in ``counters["ignored"]``) with the reason in
``last_error``, never raised. pynmea2 has no THS; it is declared here as its sentence classes are.

Links (:func:`open_nmea`): ``udp:HOST:PORT`` (listen), ``tcp:HOST:PORT`` (connect, reconnecting)
and ``serial:DEVICE[:BAUD]`` (pyserial; ``loop://`` works for tests), each handing what it
parses to a callback with the arrival time.
"""

from __future__ import annotations

import asyncio
import logging
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import pynmea2

from drivers.background import os_reason, stop_task
from drivers.lines import LineParser

LOG = logging.getLogger(__name__)
MAX_SENTENCE = 120  # NMEA says 82; some talkers run longer, none this long


class THS(pynmea2.TalkerSentence):
    """True heading and status (NMEA 0183 v4; IEC 61162-1): heading (deg), mode indicator."""

    fields = (("Heading", "heading", float), ("Mode indicator", "mode"))


@dataclass(frozen=True)
class GpsFix:
    lat_deg: float
    lon_deg: float
    valid: bool  # GGA quality > 0, RMC status A
    utc_s: float | None  # seconds of the UTC day of the fix, None if absent
    satellites: int | None = None
    hdop: float | None = None
    sentence: str = ""


@dataclass(frozen=True)
class Heading:
    true_deg: float
    valid: bool
    sentence: str = ""


def _utc_seconds(t) -> float | None:
    if t is None:
        return None
    return t.hour * 3600.0 + t.minute * 60.0 + t.second + t.microsecond * 1e-6


def parse_sentence(text: str) -> GpsFix | Heading | None:
    """One sentence; None for a type that carries neither; ValueError (pynmea2's errors are
    ValueErrors) for a bad one."""
    msg = pynmea2.parse(text, check=True)
    kind = msg.sentence_type
    if kind in ("GGA", "RMC"):
        valid = (msg.gps_qual or 0) > 0 if kind == "GGA" else msg.status == "A"
        if not msg.lat or not msg.lon:
            if valid:
                raise ValueError(f"{kind}: a fix without a position")
            return GpsFix(math.nan, math.nan, False, _utc_seconds(msg.timestamp), sentence=kind)
        lat, lon = float(msg.latitude), float(msg.longitude)
        if not (abs(lat) <= 90.0 and abs(lon) <= 180.0):
            raise ValueError(f"{kind}: position {lat}, {lon} out of range")
        sats = int(msg.num_sats) if kind == "GGA" and msg.num_sats else None
        hdop = float(msg.horizontal_dil) if kind == "GGA" and msg.horizontal_dil else None
        return GpsFix(lat, lon, valid, _utc_seconds(msg.timestamp), sats, hdop, kind)
    if kind in ("HDT", "THS"):
        value = msg.heading
        if value is None or value == "":
            raise ValueError(f"{kind}: no heading")
        deg = float(value)
        if not (math.isfinite(deg) and 0.0 <= deg <= 360.0):
            raise ValueError(f"{kind}: heading {deg} out of range")
        return Heading(deg % 360.0, True if kind == "HDT" else msg.mode == "A", kind)
    return None


class NmeaParser(LineParser):
    max_line = MAX_SENTENCE
    too_long = "no line end within a sentence's length, dropped"

    def __init__(self):
        super().__init__({"sentences": 0, "fixes": 0, "headings": 0, "ignored": 0})

    def parse_line(self, line: bytes):
        start = line.rfind(b"$")
        if start < 0:
            self.bad("not an NMEA sentence (no '$')")
            return None
        self.counters["sentences"] += 1
        try:
            got = parse_sentence(line[start:].decode("ascii"))
        except (ValueError, TypeError, AttributeError, IndexError) as exc:  # pynmea2 errors, a garbled field
            self.bad(str(exc)[:160] or type(exc).__name__)
            return None
        if got is None:
            self.counters["ignored"] += 1
            return None
        self.counters["fixes" if isinstance(got, GpsFix) else "headings"] += 1
        return got


class _Udp(asyncio.DatagramProtocol):
    def __init__(self, link: NmeaLink):
        self.link = link

    def datagram_received(self, data: bytes, addr) -> None:
        self.link.deliver(data if data.endswith(b"\n") else data + b"\n")


SERIAL_RETRY_S = 5.0  # a serial port that cannot be opened is tried again this often


class NmeaLink:
    """One NMEA source; ``on_data(item, arrival_s)`` for each fix or heading."""

    def __init__(
        self,
        url: str,
        on_data: Callable[[Any, float], None],
        clock: Callable[[], float] | None = None,
        retry_s: float = 0.5,
    ):
        kind, _, rest = url.partition(":")
        if kind not in ("udp", "tcp", "serial") or not rest:
            raise ValueError(f"nmea link {url!r}: expected udp:HOST:PORT, tcp:HOST:PORT or serial:DEVICE[:BAUD]")
        self.kind, self.url, self.rest = kind, url, rest
        self.on_data = on_data
        self.clock = clock or (lambda: asyncio.get_running_loop().time())
        self.retry_s = retry_s
        self.parser = NmeaParser()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._closers: list[Callable[[], None]] = []
        self._task: asyncio.Task | None = None
        self._stop = threading.Event()
        self.serial_port = None  # the pyserial port of a serial link, once started
        self.last_error = ""  # why the link is not open ("" while it is)

    def deliver(self, data: bytes) -> None:
        now = self.clock()
        for item in self.parser.feed(data):
            self.on_data(item, now)

    async def start(self) -> None:
        self._loop = asyncio.get_running_loop()
        if self.kind == "udp":
            host, port = _host_port(self.rest, self.url)
            transport, _ = await self._loop.create_datagram_endpoint(lambda: _Udp(self), local_addr=(host, port))
            self._closers.append(transport.close)
        elif self.kind == "tcp":
            self._task = asyncio.create_task(self._tcp(*_host_port(self.rest, self.url)), name="nmea-tcp")
        elif not self._try_serial():
            self._task = asyncio.create_task(self._reopen_serial(), name="nmea-serial-open")

    def _try_serial(self) -> bool:
        """Open the serial port and start reading it; False (``last_error`` says why) when it cannot be."""
        import serial  # pyserial

        device, _, baud = (
            self.rest.rpartition(":")
            if self.rest.count(":") and self.rest.rsplit(":", 1)[1].isdigit()
            else (self.rest, "", "4800")
        )
        try:
            port = self.serial_port = serial.serial_for_url(device, baudrate=int(baud), timeout=0.2)
        except (serial.SerialException, OSError, ValueError) as exc:
            if not self.last_error:
                LOG.warning("nmea: cannot open %s (%s); again every %g s", self.url, exc, SERIAL_RETRY_S)
            self.last_error = f"cannot open {device} ({exc})"
            return False
        self.last_error = ""
        thread = threading.Thread(target=self._serial, args=(port,), name="nmea-serial", daemon=True)
        thread.start()
        self._closers.append(lambda: (self._stop.set(), thread.join(2.0), port.close()))
        return True

    async def _reopen_serial(self) -> None:
        """Again every few seconds while the port cannot be opened (unplugged, no permission)."""
        while True:
            await asyncio.sleep(SERIAL_RETRY_S)
            if self._try_serial():
                return

    def _serial(self, port) -> None:
        while not self._stop.is_set():
            try:
                data = port.read(256)
            except Exception as exc:  # noqa: BLE001 - a serial port gone away: report, stop reading
                LOG.warning("nmea: %s read failed (%s)", self.url, exc)
                return
            if data and self._loop is not None:
                self._loop.call_soon_threadsafe(self.deliver, data)

    async def _tcp(self, host: str, port: int) -> None:
        while True:
            try:
                reader, writer = await asyncio.open_connection(host, port)
            except OSError as exc:
                self.last_error = f"cannot connect to {host}:{port} ({os_reason(exc)})"
                await asyncio.sleep(self.retry_s)
                continue
            self.last_error = ""
            try:
                while data := await reader.read(1024):
                    self.deliver(data)
            except OSError:
                pass
            writer.close()
            await asyncio.sleep(self.retry_s)

    async def close(self) -> None:
        await stop_task(self._task)
        for close in self._closers:
            close()
        self._closers.clear()


def _host_port(rest: str, url: str) -> tuple[str, int]:
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"nmea link {url!r}: expected HOST:PORT")
    return host, int(port)
