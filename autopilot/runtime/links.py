"""GCS links: pymavlink connection strings over asyncio sockets, MAVLink 2 framing and signing.

Connection strings as pymavlink/MAVProxy write them:

    udpout:HOST:PORT   send to a GCS listening there (QGroundControl's default 14550)
    udpin:HOST:PORT    listen; answer whoever sent last (and everyone who has sent)
    tcpin:HOST:PORT    listen for TCP clients (MAVProxy --master=tcp:..., Mission Planner)
    tcp:HOST:PORT      connect to a TCP server, reconnecting every 2 s
    serial:DEVICE:BAUD a serial port (pyserial): a Pixhawk's USB, a telemetry radio; pymavlink's
    DEVICE,BAUD        own form (/dev/ttyACM0,115200) too. Reopened every 2 s while it is gone

A ``,ro`` suffix makes a link read-only: telemetry flows, every write (commands, mission and
parameter writes, mode changes, manual control) is dropped and counted. Each TCP client is
a link of its own (its own parser and sequence numbers). Framing and signing use pymavlink
(:mod:`autopilot.runtime.signing`); nothing here knows the protocol rules -- decoded messages
go to ``on_message(msg, peer)``.
"""

from __future__ import annotations

import asyncio
import itertools
import logging
import math
import socket
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass

from autopilot.config import ConfigError
from autopilot.protocol.common import Peer
from autopilot.runtime.signing import make_mavlink

LOG = logging.getLogger(__name__)

WRITE_MESSAGES = frozenset(
    {
        "COMMAND_LONG",
        "COMMAND_INT",
        "SET_MODE",
        "MANUAL_CONTROL",
        "RC_CHANNELS_OVERRIDE",
        "PARAM_SET",
        "MISSION_COUNT",
        "MISSION_ITEM",
        "MISSION_ITEM_INT",
        "MISSION_CLEAR_ALL",
        "MISSION_SET_CURRENT",
        "MISSION_WRITE_PARTIAL_LIST",
        "SET_HOME_POSITION",
        "SET_POSITION_TARGET_GLOBAL_INT",
        "SET_POSITION_TARGET_LOCAL_NED",
        "SETUP_SIGNING",
        "FILE_TRANSFER_PROTOCOL",
        "LOG_ERASE",
    }
)
LOG_DATA_ID = 120  # MAVLINK_MSG_ID_LOG_DATA


@dataclass(frozen=True)
class LinkSpec:
    kind: str  # udpout, udpin, tcpin, tcp
    host: str
    port: int
    readonly: bool = False
    url: str = ""

    @classmethod
    def parse(cls, url: str) -> LinkSpec:
        text, _, opts = url.strip().partition(",")
        if text.startswith("/") or text.startswith("serial:"):
            return cls._serial(url, text, opts)
        readonly = opts.strip().lower() in ("ro", "readonly", "read-only")
        if opts and not readonly:
            raise ConfigError(f"link {url!r}: unknown option {opts!r} (only ,ro)")
        kind, sep, rest = text.partition(":")
        host, sep2, port = rest.rpartition(":")
        if kind not in ("udpout", "udpin", "tcpin", "tcp") or not sep or not sep2:
            raise ConfigError(
                f"link {url!r}: expected udpout:HOST:PORT, udpin:HOST:PORT, tcpin:HOST:PORT, tcp:HOST:PORT "
                "or serial:DEVICE:BAUD"
            )
        try:
            p = int(port)
        except ValueError:
            raise ConfigError(f"link {url!r}: port {port!r} is not a number") from None
        if not 0 < p < 65536:
            raise ConfigError(f"link {url!r}: port {p} out of range")
        return cls(kind, host or "127.0.0.1", p, readonly, url)

    @classmethod
    def _serial(cls, url: str, text: str, opts: str) -> LinkSpec:
        """serial:DEVICE[:BAUD][,ro] or pymavlink's DEVICE[,BAUD][,ro] (host: the device, port: the baud)."""
        parts = [o.strip() for o in opts.split(",")] if opts else []
        if text.startswith("serial:"):
            device, _, baud = text[len("serial:") :].rpartition(":")
            if not device or not baud.isdigit():  # serial:/dev/ttyUSB0 (no baud)
                device, baud = text[len("serial:") :], "57600"
        else:
            device = text
            baud = parts.pop(0) if parts and parts[0].isdigit() else "57600"
        readonly = bool(parts) and parts[0].lower() in ("ro", "readonly", "read-only")
        if len(parts) > int(readonly) or not device:
            raise ConfigError(f"link {url!r}: expected serial:DEVICE:BAUD or DEVICE,BAUD (and ,ro)")
        b = int(baud)
        if not 50 <= b <= 12_000_000:
            raise ConfigError(f"link {url!r}: baud rate {b} out of range")
        return cls("serial", device, b, readonly, url)


class Link:
    """One MAVLink peer (or, for udpin, the set of addresses that have talked to us)."""

    def __init__(
        self,
        link_id: int,
        spec: LinkSpec,
        sysid: int,
        compid: int,
        key: bytes | None,
        on_message: Callable,
        write: Callable[[bytes], None],
        tap: Callable[[bytes], None] | None = None,
    ):
        self.id = link_id
        self.spec = spec
        self.mav = make_mavlink(sysid, compid, key, link_id)
        self._on_message = on_message
        self._write = write
        self._tap = tap
        self.counters = {"rx": 0, "tx": 0, "bad": 0, "rejected_readonly": 0, "rejected_signature": 0}
        self._datagrams = spec.kind in ("udpin", "udpout")
        self._idle_length = self.mav.expected_length  # what the parser waits for between frames

    def feed(self, data: bytes) -> None:
        """Parse one read: a TCP segment (frames may span reads) or a UDP datagram (whole frames)."""
        mav = self.mav
        try:
            msgs = mav.parse_buffer(data) or []
        except Exception as exc:  # pymavlink raises on some malformed input even when robust
            self.counters["bad"] += 1
            LOG.debug("link %d: undecodable input (%s)", self.id, exc)
            return
        finally:
            if self._datagrams:
                # a datagram carries whole frames (every MAVLink sender fills them so): what is left
                # is a broken one. Kept, it would swallow the next datagrams -- a header of junk
                # claiming 253 bytes eats ~12 GCS frames, and pymavlink rescans what it ate byte by
                # byte, so a run of 0xFD bytes left a UDP link deaf for minutes (the fuzz test).
                if mav.buf:
                    mav.buf = bytearray()
                mav.buf_index = 0
                mav.expected_length = self._idle_length
                mav.have_prefix_error = False
            elif mav.buf_index:
                # pymavlink frees its buffer only when a read ends exactly on a frame boundary; a TCP
                # stream read under backlog rarely does, so drop the consumed bytes here: what is
                # left is at most one partial frame.
                del mav.buf[: mav.buf_index]
                mav.buf_index = 0
        for msg in msgs:
            kind = msg.get_type()
            if kind == "BAD_DATA":
                reason = getattr(msg, "reason", "")
                if "signature" in str(reason).lower():
                    self.counters["rejected_signature"] += 1
                    LOG.warning("link %d: dropped a frame with a missing or bad signature", self.id)
                else:
                    self.counters["bad"] += 1
                continue
            self.counters["rx"] += 1
            if self._tap is not None:
                self._tap(bytes(msg.get_msgbuf()))
            if self.spec.readonly and kind in WRITE_MESSAGES:
                self.counters["rejected_readonly"] += 1
                LOG.warning("link %d (read-only): dropped %s", self.id, kind)
                continue
            self._on_message(msg, Peer(self.id, msg.get_srcSystem(), msg.get_srcComponent()))

    def send(self, msg, tap: bool = True) -> None:
        """Send ``msg``; ``tap``: also hand the frame to the tap (a .tlog records a broadcast once)."""
        try:
            data = msg.pack(self.mav)
        except Exception:
            LOG.exception("link %d: could not encode %s", self.id, msg.get_type())
            return
        self.counters["tx"] += 1
        data = bytes(data)
        if tap and self._tap is not None and msg.get_msgId() != LOG_DATA_ID:  # a log's download is not
            # written into the tlog: the tlog being downloaded would record itself
            self._tap(data)
        self._write(data)


class _Udp(asyncio.DatagramProtocol):
    def __init__(self, owner: LinkManager, spec: LinkSpec):
        self.owner, self.spec = owner, spec
        self.transport = None
        self.link: Link | None = None
        self.remotes: list = []  # udpin: everyone who has sent to us

    def connection_made(self, transport):
        self.transport = transport
        self.link = self.owner._new_link(self.spec, self._write)

    def _write(self, data: bytes) -> None:
        if self.transport is None:
            return
        try:
            if self.spec.kind == "udpout":
                self.transport.sendto(data)
            else:
                for addr in self.remotes:
                    self.transport.sendto(data, addr)
        except OSError as exc:
            LOG.debug("udp %s: send failed (%s)", self.spec.url, exc)

    def datagram_received(self, data, addr):
        if self.spec.kind == "udpin" and addr not in self.remotes:
            self.remotes = (self.remotes + [addr])[-8:]
        self.owner._received(self.link, data)

    def error_received(self, exc):
        LOG.debug("udp %s: %s", self.spec.url, exc)  # e.g. nobody listening yet on udpout


class _Tcp(asyncio.BufferedProtocol):
    """A TCP peer, read at most ``READ_BYTES`` at a time so a backlog is parsed in slices the
    control loop's timer can run between (a 256 KiB read is ~6 000 frames in one callback)."""

    READ_BYTES = 1024

    def __init__(self, owner: LinkManager, spec: LinkSpec):
        self.owner, self.spec = owner, spec
        self.transport = None
        self.link: Link | None = None
        self._buf = bytearray(self.READ_BYTES)

    def connection_made(self, transport):
        self.transport = transport
        sock = transport.get_extra_info("socket")
        if sock is not None:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.link = self.owner._new_link(self.spec, self._write)
        self.owner._tcp.add(self)
        LOG.info("link %d: TCP peer %s connected", self.link.id, transport.get_extra_info("peername"))

    def _write(self, data: bytes) -> None:
        if self.transport is not None and not self.transport.is_closing():
            if self.transport.get_write_buffer_size() > 1 << 20:
                return  # a peer that does not read: drop rather than grow without bound
            self.transport.write(data)

    def get_buffer(self, sizehint: int) -> memoryview:
        return memoryview(self._buf)

    def buffer_updated(self, nbytes: int) -> None:
        self.owner._received(self.link, bytes(self._buf[:nbytes]))

    def connection_lost(self, exc):
        if self.link is not None:
            self.owner._drop_link(self.link)
        self.owner._tcp.discard(self)
        self.transport = None


class _Serial:
    """A serial port (pyserial, non-blocking), read from the event loop when the port has bytes
    (``add_reader`` on its descriptor: no thread); reopened every ``REOPEN_S`` while it is gone (a
    USB adapter unplugged). One peer: one Link for as long as the port is open."""

    READ_BYTES = 1024
    REOPEN_S = 2.0

    def __init__(self, owner: LinkManager, spec: LinkSpec):
        self.owner, self.spec = owner, spec
        self.port = None
        self.link: Link | None = None
        self._paused = False
        self._task: asyncio.Task | None = None
        self.counters = {"opened": 0, "write_errors": 0}

    def open(self) -> None:
        """Open the port now (raises OSError when it cannot be: the first open is a configuration check)."""
        import serial  # pyserial

        try:
            self.port = serial.Serial(self.spec.host, self.spec.port, timeout=0, write_timeout=0)
        except (serial.SerialException, ValueError) as exc:
            raise OSError(str(exc)) from None
        self.link = self.owner._new_link(self.spec, self._write)
        self.counters["opened"] += 1
        if not self._paused:
            asyncio.get_running_loop().add_reader(self.port.fileno(), self._readable)
        LOG.info("link %d: serial %s at %d baud", self.link.id, self.spec.host, self.spec.port)

    def _readable(self) -> None:
        try:
            data = self.port.read(self.READ_BYTES)
        except Exception as exc:  # noqa: BLE001 - pyserial raises SerialException, OSError, TypeError when unplugged
            self._lost(exc)
            return
        if data:
            self.owner._received(self.link, data)

    def _write(self, data: bytes) -> None:
        if self.port is None:
            return
        try:
            self.port.write(data)
        except Exception:  # noqa: BLE001 - a full or vanished port: drop the frame, as a full UDP buffer would
            self.counters["write_errors"] += 1

    def _lost(self, exc) -> None:
        LOG.warning("link %s: serial port lost (%s), reopening every %g s", self.spec.url, exc, self.REOPEN_S)
        self.close()
        self._task = asyncio.get_running_loop().create_task(self._reopen())

    async def _reopen(self) -> None:
        while self.port is None:
            await asyncio.sleep(self.REOPEN_S)
            try:
                self.open()
            except OSError:
                pass

    def pause_reading(self) -> None:
        self._paused = True
        if self.port is not None:
            asyncio.get_running_loop().remove_reader(self.port.fileno())

    def resume_reading(self) -> None:
        self._paused = False
        if self.port is not None:
            asyncio.get_running_loop().add_reader(self.port.fileno(), self._readable)

    def is_closing(self) -> bool:
        return self.port is None

    def close(self) -> None:
        if self._task is not None and self._task is not asyncio.current_task():
            self._task.cancel()
        port, self.port = self.port, None
        if port is not None:
            try:
                asyncio.get_running_loop().remove_reader(port.fileno())
            except (RuntimeError, ValueError, OSError):
                pass
            port.close()
        if self.link is not None:
            self.owner._drop_link(self.link)
            self.link = None


class LinkManager:
    """All GCS links; ``on_message(msg, peer)`` for what arrives, ``send(msg, link)`` to answer."""

    def __init__(
        self,
        urls: list[str],
        sysid: int,
        compid: int,
        on_message: Callable,
        key: bytes | None = None,
        tap: Callable[[bytes], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.specs = [LinkSpec.parse(u) for u in urls]
        self.tap = tap  # every frame in and out, e.g. to a .tlog
        self.sysid, self.compid, self.key = sysid, compid, key
        self.on_message = on_message
        self.links: dict[int, Link] = {}
        self._ids = itertools.count()
        self._servers: list = []
        self._transports: list = []
        self._tasks: list = []
        self._tcp: set = set()
        self._serials: list[_Serial] = []
        self._paused = False
        self._held: list[tuple[Link, bytes]] = []  # reads that ran while paused, parsed on resume
        self.clock = clock
        self.hold_from = math.inf  # clock time from which reads pause the links (the next tick's quiet window)
        self.read_since = False  # anything read since the owner last cleared this (is a GCS busy?)

    def _new_link(self, spec: LinkSpec, write) -> Link:
        link = Link(next(self._ids), spec, self.sysid, self.compid, self.key, self.on_message, write, self.tap)
        self.links[link.id] = link
        return link

    def _drop_link(self, link: Link) -> None:
        self.links.pop(link.id, None)

    def _received(self, link: Link, data: bytes) -> None:
        self.read_since = True
        if not self._paused and self.clock() >= self.hold_from:
            # The quiet window has begun but the loop has not said so yet (it wakes after the
            # callbacks ahead of it): pause now rather than parse into the tick.
            self.pause_reading(True)
        if self._paused:
            self._held.append((link, data))
        else:
            link.feed(data)

    def _feed_held(self) -> None:
        if self._paused:
            return  # paused again before this ran: the next resume feeds them
        held, self._held = self._held, []
        for link, data in held:
            if link.id in self.links:  # not for a TCP peer gone meanwhile
                link.feed(data)

    async def start(self) -> None:
        loop = asyncio.get_running_loop()
        for spec in self.specs:
            try:
                if spec.kind == "udpout":
                    tr, _ = await loop.create_datagram_endpoint(
                        lambda s=spec: _Udp(self, s), remote_addr=(spec.host, spec.port)
                    )
                    self._transports.append(tr)
                elif spec.kind == "udpin":
                    tr, _ = await loop.create_datagram_endpoint(
                        lambda s=spec: _Udp(self, s), local_addr=(spec.host, spec.port)
                    )
                    self._transports.append(tr)
                elif spec.kind == "serial":
                    ser = _Serial(self, spec)
                    ser.open()
                    self._serials.append(ser)
                elif spec.kind == "tcpin":
                    srv = await loop.create_server(
                        lambda s=spec: _Tcp(self, s), spec.host, spec.port, reuse_address=True
                    )
                    self._servers.append(srv)
                else:
                    self._tasks.append(asyncio.create_task(self._tcp_client(spec)))
            except OSError as exc:
                raise ConfigError(f"link {spec.url}: cannot open ({exc.strerror or exc})") from None
            LOG.info("MAVLink link %s%s", spec.url, " (read-only)" if spec.readonly else "")

    async def _tcp_client(self, spec: LinkSpec) -> None:
        loop = asyncio.get_running_loop()
        while True:
            try:
                tr, proto = await loop.create_connection(lambda: _Tcp(self, spec), spec.host, spec.port)
                while not tr.is_closing():
                    await asyncio.sleep(0.5)
            except OSError:
                pass
            await asyncio.sleep(2.0)

    def send(self, msg, link: int | None = None) -> None:
        if link is None:  # to every link; recorded once
            for i, lk in enumerate(list(self.links.values())):
                lk.send(msg, tap=i == 0)
        elif (lk := self.links.get(link)) is not None:
            lk.send(msg)

    def pause_reading(self, paused: bool) -> None:
        """Stop (True) or restart (False) reading every link; what arrives meanwhile waits in the
        kernel's socket buffers. A read the event loop had already queued when the pause came is
        held unparsed and parsed just after the resume, in order: parsing is the costly part.
        Reads from ``hold_from`` on pause the links by themselves; set it before each resume."""
        if paused == self._paused:
            return
        self._paused = paused
        if not paused and self._held:
            asyncio.get_running_loop().call_soon(self._feed_held)
        transports = [p.transport for p in self._tcp if p.transport is not None] + self._transports + self._serials
        for tr in transports:
            if tr.is_closing():
                continue
            try:
                tr.pause_reading() if paused else tr.resume_reading()
            except (AttributeError, NotImplementedError, RuntimeError):
                pass  # a transport that cannot pause just keeps reading

    def bound_ports(self) -> list[int]:
        """Local ports of the listening sockets (for tests that ask for port 0)."""
        ports = []
        for srv in self._servers:
            ports += [s.getsockname()[1] for s in srv.sockets]
        for tr in self._transports:
            ports.append(tr.get_extra_info("sockname")[1])
        return ports

    async def close(self) -> None:
        for t in self._tasks:
            t.cancel()
        for srv in self._servers:
            srv.close()
        for tr in self._transports:
            tr.close()
        for ser in self._serials:
            ser.close()
        for proto in list(self._tcp):
            if proto.transport is not None:
                proto.transport.close()
        for srv in self._servers:
            await srv.wait_closed()
        self.links.clear()


SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)  # Linux
_TIMESPEC = struct.Struct("@ll")  # struct timespec, native (as python-can's udp_multicast reads it)


class PolledUdpIn:
    """A ``udpin`` MAVLink link read by its owner's control tick instead of the event loop.

    For a sender whose messages are only used at the tick (the nav sample): each datagram would
    otherwise wake the process once (on the development VM a wake-up costs ~0.28 ms of CPU).
    Every datagram keeps its arrival time from the kernel (SO_TIMESTAMPNS, CLOCK_REALTIME,
    mapped to time.monotonic at the poll and kept within the last ``max_age_s``), so the nav
    sample's age is what it was at arrival, not at the tick. At most ``max_datagrams`` a poll;
    the rest waits in the socket for the next one. (Linux enables receive timestamps a moment
    after the first socket asks; a datagram read before that is stamped at the read, i.e. the tick.)
    """

    def __init__(self, spec: LinkSpec, sysid: int, compid: int, max_datagrams: int = 64, max_age_s: float = 0.5):
        if spec.kind != "udpin":
            raise ValueError(f"PolledUdpIn reads udpin links, not {spec.kind}")
        self.spec = spec
        self.max_datagrams, self.max_age_s = max_datagrams, max_age_s
        self._got: list = []
        self.link = Link(0, spec, sysid, compid, None, lambda msg, peer: self._got.append((msg, peer)), self._write)
        self._sock: socket.socket | None = None
        self._peer_addr = None
        self.counters = {"datagrams": 0, "errors": 0}

    def start(self) -> None:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
            s.bind((self.spec.host, self.spec.port))
        except OSError as exc:
            s.close()
            raise ConfigError(f"link {self.spec.url}: cannot open ({exc.strerror or exc})") from None
        s.setblocking(False)
        self._sock = s
        LOG.info("MAVLink link %s (read each tick)", self.spec.url)

    def _write(self, data: bytes) -> None:
        if self._sock is not None and self._peer_addr is not None:
            try:
                self._sock.sendto(data, self._peer_addr)
            except OSError:
                pass

    def send(self, msg) -> None:
        """Send ``msg`` to the last sender (LinkManager.send's form, for the one link)."""
        self.link.send(msg)

    def poll(self, now: float) -> list[tuple[object, Peer, float]]:
        """(message, peer, arrival time on time.monotonic's clock) for what came since the last poll."""
        out: list = []
        if self._sock is None:
            return out
        offset = None  # CLOCK_REALTIME - time.monotonic, read once a poll, only when a datagram came
        for _ in range(self.max_datagrams):
            try:
                data, anc, _flags, addr = self._sock.recvmsg(65535, 64)
            except BlockingIOError:
                break
            except OSError:
                self.counters["errors"] += 1
                break
            self.counters["datagrams"] += 1
            self._peer_addr = addr
            arrival = now
            for level, kind, raw in anc:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(raw) >= _TIMESPEC.size:
                    sec, nsec = _TIMESPEC.unpack(raw[: _TIMESPEC.size])
                    if offset is None:
                        offset = time.time() - time.monotonic()
                    arrival = min(now, max(now - self.max_age_s, sec + nsec * 1e-9 - offset))
            self._got.clear()
            self.link.feed(data)
            out += [(msg, peer, arrival) for msg, peer in self._got]
        return out

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None
