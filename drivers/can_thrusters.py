"""The thrusters on CAN: python-can bus, DBC frames (drivers.can_codec), ESC status read each tick.

A :class:`ThrusterDriver` takes a command every control tick and answers, at any time, whether
the thrusters are healthy. :class:`CanThrusterDriver` is the real one; any python-can interface
works (``socketcan``/``can0`` on a vehicle, ``udp_multicast`` between SITL processes, ``virtual``
in tests). Every tick sends a frame to each ESC, zeros included while disarmed: ESCs expect a
continuous stream and stop by themselves when it ends. ESC status frames wait in the bus's
receive queue and are read, without blocking, when the control tick asks for the health: the
tick is the only reader, so the event loop is not woken for every frame (each wake-up of the
process costs more CPU than the frame's handling; the autopilot wakes once a tick instead of
five times). A frame is stamped with the tick's time, at most one period after its arrival.

Nothing raises into the control loop: a bus that cannot be opened is a ConfigError at start-up;
a send that fails, an error frame, bus-off, or an ESC whose status stops arriving is counted
and reported in :class:`ThrusterStatus`, which the failsafes read.
"""

from __future__ import annotations

import abc
import logging
import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import can

from autopilot.config import ConfigError
from drivers.can_codec import CodecError, EscPower, EscStatus, ThrusterCodec

LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class ThrusterStatus:
    ok: bool  # both ESCs answering and the bus working
    reason: str = ""  # why not, for STATUSTEXT and logs
    status_age_s: dict = field(default_factory=dict)  # per thruster, inf if never heard
    rpm: dict = field(default_factory=dict)  # last reported mechanical RPM per thruster
    bus_ok: bool = True
    voltage_v: float | None = None  # the battery as the ESCs see it: mean input voltage (None: not reported)
    current_a: float | None = None  # ... and the sum of their input currents (A, positive drawn)


class ThrusterDriver(abc.ABC):
    @abc.abstractmethod
    async def start(self) -> None: ...

    @abc.abstractmethod
    def send(self, rpm_port: float, rpm_stbd: float, rpm_vert: float = 0.0) -> None:
        """Command the thrusters (RPM, positive = forward thrust; the vertical one's positive pushes
        down, sent where one is configured). Never blocks, never raises."""

    @abc.abstractmethod
    def health(self, now: float) -> ThrusterStatus: ...

    def set_params(self, params) -> None:  # noqa: B027 (optional: most drivers take nothing)
        """A parameter set was accepted (a driver takes what it uses; default nothing)."""

    @abc.abstractmethod
    async def close(self) -> None:
        """Send zeros and release the bus."""


def open_bus(interface: str, channel: str, options: dict[str, Any] | None = None) -> can.BusABC:
    """A python-can bus, or a ConfigError that names the interface, channel and reason."""
    opts = dict(options or {})
    if interface == "udp_multicast":
        opts.setdefault("hop_limit", 0)  # host-local: with TTL 0 no datagram leaves the machine
    try:
        return can.Bus(interface=interface, channel=channel, **opts)
    except (can.CanError, OSError, ValueError, ImportError, TypeError) as exc:
        raise ConfigError(
            f"can: cannot open {interface}:{channel} ({exc}); {_what_to_check(interface, channel)}"
        ) from None


def _what_to_check(interface: str, channel: str) -> str:
    if interface == "socketcan":
        return (
            f"check that {channel} exists and is up (`ip link show {channel}`; bring it up with "
            f"`sudo ip link set {channel} up type can bitrate 500000`) and that the kernel modules are "
            f"loaded (`lsmod | grep can`: can, can_raw and the adapter's driver, e.g. gs_usb or mcp251x)"
        )
    if interface == "udp_multicast":
        return "check that the host has multicast on loopback (`ip route get 239.74.163.2`) and msgpack is installed"
    return f"check the python-can interface name and channel (can.Bus(interface={interface!r}, channel={channel!r}))"


class CanThrusterDriver(ThrusterDriver):
    def __init__(
        self,
        codec: ThrusterCodec,
        interface: str,
        channel: str,
        clock: Callable[[], float],
        status_timeout_s: float = 0.5,
        bus_options: dict | None = None,
        bus: can.BusABC | None = None,
    ):
        self.codec = codec
        self.interface, self.channel, self.bus_options = interface, channel, bus_options
        self.clock = clock
        self.status_timeout_s = status_timeout_s
        self.bus = bus
        self.last_status: dict[str, EscStatus] = {}
        self.last_seen: dict[str, float] = {}
        self.power: dict[tuple[str, str], tuple[float, float]] = {}  # (thruster, field) -> (value, time)
        self.counters = {"tx": 0, "tx_errors": 0, "rx_status": 0, "rx_bad": 0, "rx_errors": 0, "error_frames": 0}
        self.frames: Counter[tuple[str, str]] = Counter()  # (thruster, "status" | "voltage_v" | "current_a") received
        self._consecutive_tx_errors = 0
        self._closed = False

    MAX_FRAMES_A_POLL = 256  # a flooded bus cannot hold up the tick; the rest waits for the next

    def set_params(self, params) -> None:
        """FS_ESC_TOUT: how old an ESC's status may be."""
        self.status_timeout_s = params["FS_ESC_TOUT"]

    async def start(self) -> None:
        if self.bus is None:
            self.bus = open_bus(self.interface, self.channel, self.bus_options)
        LOG.info(
            "thrusters: CAN %s:%s, ESC nodes %s",
            self.interface,
            self.channel,
            " ".join(f"{name} {c.node}" for name, c in self.codec.channels.items()),
        )

    def poll(self) -> None:
        """Read every frame waiting on the bus (up to MAX_FRAMES_A_POLL) without blocking."""
        if self.bus is None or self._closed:
            return
        for _ in range(self.MAX_FRAMES_A_POLL):
            try:
                msg = self.bus.recv(timeout=0.0)
            except (can.CanError, OSError) as exc:  # a frame it cannot unpack, an interface gone down
                self.counters["rx_errors"] += 1
                LOG.debug("thrusters: receive failed (%s)", exc)
                return  # the rest waits for the next tick
            if msg is None:
                return
            self._handle(msg)

    def _handle(self, msg: can.Message) -> None:
        if msg.is_error_frame:
            self.counters["error_frames"] += 1
            return
        try:
            st = self.codec.decode_status(msg.arbitration_id, msg.data)
            pw = None if st is not None else self.codec.decode_power(msg.arbitration_id, msg.data)
        except CodecError as exc:
            self.counters["rx_bad"] += 1
            LOG.debug("thrusters: %s", exc)
            return
        if pw is not None:
            self._power(pw)
            return
        if st is None:
            return
        self.counters["rx_status"] += 1
        self.frames[(st.name, "status")] += 1
        self.last_status[st.name] = st
        self.last_seen[st.name] = self.clock()

    def _power(self, pw: EscPower) -> None:
        now = self.clock()
        for fld in ("voltage_v", "current_a"):
            v = getattr(pw, fld)
            if v is not None and math.isfinite(v):
                self.power[(pw.name, fld)] = (v, now)
                self.frames[(pw.name, fld)] += 1

    def battery(self, now: float) -> tuple[float | None, float | None]:
        """(voltage, current) of the pack from the ESCs' reports younger than the status timeout:
        the mean of the input voltages (one pack feeds both), the sum of the input currents."""

        def fresh(fld: str) -> list[float]:
            return [v for (name, f), (v, t) in self.power.items() if f == fld and now - t <= self.status_timeout_s]

        volts, amps = fresh("voltage_v"), fresh("current_a")
        return (sum(volts) / len(volts) if volts else None), (sum(amps) if amps else None)

    def send(self, rpm_port: float, rpm_stbd: float, rpm_vert: float = 0.0) -> None:
        if self.bus is None or self._closed:
            return
        # the vertical first: SITL's lockstep steps once port and stbd have their commands
        sends = ((("vert", rpm_vert),) if self.codec.has_vertical else ()) + (("port", rpm_port), ("stbd", rpm_stbd))
        for name, rpm in sends:
            arb, data, ext = self.codec.encode_command(name, rpm)
            try:
                self.bus.send(can.Message(arbitration_id=arb, data=data, is_extended_id=ext), timeout=0.0)
                self.counters["tx"] += 1
                self._consecutive_tx_errors = 0
            except (can.CanError, OSError) as exc:
                self.counters["tx_errors"] += 1
                self._consecutive_tx_errors += 1
                if self._consecutive_tx_errors in (1, 100) or self._consecutive_tx_errors % 1000 == 0:
                    LOG.warning("thrusters: CAN send failed (%s), %d in a row", exc, self._consecutive_tx_errors)

    def bus_state_ok(self) -> bool:
        if self.bus is None:
            return False
        try:
            state = self.bus.state
        except (NotImplementedError, AttributeError, can.CanError):
            state = can.BusState.ACTIVE
        return state != can.BusState.ERROR and self._consecutive_tx_errors < 10

    def health(self, now: float) -> ThrusterStatus:
        """The thrusters' state at ``now``, after reading what the ESCs have sent since the last call."""
        self.poll()
        ages = {n: (now - self.last_seen[n]) if n in self.last_seen else math.inf for n in self.codec.channels}
        rpm = {n: s.rpm for n, s in self.last_status.items()}
        volts, amps = self.battery(now)
        bus_ok = self.bus_state_ok()
        if not bus_ok:
            return ThrusterStatus(False, "CAN bus error or bus-off", ages, rpm, False, volts, amps)
        late = [n for n, a in ages.items() if a > self.status_timeout_s]
        if late:
            return ThrusterStatus(False, f"no ESC status from {' and '.join(late)}", ages, rpm, True, volts, amps)
        return ThrusterStatus(True, "", ages, rpm, True, volts, amps)

    async def close(self) -> None:
        if self.bus is None or self._closed:
            return
        self.send(0.0, 0.0, 0.0)
        self._closed = True
        try:
            self.bus.shutdown()
        except Exception:  # shutting down must not fail the shutdown
            LOG.exception("thrusters: bus shutdown")
