"""Component metadata (https://mavlink.io/en/services/component_information.html): what a
ground station needs to show this vehicle's parameters, generated from the one parameter table.

QGroundControl asks every autopilot for COMPONENT_METADATA (#397) when it connects
(ComponentInformationManager), downloads the general metadata file it names over MAVLink FTP and
from it the parameter metadata; a parameter file it parsed replaces its built-in (for an
ArduPilot: ArduPilot Rover's XML) for every parameter of the vehicle (CompInfoParam: _noJsonMetadata
false). The schemas as QGC reads them (CompInfoGeneral.cc, CompInfoParam.cc, FactMetaData.cc):

- general: ``{"version": 1, "metadataTypes": [{"type": 1, "uri": "mftp://...", "fileCrc": n}]}``
  (type 1 = COMP_METADATA_TYPE_PARAMETER; fileCrc is QGC's cache key);
- parameters: ``{"version": 1, "parameters": [{"name", "type" ("Float", "Int32"), "shortDesc",
  "longDesc", "units", "default", "min", "max", "group", "values": [{"value", "description"}]}]}``.

The files are served by protocol.ftp at ``@META/...``; QGC's FTPManager takes what follows
"mftp://" with the slash before it kept.
"""

from __future__ import annotations

import functools
import json
import zlib

from autopilot.config import PARAMS

COMP_METADATA_TYPE_PARAMETER = 1
GENERAL_PATH = "@META/general.json"
PARAMETER_PATH = "@META/parameter.json"


def uri(path: str) -> str:
    return f"mftp://{path}"


@functools.cache
def parameter_json() -> bytes:
    out = []
    for s in PARAMS:
        p = {
            "name": s.name,
            "type": "Int32" if s.integer else "Float",
            "shortDesc": s.description,
            "longDesc": f"{s.description}. YAML: {s.path}.",
            "default": s.default,
            "min": s.min,
            "max": s.max,
            "group": s.path.split(".", 1)[0],
        }
        if s.unit:
            p["units"] = s.unit
        if s.choices:
            p["values"] = [{"value": i, "description": c} for i, c in enumerate(s.choices)]
        out.append(p)
    return json.dumps({"version": 1, "parameters": out}, indent=1).encode()


@functools.cache
def general_json() -> bytes:
    return json.dumps(
        {
            "version": 1,
            "metadataTypes": [
                {"type": COMP_METADATA_TYPE_PARAMETER, "uri": uri(PARAMETER_PATH), "fileCrc": crc(parameter_json())},
            ],
        },
        indent=1,
    ).encode()


def crc(data: bytes) -> int:
    """CRC-32 (zlib's): the file's identity for a GCS's cache."""
    return zlib.crc32(data) & 0xFFFFFFFF


FILES = {GENERAL_PATH: general_json, PARAMETER_PATH: parameter_json}
