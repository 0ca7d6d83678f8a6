"""MAVLink FTP (https://mavlink.io/en/services/ftp.html), vehicle side, read-only. Sans-I/O.

The files are virtual, made when opened by ``files(path)`` (the endpoint's: ``@PARAM/param.pck``
-- every parameter packed as ArduPilot packs it, protocol.param_pack -- and the component
metadata files). What MAVProxy's ftp module and ArduPilot's GCS_FTP.cpp do:

- OpenFileRO(path): ACK with the file's size (u32, size 4), the request's session now holding
  that file (a snapshot: a parameter set while it is read does not tear it); an unknown path:
  NAK FileNotFound. ``?withdefaults=1`` after @PARAM/param.pck asks for the defaults too.
- ReadFile(session, offset, size): ACK with up to min(size, 239) bytes at offset; at or past the
  end NAK EndOfFile.
- BurstReadFile(session, offset, size): up to BURST_PACKETS ACKs of min(size, 239) bytes from
  offset, the last with burst_complete; a short packet is the end of the file (MAVProxy reads
  it so); at or past the end, NAK EndOfFile. MAVProxy asks for the next burst from where the
  last ended. Each packet of a burst has its own sequence number, the request's + 1, + 2, ...
  as ArduPilot's GCS_FTP.cpp counts them (MAVSDK drops a reply whose number it has seen).
- ListDirectory(path, offset): as ArduPilot lists (GCS_FTP.cpp list_dir): entries
  ``F<name>\t<size>\0`` (a file) and ``D<name>\0`` (a directory), as many as fit in one reply,
  ``offset`` of them skipped; none left: NAK EndOfFile; a path that is not a directory: NAK
  FileNotFound. The root holds the virtual directories (``@PARAM``, ``@META``) of the files
  served.
- TerminateSession closes the session, ResetSessions all; both ACK.
- A write, remove or any other request that names a path: NAK FileNotFound (nothing here is
  writable); a read in a session that is not open: NAK InvalidSession; an unknown opcode: NAK
  UnknownCommand. Every reply has the request's session, seq + 1 and req_opcode.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterable

from pymavlink import mavftp_op as op

from autopilot.protocol.common import MAV, Peer, Reply, Send, addressed_to_us

ERR_INVALID_SESSION, ERR_EOF, ERR_UNKNOWN_COMMAND, ERR_FILE_NOT_FOUND = 4, 6, 7, 10
MAX_DATA = 239  # the payload's data field
BURST_PACKETS = 32  # per BurstReadFile: ~7.6 kB, then the client asks for the next
MAX_SESSIONS = 4
_HEADER = struct.Struct("<HBBBBBBI")  # seq, session, opcode, size, req_opcode, burst_complete, padding, offset

_ACKED = {op.OP_TerminateSession, op.OP_ResetSessions}
_NAMED = {
    op.OP_CreateFile,
    op.OP_RemoveFile,
    op.OP_CreateDirectory,
    op.OP_RemoveDirectory,
    op.OP_OpenFileWO,
    op.OP_TruncateFile,
    op.OP_Rename,
    op.OP_CalcFileCRC32,
}
_IN_SESSION = {op.OP_ReadFile, op.OP_WriteFile, op.OP_BurstReadFile}


class FtpProtocol:
    def __init__(
        self,
        sysid: int = 1,
        compid: int = 1,
        files: Callable[[str], bytes | None] = lambda path: None,
        paths: Callable[[], Iterable[str]] = tuple,
    ):
        """``files(path)``: a file's bytes (None: no such file); ``paths()``: the paths served, for
        the listing (``@PARAM/param.pck``: directory ``@PARAM``, file ``param.pck``)."""
        self.sysid, self.compid = sysid, compid
        self.files, self.paths = files, paths
        self._open: dict[int, bytes] = {}  # session -> the file it reads
        self.counters = {"requests": 0, "opened": 0, "bytes": 0}

    def handle(self, msg, peer: Peer, now: float) -> Reply:
        if msg.get_type() != "FILE_TRANSFER_PROTOCOL" or not addressed_to_us(msg, self.sysid, self.compid):
            return Reply()
        payload = bytes(msg.payload)
        if len(payload) < _HEADER.size:
            return Reply()  # not even a header: nothing to answer to
        seq, session, opcode, size, _req, _burst, _pad, offset = _HEADER.unpack_from(payload)
        if opcode in (op.OP_Ack, op.OP_Nack):
            return Reply()  # a reply, not a request
        self.counters["requests"] += 1

        def ack(data=b"", ofs=0, complete=0):
            return self._reply(peer, seq, session, op.OP_Ack, opcode, data, ofs, complete)

        nak = lambda err: self._reply(peer, seq, session, op.OP_Nack, opcode, bytes([err]))  # noqa: E731
        if opcode == op.OP_TerminateSession:
            self._open.pop(session, None)
            return Reply([ack()])
        if opcode == op.OP_ResetSessions:
            self._open.clear()
            return Reply([ack()])
        if opcode == op.OP_OpenFileRO:
            path = payload[_HEADER.size : _HEADER.size + size].split(b"\0", 1)[0].decode("utf-8", "replace")
            content = self.files(path)
            if content is None:
                return Reply([nak(ERR_FILE_NOT_FOUND)])
            if session not in self._open and len(self._open) >= MAX_SESSIONS:
                self._open.pop(next(iter(self._open)))  # the oldest: a client that never closed it
            self._open[session] = content
            self.counters["opened"] += 1
            return Reply([ack(struct.pack("<I", len(content)))])
        if opcode in _IN_SESSION:
            content = self._open.get(session)
            if content is None or opcode == op.OP_WriteFile:
                return Reply([nak(ERR_INVALID_SESSION)])
            if offset >= len(content):
                return Reply(
                    [
                        self._reply(
                            peer,
                            seq,
                            session,
                            op.OP_Nack,
                            opcode,
                            bytes([ERR_EOF]),
                            offset,
                            1 if opcode == op.OP_BurstReadFile else 0,
                        )
                    ]
                )
            step = min(size or MAX_DATA, MAX_DATA)
            if opcode == op.OP_ReadFile:
                return Reply([self._data(peer, seq, session, opcode, content, offset, step)])
            out = []
            for k in range(BURST_PACKETS):
                ofs = offset + k * step
                last = k == BURST_PACKETS - 1 or ofs + step >= len(content)
                out.append(self._data(peer, seq + k, session, opcode, content, ofs, step, 1 if last else 0))
                if last:
                    break
            return Reply(out)
        if opcode == op.OP_ListDirectory:
            path = payload[_HEADER.size : _HEADER.size + size].split(b"\0", 1)[0].decode("utf-8", "replace")
            entries = self._listing(path)
            if entries is None:
                return Reply([nak(ERR_FILE_NOT_FOUND)])
            data = b""
            for entry in entries[offset:]:
                if len(data) + len(entry) > MAX_DATA:
                    break
                data += entry
            if not data:
                return Reply([self._reply(peer, seq, session, op.OP_Nack, opcode, bytes([ERR_EOF]), offset)])
            return Reply([ack(data, offset)])
        if opcode in _NAMED:
            return Reply([nak(ERR_FILE_NOT_FOUND)])
        return Reply([nak(ERR_UNKNOWN_COMMAND)])

    def _listing(self, path: str) -> list[bytes] | None:
        """The entries of directory ``path`` (sorted, directories first), None: not a directory."""
        want = path.strip("/")
        dirs, files = set(), {}
        for p in self.paths():
            parent, _, name = p.strip("/").rpartition("/")
            if parent == want:
                files[name] = p
            elif want == "" and parent:
                dirs.add(parent.split("/", 1)[0])
            elif parent.startswith(want + "/"):
                dirs.add(parent[len(want) + 1 :].split("/", 1)[0])
        if not dirs and not files and want != "":
            return None
        out = [f"D{d}\0".encode() for d in sorted(dirs)]
        for name in sorted(files):
            content = self.files(files[name])
            out.append(f"F{name}\t{0 if content is None else len(content)}\0".encode())
        return out

    def _data(
        self, peer: Peer, seq: int, session: int, req_opcode: int, content: bytes, offset: int, step: int, complete=0
    ) -> Send:
        """An ACK with ``step`` bytes of ``content`` from ``offset``, answering request ``seq``."""
        data = content[offset : offset + step]
        self.counters["bytes"] += len(data)
        return self._reply(peer, seq, session, op.OP_Ack, req_opcode, data, offset, complete)

    def _reply(
        self,
        peer: Peer,
        seq: int,
        session: int,
        opcode: int,
        req_opcode: int,
        data: bytes = b"",
        offset: int = 0,
        complete: int = 0,
    ) -> Send:
        reply = op.FTP_OP(
            (seq + 1) & 0xFFFF,
            session,
            opcode,
            len(data),
            req_opcode,
            complete,
            offset,
            bytearray(data) if data else None,
        )
        raw = bytes(reply.pack())
        raw += bytes(251 - len(raw))
        return Send(MAV.MAVLink_file_transfer_protocol_message(0, peer.sysid, peer.compid, raw), peer.link)
