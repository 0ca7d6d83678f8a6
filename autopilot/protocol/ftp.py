"""MAVLink FTP (https://mavlink.io/en/services/ftp.html), vehicle side, without a file system. Sans-I/O.

The vehicle serves no files, but a GCS that asks must hear so at once: MAVProxy tries to
download the parameters over FTP (``@PARAM/param.pck``) before it falls back to
PARAM_REQUEST_LIST, and waited ~12 s for an answer that never came. Every request addressed to
us gets a reply, as the spec frames it (the request's session, seq + 1, ``req_opcode`` = the
request's opcode): TerminateSession and ResetSessions an ACK (there is nothing to close); a
request that names a file or directory a NAK with FileNotFound; a read, write or burst (there
is no open session) a NAK with InvalidSession; any other opcode a NAK with UnknownCommand.
The payload layout is pymavlink's ``FTP_OP``. AUTOPILOT_VERSION does not claim the FTP
capability.
"""

from __future__ import annotations

import struct

from pymavlink import mavftp_op as op

from .common import MAV, Peer, Reply, Send, addressed_to_us

ERR_INVALID_SESSION, ERR_UNKNOWN_COMMAND, ERR_FILE_NOT_FOUND = 4, 7, 10
_HEADER = struct.Struct("<HBBBBBBI")  # seq, session, opcode, size, req_opcode, burst_complete, padding, offset

_ACKED = {op.OP_TerminateSession, op.OP_ResetSessions}
_NAMED = {op.OP_ListDirectory, op.OP_OpenFileRO, op.OP_CreateFile, op.OP_RemoveFile, op.OP_CreateDirectory,
          op.OP_RemoveDirectory, op.OP_OpenFileWO, op.OP_TruncateFile, op.OP_Rename, op.OP_CalcFileCRC32}
_IN_SESSION = {op.OP_ReadFile, op.OP_WriteFile, op.OP_BurstReadFile}


class FtpProtocol:
    def __init__(self, sysid: int = 1, compid: int = 1):
        self.sysid, self.compid = sysid, compid
        self.counters = {"requests": 0}

    def handle(self, msg, peer: Peer, now: float) -> Reply:
        if msg.get_type() != "FILE_TRANSFER_PROTOCOL" or not addressed_to_us(msg, self.sysid, self.compid):
            return Reply()
        payload = bytes(msg.payload)
        if len(payload) < _HEADER.size:
            return Reply()  # not even a header: nothing to answer to
        seq, session, opcode, _size, _req, _burst, _pad, _offset = _HEADER.unpack_from(payload)
        if opcode in (op.OP_Ack, op.OP_Nack):
            return Reply()  # a reply, not a request
        self.counters["requests"] += 1
        if opcode in _ACKED:
            reply = op.FTP_OP((seq + 1) & 0xFFFF, session, op.OP_Ack, 0, opcode, 0, 0, None)
        else:
            err = ERR_FILE_NOT_FOUND if opcode in _NAMED else ERR_INVALID_SESSION if opcode in _IN_SESSION \
                else ERR_UNKNOWN_COMMAND
            reply = op.FTP_OP((seq + 1) & 0xFFFF, session, op.OP_Nack, 1, opcode, 0, 0, bytearray([err]))
        data = bytes(reply.pack())
        data += bytes(251 - len(data))
        return Reply([Send(MAV.MAVLink_file_transfer_protocol_message(0, peer.sysid, peer.compid, data), peer.link)])
