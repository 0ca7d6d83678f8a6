"""Thruster command and ESC status frames, described by a DBC file and encoded with cantools. Pure.

The frames of an ESC protocol are a DBC file plus a few lines of YAML (``can:`` in the config):
which message carries the speed command and which signal in it, which carries the status, how
the node id goes into the frame id, and each thruster's node, pole pairs and direction. The
default is the VESC protocol (``config/vesc.dbc``): SET_RPM with electrical RPM (mechanical RPM
x pole pairs) and STATUS_1 (ERPM, current, duty); extended id = (packet << 8) | node. The
battery comes from two more VESC status frames when the DBC has them: STATUS_5's input voltage
and STATUS_4's input current (``power`` in the YAML; empty message names: no battery data).

Direction: positive RPM always means forward thrust here; a thruster with a mirrored propeller
has ``direction: -1``, so its ESC gets and reports the opposite sign.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import cantools

from autopilot.config import ConfigError
from autopilot.resources import config_file
from autopilot.schema import Section, convert, number

INT32 = 2**31 - 1


class CodecError(ValueError):
    """A frame that matches our ids but cannot be decoded (wrong length, bad values)."""


@dataclass(frozen=True)
class ThrusterChannel:
    name: str  # "port" or "stbd"
    node: int  # ESC node id on the bus
    pole_pairs: int = 7
    direction: int = 1  # +1, or -1 for a mirrored propeller


@dataclass(frozen=True)
class EscStatus:
    name: str
    rpm: float  # mechanical RPM, positive = forward thrust
    current_a: float
    duty: float


@dataclass(frozen=True)
class EscPower:
    """What one ESC reports of its supply: one value per frame (the other None)."""

    name: str
    voltage_v: float | None = None  # input (battery) voltage
    current_a: float | None = None  # input (battery) current, positive drawn


@dataclass(frozen=True)
class CanProtocol:
    dbc: str = "vesc.dbc"
    command_message: str = "VESC_SET_RPM"
    command_signal: str = "ERPM"
    command_scale: str = "pole_pairs"  # "pole_pairs": send RPM x pole pairs (ERPM); "rpm": send RPM
    status_message: str = "VESC_STATUS_1"
    status_rpm_signal: str = "ERPM"
    status_current_signal: str = "CURRENT"
    status_duty_signal: str = "DUTY"
    node_bits: int = 8  # the node id is the low node_bits of the frame id
    voltage_message: str = "VESC_STATUS_5"  # "" : the ESCs do not report it
    voltage_signal: str = "V_IN"
    input_current_message: str = "VESC_STATUS_4"
    input_current_signal: str = "CURRENT_IN"
    battery_monitor: bool = True  # the ESCs' supply is the battery monitor (ArduPilot's BATT_MONITOR 9, ESC)


DEFAULT_CHANNELS = (ThrusterChannel("port", 1, 7, 1), ThrusterChannel("stbd", 2, 7, 1))
# the MkII's three ESCs: the vertical thruster's too (positive RPM pushes down); SITL's and the
# configuration's default
MKII_CHANNELS = (*DEFAULT_CHANNELS, ThrusterChannel("vert", 3, 7, 1))
THRUSTER_NAMES = ("port", "stbd", "vert")  # vert: optional (a surface vehicle has none)


class ThrusterCodec:
    def __init__(
        self,
        protocol: CanProtocol = CanProtocol(),
        channels: tuple[ThrusterChannel, ...] = DEFAULT_CHANNELS,
        base_dir: Path | None = None,
    ):
        path = Path(protocol.dbc)
        if not path.is_absolute():
            path = (base_dir / path) if base_dir and (base_dir / path).exists() else config_file(protocol.dbc)
        try:
            self.db = cantools.database.load_file(str(path))
        except (OSError, cantools.database.UnsupportedDatabaseFormatError, Exception) as exc:
            raise ConfigError(
                f"can.dbc: cannot load {path} ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
            ) from None
        self.protocol = protocol
        nodes: dict[int, str] = {}
        for c in channels:  # two thrusters on one node would each steer the other's ESC
            if c.node in nodes:
                raise ConfigError(f"can.thrusters.{c.name}.node: {c.node} is {nodes[c.node]}'s node too")
            nodes[c.node] = c.name
        if protocol.battery_monitor and not protocol.voltage_message:
            raise ConfigError(
                "can.power.battery: the battery monitor needs can.power.voltage_message (the ESC frame with its "
                "supply voltage, VESC_STATUS_5), or battery: false for none"
            )
        try:
            self.cmd = self.db.get_message_by_name(protocol.command_message)
            self.status = self.db.get_message_by_name(protocol.status_message)
        except KeyError as exc:
            raise ConfigError(f"can: message {exc} not in {path.name}") from None
        for msg, sig in (
            (self.cmd, protocol.command_signal),
            (self.status, protocol.status_rpm_signal),
            (self.status, protocol.status_current_signal),
            (self.status, protocol.status_duty_signal),
        ):
            if sig not in [s.name for s in msg.signals]:
                raise ConfigError(f"can: signal {sig!r} not in message {msg.name} of {path.name}")
        # frame id base -> (message, {field: signal}): voltage and current in one frame or in two
        self.power_msgs: dict[int, tuple[Any, dict[str, str]]] = {}
        for name, sig, fld in (
            (protocol.voltage_message, protocol.voltage_signal, "voltage_v"),
            (protocol.input_current_message, protocol.input_current_signal, "current_a"),
        ):
            if not name:
                continue
            try:
                m = self.db.get_message_by_name(name)
            except KeyError:
                raise ConfigError(f"can.power: message {name!r} not in {path.name}") from None
            if sig not in [s.name for s in m.signals]:
                raise ConfigError(f"can.power: signal {sig!r} not in message {name} of {path.name}")
            base = m.frame_id & ~((1 << protocol.node_bits) - 1)
            self.power_msgs.setdefault(base, (m, {}))[1][fld] = sig
        if protocol.command_scale not in ("pole_pairs", "rpm"):
            raise ConfigError("can.command.scale: expected pole_pairs or rpm")
        self.mask = (1 << protocol.node_bits) - 1
        names = [c.name for c in channels]
        if not {"port", "stbd"} <= set(names) <= set(THRUSTER_NAMES) or len({c.node for c in channels}) < len(names):
            raise ConfigError(
                "can.thrusters: expected port, stbd and optionally vert, with different node ids; "
                f"got {', '.join(names)}"
            )
        for c in channels:
            if not 0 <= c.node <= self.mask or c.pole_pairs < 1 or c.direction not in (1, -1):
                raise ConfigError(f"can.thrusters.{c.name}: node 0-{self.mask}, pole_pairs >= 1, direction 1 or -1")
        self.channels = {c.name: c for c in channels}
        self._by_node = {c.node: c for c in channels}
        self._status_base = self.status.frame_id & ~self.mask
        self._last_command: dict[str, tuple[int, tuple[int, bytes, bool]]] = {}
        self._last_status: dict[int, tuple[bytes, EscStatus]] = {}

    @property
    def has_vertical(self) -> bool:
        """A vertical thruster's ESC is configured (``can.thrusters.vert``)."""
        return "vert" in self.channels

    def _scale(self, c: ThrusterChannel) -> int:
        """Frame units per mechanical RPM: pole pairs for ERPM, 1 for plain RPM."""
        return c.pole_pairs if self.protocol.command_scale == "pole_pairs" else 1

    def command_id(self, name: str) -> int:
        return (self.cmd.frame_id & ~self.mask) | self.channels[name].node

    def encode_command(self, name: str, rpm: float) -> tuple[int, bytes, bool]:
        """(arbitration id, data, is_extended) commanding thruster ``name`` to ``rpm``."""
        c = self.channels[name]
        value = 0 if not math.isfinite(rpm) else int(round(c.direction * rpm * self._scale(c)))
        value = max(-INT32, min(INT32, value))
        last = self._last_command.get(name)
        if last is not None and last[0] == value:  # the same command as last tick (idle: zero): no re-encoding
            return last[1]
        data = self.cmd.encode({self.protocol.command_signal: value}, strict=False)
        frame = (self.command_id(name), bytes(data), self.cmd.is_extended_frame)
        self._last_command[name] = (value, frame)
        return frame

    def decode_status(self, arbitration_id: int, data: bytes) -> EscStatus | None:
        """An ESC status of one of our thrusters, None for any other frame."""
        if arbitration_id & ~self.mask != self._status_base:
            return None
        c = self._by_node.get(arbitration_id & self.mask)
        if c is None:
            return None
        if len(data) < self.status.length:
            raise CodecError(f"status frame 0x{arbitration_id:x}: {len(data)} bytes, expected {self.status.length}")
        payload = bytes(data[: self.status.length])
        last = self._last_status.get(arbitration_id)
        if last is not None and last[0] == payload:  # the same report as last time (idle: all zero): no decoding
            return last[1]
        try:
            d = self.status.decode(payload, decode_choices=False)
        except Exception as exc:
            raise CodecError(f"status frame 0x{arbitration_id:x}: {exc}") from None
        p = self.protocol
        st = EscStatus(
            c.name,
            c.direction * float(d[p.status_rpm_signal]) / self._scale(c),
            float(d[p.status_current_signal]),
            float(d[p.status_duty_signal]),
        )
        self._last_status[arbitration_id] = (payload, st)
        return st

    def decode_power(self, arbitration_id: int, data: bytes) -> EscPower | None:
        """Input voltage or current of one of our ESCs, None for any other frame."""
        spec = self.power_msgs.get(arbitration_id & ~self.mask)
        c = self._by_node.get(arbitration_id & self.mask)
        if spec is None or c is None:
            return None
        m, signals = spec
        if len(data) < m.length:
            raise CodecError(f"power frame 0x{arbitration_id:x}: {len(data)} bytes, expected {m.length}")
        try:
            got = m.decode(bytes(data[: m.length]), decode_choices=False)
            values = {fld: float(got[sig]) for fld, sig in signals.items()}
        except Exception as exc:
            raise CodecError(f"power frame 0x{arbitration_id:x}: {exc}") from None
        return EscPower(c.name, **values)

    # -- the ESC side (SITL's emulated ESCs use the same DBC) -------------------------------
    def encode_power(self, name: str, voltage_v: float, current_a: float) -> list[tuple[int, bytes, bool]]:
        """The frames an ESC sends of its supply (those the DBC has), other signals zero."""
        c = self.channels[name]
        out = []
        for base, (m, signals) in self.power_msgs.items():
            values = {s.name: 0 for s in m.signals}
            for fld, sig in signals.items():
                values[sig] = voltage_v if fld == "voltage_v" else current_a
            out.append((base | c.node, bytes(m.encode(values, strict=False)), m.is_extended_frame))
        return out

    def decode_command(self, arbitration_id: int, data: bytes) -> tuple[str, float] | None:
        """(thruster, mechanical RPM) of a command frame to one of our ESCs, None otherwise."""
        if arbitration_id & ~self.mask != self.cmd.frame_id & ~self.mask:
            return None
        c = self._by_node.get(arbitration_id & self.mask)
        if c is None:
            return None
        if len(data) < self.cmd.length:
            raise CodecError(f"command frame 0x{arbitration_id:x}: {len(data)} bytes, expected {self.cmd.length}")
        d = self.cmd.decode(bytes(data[: self.cmd.length]), decode_choices=False)
        return c.name, c.direction * float(d[self.protocol.command_signal]) / self._scale(c)

    def encode_status(
        self, name: str, rpm: float, current_a: float = 0.0, duty: float = 0.0
    ) -> tuple[int, bytes, bool]:
        c = self.channels[name]
        p = self.protocol
        erpm = max(-INT32, min(INT32, int(round(c.direction * rpm * self._scale(c)))))
        data = self.status.encode(
            {p.status_rpm_signal: erpm, p.status_current_signal: current_a, p.status_duty_signal: duty}, strict=False
        )
        return self._status_base | c.node, bytes(data), self.status.is_extended_frame

    @classmethod
    def from_mapping(cls, d: dict[str, Any] | None, base_dir: Path | None = None) -> ThrusterCodec:
        """From the ``can:`` section's protocol keys (:class:`CanCodecSection`); errors name the key."""
        c = convert(d, CanCodecSection, "", "can.")
        cmd, st, pw = c.command or CommandSection(), c.status or StatusSection(), c.power or PowerSection()
        proto = CanProtocol(
            dbc=c.dbc,
            command_message=cmd.message,
            command_signal=cmd.signal,
            command_scale=cmd.scale,
            status_message=st.message,
            status_rpm_signal=st.rpm_signal,
            status_current_signal=st.current_signal,
            status_duty_signal=st.duty_signal,
            node_bits=c.node_bits,
            voltage_message=pw.voltage_message,
            voltage_signal=pw.voltage_signal,
            input_current_message=pw.current_message,
            input_current_signal=pw.current_signal,
            battery_monitor=pw.battery,
        )
        th = c.thrusters if c.thrusters is not None else {d.name: ChannelSection(node=d.node) for d in MKII_CHANNELS}
        channels = tuple(ThrusterChannel(name, t.node, t.pole_pairs, t.direction) for name, t in th.items())
        return cls(proto, channels, base_dir)


class CommandSection(Section):
    """``can.command``: the RPM command's DBC message, its signal, and how RPM scales into it."""

    message: str = "VESC_SET_RPM"
    signal: str = "ERPM"
    scale: str = "pole_pairs"


class StatusSection(Section):
    """``can.status``: the ESC's status message and its RPM, current and duty signals."""

    message: str = "VESC_STATUS_1"
    rpm_signal: str = "ERPM"
    current_signal: str = "CURRENT"
    duty_signal: str = "DUTY"


class PowerSection(Section):
    """``can.power``: the messages and signals of the ESC's supply voltage and input current."""

    voltage_message: str = "VESC_STATUS_5"
    voltage_signal: str = "V_IN"
    current_message: str = "VESC_STATUS_4"
    current_signal: str = "CURRENT_IN"
    battery: bool = True  # these frames are the battery monitor: its pre-arm checks and failsafes apply


class ChannelSection(Section):
    """``can.thrusters.NAME``: the ESC's node id, the motor's pole pairs, +1 or -1 (a mirrored propeller)."""

    node: number(0, 2**28, integer=True)
    pole_pairs: number(1, 1000, integer=True) = 7
    direction: Literal[-1, 1] = 1


class CanCodecSection(Section):
    """The ESCs' protocol keys of the ``can:`` section (the bus's own: interface, channel, options)."""

    dbc: str = "vesc.dbc"
    command: CommandSection | None = None
    status: StatusSection | None = None
    power: PowerSection | None = None
    node_bits: number(1, 28, integer=True) = 8
    thrusters: dict[str, ChannelSection] | None = None
