"""The one loader of every YAML file the project reads: a file's shape is a msgspec Struct.

Each file (the app config, a vehicle file, a scenario, a campaign) declares its sections as
:class:`Section` subclasses: field names are the keys, annotations the types, :func:`number`
the ranges and units, ``__post_init__`` the rules that tie fields together. :func:`convert`
turns a parsed YAML tree into that Struct or raises one ConfigError naming the file, the
dotted key, what was expected and what was given::

    my.yaml: navigation.ugps.rate_hz: expected a number in [0.1, 50] Hz, got 100

msgspec is chosen over pydantic for this: one small compiled dependency without transitive
ones, strict by default (a bool is not a number, a string is not a float), errors that carry
the path, and Structs that are frozen values. Unknown keys are errors (a typo must not be
silently ignored); every float must be finite.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, ClassVar, TypeVar

import msgspec
import msgspec.inspect as mi

from autopilot.config import ConfigError

T = TypeVar("T")


class Section(msgspec.Struct, forbid_unknown_fields=True, frozen=True, kw_only=True):
    """A mapping in a YAML file: unknown keys refused, values typed; the base of every schema."""

    KEY_NOUN: ClassVar[str] = "key"  # what a key is called in messages ("coefficient", "setting")

    def given(self) -> dict[str, Any]:
        """The fields the file gave (those not None): what overrides the defaults of the value built."""
        return {k: v for k in self.__struct_fields__ if (v := getattr(self, k)) is not None}


def number(lo: float | None = None, hi: float | None = None, unit: str = "", integer: bool = False) -> Any:
    """A number annotation in [lo, hi] (either side open when None), with its unit for messages."""
    kw = {k: v for k, v in (("ge", lo), ("le", hi)) if v is not None}
    return Annotated[int if integer else float, msgspec.Meta(**kw, extra={"unit": unit})]


def convert(tree: Any, schema: type[T], source: str, prefix: str = "") -> T:
    """``tree`` (parsed YAML) as ``schema``; ConfigError ``"{source}: {prefix}{key}: ..."`` if it is not."""
    try:
        out = msgspec.convert({} if tree is None else tree, schema, strict=True)
    except msgspec.ValidationError as exc:
        raise ConfigError(_named(source, _where_what(str(exc), tree, schema, prefix))) from None
    bad = _non_finite(out, prefix.rstrip("."))  # keys below the prefix are dotted onto it
    if bad is not None:
        raise ConfigError(_named(source, f"{bad}: expected a finite number"))
    return out


def _named(source: str, text: str) -> str:
    """One line whatever the file held: control characters (a key with a newline) escaped."""
    text = _CONTROL.sub(lambda m: repr(m[0])[1:-1], text)
    return f"{source}: {text}" if source else text


_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


_AT = re.compile(r"^(?P<what>.*?)(?: - at `(?P<key>key` in `)?\$(?P<path>[^`]*)`)?$", re.S)
_KIND = {
    "float": "a number",
    "int": "an integer",
    "str": "a string",
    "bool": "true or false",
    "object": "a mapping",
    "array": "a list",
    "null": "null",
}


def _where_what(text: str, tree: Any, schema: type, prefix: str) -> str:
    m = _AT.match(text)
    what, path = m["what"], _steps(m["path"] or "")
    where = prefix + _dotted(path)
    where = where.rstrip(".") or "top level"
    if m["key"]:
        return f"{where}: keys must be names (strings), got {_value(tree, path)!r}"
    if u := re.match(r"Object contains unknown field `(.*)`", what, re.S):
        noun, known = _known(schema, path)
        return f"{where}: unknown {noun} {u[1]!r}" + (f" (known: {', '.join(known)})" if known else "")
    if u := re.match(r"Object missing required field `(.*)`", what, re.S):
        kind = _english(f"`{_kind(_type_at(schema, [*path, u[1]]))}`")
        return f"{(prefix + _dotted([*path, u[1]])).rstrip('.')}: expected {kind} (none given)"
    got = _value(tree, path)
    t = _type_at(schema, path)
    if re.match(r"Expected `(?:float|int)` ?[<>]", what):  # a number out of its range
        return f"{where}: {_out_of_range(t, got)}"
    if what.startswith("Invalid enum value") and isinstance(lit := _unwrap(t), mi.LiteralType):
        return f"{where}: expected one of {', '.join(map(str, lit.values))}, got {got!r}"
    if not what.startswith("Expected"):  # a rule of the section's own (its __post_init__)
        return f"{where}: {what}"
    if re.match(r"Expected `(?:float|int)(?: \| null)?`, got", what) and _range(t):
        expected = f"expected {_range(t)}"
    else:
        expected = _english(what.split(", got ")[0])
    return f"{where}: {expected}" + ("" if got is _MISSING else f", got {got!r}")


def _out_of_range(t: Any, got: Any) -> str:
    unit = t.extra.get("unit", "") if isinstance(t, mi.Metadata) and t.extra else ""
    t = _unwrap(t)
    if t.ge is not None and t.le is not None:
        return f"{got:g} is outside [{t.ge:g}, {t.le:g}] {unit}".rstrip()
    return f"must be >= {t.ge:g}, got {got!r}" if t.ge is not None else f"must be <= {t.le:g}, got {got!r}"


def _english(what: str) -> str:
    s = re.sub(r"`([\w |]+)`", lambda k: " or ".join(_KIND.get(w, w) for w in k[1].split(" | ")), what)
    return s[0].lower() + s[1:] if s else s


def _steps(path: str) -> list[str | int]:
    return [int(i) if i else k for k, i in re.findall(r"\.([^.\[]+)|\[(\d+)\]", path)]


def _dotted(path: list[str | int]) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


_MISSING = object()


def _value(tree: Any, path: list[str | int]) -> Any:
    for p in path:
        try:
            tree = tree[p]
        except (KeyError, IndexError, TypeError):
            return _MISSING
    return tree


def _type_at(schema: Any, path: list[str | int]) -> Any:
    t = mi.type_info(schema) if not isinstance(schema, mi.Type) else schema
    for p in path:
        t = _unwrap(t)
        if isinstance(t, mi.UnionType):  # a number or a mapping: into the mapping
            t = next((x for x in t.types if isinstance(x, (mi.StructType, mi.ListType))), t)
        if isinstance(t, mi.StructType) and isinstance(p, str):
            t = next((f.type for f in t.fields if f.encode_name == p), None)
        elif isinstance(t, (mi.ListType, mi.VarTupleType)):
            t = t.item_type
        elif isinstance(t, mi.TupleType) and isinstance(p, int):
            t = t.item_types[p]
        elif isinstance(t, mi.DictType):
            t = t.value_type
        else:
            return None
    return t


def _unwrap(t: Any) -> Any:
    if isinstance(t, mi.Metadata):
        t = t.type
    if isinstance(t, mi.UnionType):
        inner = [x for x in t.types if not isinstance(x, mi.NoneType)]
        if len(inner) == 1:
            return _unwrap(inner[0])
    return t


def _kind(t: Any) -> str:
    t = _unwrap(t)
    return {mi.StructType: "object", mi.DictType: "object", mi.ListType: "array", mi.StrType: "str"}.get(
        type(t), "float"
    )


def _known(schema: type, path: list[str | int]) -> tuple[str, list[str]]:
    """What the keys of the section at ``path`` are called, and which there are."""
    t = _unwrap(_type_at(schema, path))
    if isinstance(t, mi.UnionType):  # a number or a mapping: the mapping's keys
        t = next((x for x in t.types if isinstance(x, mi.StructType)), t)
    if not isinstance(t, mi.StructType):
        return "key", []
    return t.cls.KEY_NOUN, [f.encode_name for f in t.fields]


def _range(t: Any) -> str | None:
    """ "a number in [lo, hi]" (or ">= lo", or nothing more) for a number type; None for others."""
    t = _unwrap(t)
    if not isinstance(t, (mi.FloatType, mi.IntType)):
        return None
    kind = "an integer" if isinstance(t, mi.IntType) else "a number"
    lo, hi = t.ge, t.le
    if lo is not None and hi is not None:
        return f"{kind} in [{lo:g}, {hi:g}]"
    return f"{kind} >= {lo:g}" if lo is not None else f"{kind} <= {hi:g}" if hi is not None else kind


def _non_finite(obj: Any, where: str) -> str | None:
    """The dotted key of the first non-finite float in a converted value, or None."""
    if isinstance(obj, float):
        return None if math.isfinite(obj) else where or "top level"
    if isinstance(obj, msgspec.Struct):
        items = ((f, getattr(obj, f)) for f in obj.__struct_fields__)
        return next((b for k, v in items if (b := _non_finite(v, f"{where}.{k}" if where else k))), None)
    if isinstance(obj, dict):
        return next((b for k, v in obj.items() if (b := _non_finite(v, f"{where}.{k}" if where else str(k)))), None)
    if isinstance(obj, (list, tuple)):
        return next((b for i, v in enumerate(obj) if (b := _non_finite(v, f"{where}[{i}]"))), None)
    return None
