"""What every sans-I/O protocol object shares: who sent a message, what to send, STATUSTEXT.

The protocol objects take decoded pymavlink messages, the :class:`Peer` that sent them and the
time, and return a :class:`Reply`: the :class:`Send` s (a message and the link it goes to,
``None`` for every link), in order, and the events (the core's requests and the protocol's own
records the application acts on). They never open a connection and never read a clock.
"""

from __future__ import annotations

import itertools
import struct
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

MAV = mavlink  # message classes and enums of the common dialect

STATUSTEXT_LEN = 50


@dataclass(frozen=True)
class Peer:
    """The sender of a message: the link it came in on and its system/component ids."""

    link: int
    sysid: int
    compid: int


@dataclass(frozen=True)
class Send:
    msg: object  # a pymavlink MAVLink_*_message
    link: int | None = None  # None: every GCS link


@dataclass
class Reply:
    """What a protocol handler returns: messages to send, in order, and events, in order."""

    sends: list[Send] = field(default_factory=list)
    events: list = field(default_factory=list)

    def __add__(self, other: Reply) -> Reply:
        return Reply(self.sends + other.sends, self.events + other.events)

    def __bool__(self) -> bool:
        return bool(self.sends) or bool(self.events)


MSG_ID_PROTOCOL_VERSION = 300


class ProtocolVersionMessage(mavlink.MAVLink_message):
    """PROTOCOL_VERSION (#300), which pymavlink's dialects leave out (common.xml imports it from
    minimal.xml, which this pymavlink does not generate): 22 bytes, CRC extra 217 as in the
    MAVLink C headers; every version field uint16, then the two 8-byte hashes."""

    id = MSG_ID_PROTOCOL_VERSION
    msgname = "PROTOCOL_VERSION"
    fieldnames = ["version", "min_version", "max_version", "spec_version_hash", "library_version_hash"]
    ordered_fieldnames = fieldnames
    crc_extra = 217
    unpacker = struct.Struct("<HHH8s8s")

    def __init__(
        self,
        version: int,
        min_version: int,
        max_version: int,
        spec_version_hash: bytes = bytes(8),
        library_version_hash: bytes = bytes(8),
    ):
        mavlink.MAVLink_message.__init__(self, self.id, self.msgname)
        self._fieldnames = self.fieldnames
        self.version, self.min_version, self.max_version = version, min_version, max_version
        self.spec_version_hash, self.library_version_hash = spec_version_hash, library_version_hash

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        return self._pack(
            mav,
            self.crc_extra,
            self.unpacker.pack(
                self.version, self.min_version, self.max_version, self.spec_version_hash, self.library_version_hash
            ),
            force_mavlink1=force_mavlink1,
        )


MSG_ID_COMPONENT_METADATA = 397


class ComponentMetadataMessage(mavlink.MAVLink_message):
    """COMPONENT_METADATA (#397), not in this pymavlink's dialects: time_boot_ms u32, file_crc u32
    (CRC32 of the general metadata file), uri char[100]; 108 bytes, CRC extra 182 (computed by
    pymavlink's own mavparse from the common.xml definition)."""

    id = MSG_ID_COMPONENT_METADATA
    msgname = "COMPONENT_METADATA"
    fieldnames = ["time_boot_ms", "file_crc", "uri"]
    ordered_fieldnames = fieldnames
    crc_extra = 182
    unpacker = struct.Struct("<II100s")

    def __init__(self, time_boot_ms: int, file_crc: int, uri: str):
        mavlink.MAVLink_message.__init__(self, self.id, self.msgname)
        self._fieldnames = self.fieldnames
        self.time_boot_ms, self.file_crc, self.uri = time_boot_ms, file_crc, uri

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        return self._pack(
            mav,
            self.crc_extra,
            self.unpacker.pack(self.time_boot_ms & 0xFFFFFFFF, self.file_crc, self.uri.encode("ascii")),
            force_mavlink1=force_mavlink1,
        )


_statustext_ids = itertools.count(1)


def statustext(severity: int, text: str, link: int | None = None) -> list[Send]:
    """STATUSTEXT, split into 50-character chunks (MAVLink 2 id/chunk_seq) when longer."""
    data = text.encode("utf-8", "replace")
    if len(data) <= STATUSTEXT_LEN:
        return [Send(mavlink.MAVLink_statustext_message(severity, data, 0, 0), link)]
    msg_id = next(_statustext_ids) % 65535 + 1
    chunks = [data[i : i + STATUSTEXT_LEN] for i in range(0, len(data), STATUSTEXT_LEN)]
    return [Send(mavlink.MAVLink_statustext_message(severity, c, msg_id, k), link) for k, c in enumerate(chunks)]


def addressed_to_us(msg, sysid: int, compid: int, has_component: bool = True) -> bool:
    """True when ``msg``'s target is this vehicle (0 = broadcast, per the spec)."""
    ts = getattr(msg, "target_system", 0)
    if ts not in (0, sysid):
        return False
    if not has_component:
        return True
    tc = getattr(msg, "target_component", 0)
    return tc in (0, compid)
