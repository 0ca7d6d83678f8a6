"""Parameter sets as files: this project's YAML, MAVProxy's ``param load`` and QGroundControl's
``.params``. Pure (text in, text out).

- YAML: the parameters at their YAML paths (``ds_adrc: {heading: {b0: ...}}``), what
  ``uuv-autopilot --config`` and ``uuv-sim --config`` read.
- MAVProxy (and Mission Planner) ``.parm``: ``NAME VALUE`` a line, ``#`` comments
  (pymavlink's mavparm.MAVParmDict.load reads it: ``param load FILE`` in MAVProxy).
- QGroundControl ``.params``: a ``#`` header ending ``# Vehicle-Id Component-Id Name Value Type``,
  then ``sysid<TAB>compid<TAB>NAME<TAB>VALUE<TAB>MAV_PARAM_TYPE`` (as QGC's ParameterManager
  writes and reads it; 6 INT32 for integer and enumerated parameters, 9 REAL32 otherwise, the
  types this vehicle announces in PARAM_VALUE).
"""

from __future__ import annotations

from collections.abc import Mapping

import yaml

from autopilot.config import SPECS

MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9


def _number(name: str, value: float) -> str:
    return str(int(value)) if SPECS[name].integer else f"{float(value):.9g}"


def _check(params: Mapping[str, float]) -> None:
    unknown = [n for n in params if n not in SPECS]
    if unknown:
        raise KeyError(f"not parameters of this vehicle: {', '.join(unknown)}")


def to_yaml(params: Mapping[str, float], comment: str = "") -> str:
    """``params`` (MAVLink name -> value) nested at their YAML paths."""
    _check(params)
    tree: dict = {}
    for name in sorted(params, key=lambda n: SPECS[n].path):
        *branch, leaf = SPECS[name].path.split(".")
        node = tree
        for key in branch:
            node = node.setdefault(key, {})
        v = params[name]
        node[leaf] = int(v) if SPECS[name].integer else float(v)
    head = "".join(f"# {line}\n" for line in comment.splitlines())
    return head + yaml.safe_dump(tree, sort_keys=False)


def to_mavproxy(params: Mapping[str, float], comment: str = "") -> str:
    _check(params)
    head = "".join(f"# {line}\n" for line in comment.splitlines())
    return head + "".join(f"{name} {_number(name, params[name])}\n" for name in sorted(params))


def to_qgc(params: Mapping[str, float], comment: str = "", system_id: int = 1, component_id: int = 1) -> str:
    _check(params)
    head = [
        f"# Onboard parameters for Vehicle {system_id}",
        "#",
        *(f"# {line}" for line in comment.splitlines()),
        "#",
        "# Vehicle-Id Component-Id Name Value Type",
    ]
    rows = [
        f"{system_id}\t{component_id}\t{name}\t{_number(name, params[name])}\t"
        f"{MAV_PARAM_TYPE_INT32 if SPECS[name].integer else MAV_PARAM_TYPE_REAL32}"
        for name in sorted(params)
    ]
    return "\n".join(head + rows) + "\n"
