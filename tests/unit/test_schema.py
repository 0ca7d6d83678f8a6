"""The one YAML loader (autopilot/schema.py): each way a file can be wrong gives one line naming
the file, the dotted key, what was expected and what was given."""

from typing import Literal

import pytest

from autopilot.config import ConfigError
from autopilot.schema import Section, convert, number


class Inner(Section):
    host: str
    rate_hz: number(0.1, 50.0, unit="Hz") = 4.0


class Outer(Section):
    KEY_NOUN = "section"

    inner: Inner | None = None
    mode: Literal["a", "b"] = "a"
    gain: number(0.0) = 1.0
    count: number(1, 9, integer=True) = 1
    windows: list[tuple[number(), number(0.0)]] = []


@pytest.mark.parametrize(
    "tree, says",
    [
        ({"inner": {"host": "h", "rate_hz": 100}}, "f.yaml: inner.rate_hz: 100 is outside [0.1, 50] Hz"),
        ({"inner": {"host": "h", "rate_hz": "x"}}, "f.yaml: inner.rate_hz: expected a number in [0.1, 50], got 'x'"),
        ({"inner": {"host": "h", "rate_hz": True}}, "inner.rate_hz: expected a number in [0.1, 50], got True"),
        ({"inner": {"rate_hz": 1}}, "f.yaml: inner.host: expected a string (none given)"),
        ({"inner": {"host": "h", "rte_hz": 1}}, "f.yaml: inner: unknown key 'rte_hz' (known: host, rate_hz)"),
        ({"colour": 1}, "f.yaml: top level: unknown section 'colour' (known: inner, mode, gain, count, windows)"),
        ({"mode": "c"}, "f.yaml: mode: expected one of a, b, got 'c'"),
        ({"gain": -1}, "f.yaml: gain: must be >= 0, got -1"),
        ({"gain": float("nan")}, "f.yaml: gain: "),
        ({"count": 2.5}, "f.yaml: count: expected an integer in [1, 9], got 2.5"),
        ({"windows": [[1, -2]]}, "f.yaml: windows[0][1]: must be >= 0, got -2"),
        ({"windows": [[1]]}, "f.yaml: windows[0]: expected a list of length 2"),
        ({1: 2}, "f.yaml: top level: keys must be names (strings)"),
        # a key with a newline (hypothesis found it): named, escaped, still one line
        ({"inner": {"host": "h", "a\nb": 1}}, "f.yaml: inner: unknown key 'a\\nb' (known: host, rate_hz)"),
        ({"inner": {"host": "h\n"}, "gain": "x\ty"}, "f.yaml: gain: expected a number >= 0, got 'x\\ty'"),
        ([1, 2], "f.yaml: top level: expected a mapping, got [1, 2]"),
    ],
)
def test_each_fault_is_one_line_naming_the_key_and_what_was_given(tree, says):
    with pytest.raises(ConfigError) as e:
        convert(tree, Outer, "f.yaml")
    assert says in str(e.value) and "\n" not in str(e.value)


def test_a_non_finite_number_is_refused_even_where_any_number_goes():
    class Free(Section):
        x: number() = 0.0

    for bad in (float("inf"), float("-inf"), float("nan")):
        with pytest.raises(ConfigError, match="s: sec.x: expected a finite number"):
            convert({"x": bad}, Free, "s", "sec.")


def test_a_good_tree_converts_with_its_defaults_and_ints_as_floats():
    out = convert({"inner": {"host": "10.0.0.2", "rate_hz": 5}, "windows": [[0, 1]]}, Outer, "f.yaml")
    assert out.inner == Inner(host="10.0.0.2", rate_hz=5.0) and isinstance(out.inner.rate_hz, float)
    assert out.mode == "a" and out.gain == 1.0 and out.windows == [(0.0, 1.0)]
    assert convert(None, Outer, "f.yaml") == Outer()  # an empty file: every default
