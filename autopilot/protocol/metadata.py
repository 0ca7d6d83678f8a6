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

MAVProxy reads ArduPilot's parameter XML instead (apm.pdef.xml, for ``param help``, ``param
apropos``, ``param check``; MAVProxy/modules/lib/param_help.py): :func:`parameter_xml` writes the
table in that form, shipped as config/mavproxy/uuv-autopilot.xml (``param set_xml_filepath FILE``).
"""

from __future__ import annotations

import functools
import json
import re
import xml.etree.ElementTree as ET
import zlib

from autopilot.config import PARAMS, ParamSpec
from autopilot.core.vehicle.arming import LABELS

COMP_METADATA_TYPE_PARAMETER = 1
GENERAL_PATH = "@META/general.json"
PARAMETER_PATH = "@META/parameter.json"


def uri(path: str) -> str:
    return f"mftp://{path}"


def _long_description(s: ParamSpec) -> str:
    return f"{s.description}. YAML: {s.path}." + (" Cannot change while armed." if s.disarmed_only else "")


@functools.cache
def parameter_json() -> bytes:
    out = []
    for s in PARAMS:
        p = {
            "name": s.name,
            "type": "Int32" if s.integer else "Float",
            "shortDesc": s.description,
            "longDesc": _long_description(s),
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


VEHICLE_GROUP = "pilot"  # the YAML section whose parameters are the vehicle's own in the XML


def _human_name(description: str) -> str:
    """A parameter's short title: its description up to the first aside."""
    return re.split(r" \(|: |; |, ", description, maxsplit=1)[0]


# a bitmask parameter's bits (ArduPilot's "Bitmask" field: bit:name), from the bits' own home
BITMASKS = {"ARMING_CHECK": tuple((c.value.bit_length() - 1, label) for c, label in LABELS.items())}


def parameter_xml() -> bytes:
    """Every parameter in ArduPilot's parameter-documentation XML as MAVProxy reads it: the
    ``pilot.*`` parameters under ``vehicles`` (named ``UUV:NAME``), each other YAML section a
    library under ``libraries``; each parameter's humanName, documentation (its description,
    YAML path, and whether it is disarmed only), Range, Units and, for an enumerated one, its
    values (MAVProxy needs both groups present: it walks ``tree.vehicles.parameters.param`` and
    every ``tree.libraries.parameters``)."""
    root = ET.Element("paramfile")
    vehicles, libraries = ET.SubElement(root, "vehicles"), ET.SubElement(root, "libraries")
    groups: dict[str, ET.Element] = {}
    for s in PARAMS:
        group = s.path.split(".", 1)[0]
        if group not in groups:
            parent = vehicles if group == VEHICLE_GROUP else libraries
            groups[group] = ET.SubElement(parent, "parameters", name="UUV" if group == VEHICLE_GROUP else group)
        name = f"UUV:{s.name}" if group == VEHICLE_GROUP else s.name
        p = ET.SubElement(
            groups[group], "param", humanName=_human_name(s.description), name=name, documentation=_long_description(s)
        )
        p.set("user", "Standard")
        ET.SubElement(p, "field", name="Range").text = f"{s.min:.12g} {s.max:.12g}"
        if s.name in BITMASKS:
            ET.SubElement(p, "field", name="Bitmask").text = ",".join(f"{b}:{n}" for b, n in BITMASKS[s.name])
        if s.unit:
            ET.SubElement(p, "field", name="Units").text = s.unit
        if s.choices:
            values = ET.SubElement(p, "values")
            for i, c in enumerate(s.choices):
                ET.SubElement(values, "value", code=str(i)).text = c
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


FILES = {GENERAL_PATH: general_json, PARAMETER_PATH: parameter_json}

if __name__ == "__main__":  # python -m autopilot.protocol.metadata > config/mavproxy/uuv-autopilot.xml
    import sys

    sys.stdout.buffer.write(parameter_xml())
