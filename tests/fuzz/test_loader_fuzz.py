"""Hypothesis: loaders fed malformed input give a clear error (their own exception type with a
message), never a traceback; the CAN status decoder takes any frame. Seeds: tests/fuzz/corpus."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from autopilot.config import PARAMS, ConfigError, params_from_mapping
from autopilot.core.mission.files import MissionFileError, load_mission_text
from autopilot.runtime.settings import load_app_config
from drivers.can_codec import CodecError, EscStatus, ThrusterCodec

CORPUS = Path(__file__).resolve().parent / "corpus"
SEEDS = sorted(p.read_text() for p in CORPUS.iterdir() if p.is_file())
CODEC = ThrusterCodec()


def mutate(text: str, data) -> str:
    if not text:
        return text
    ops = data.draw(st.lists(st.tuples(st.integers(0, len(text)), st.integers(0, 2), st.text(max_size=4)), max_size=6))
    s = text
    for pos, op, ins in ops:
        pos = min(pos, len(s))
        if op == 0:
            s = s[:pos] + ins + s[pos:]
        elif op == 1:
            s = s[:pos] + s[pos + 1 :]
        else:
            s = s[:pos] + ins + s[pos + len(ins) :]
    return s


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_mission_files_fail_cleanly(data):
    seed = data.draw(st.sampled_from(SEEDS + [""]))
    text = data.draw(st.one_of(st.just(mutate(seed, data)), st.text(max_size=300)))
    try:
        load_mission_text(text, "fuzz")
    except MissionFileError as exc:
        assert str(exc).startswith("fuzz") and len(str(exc)) < 400


yaml_leaf = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=8))
yaml_tree = st.recursive(
    yaml_leaf,
    lambda c: st.one_of(st.lists(c, max_size=3), st.dictionaries(st.text(max_size=12), c, max_size=4)),
    max_leaves=12,
)
KEYS = [
    "mavlink",
    "origin",
    "can",
    "loop",
    "manual",
    "logs",
    "state_dir",
    "params",
    "gcs",
    "nav",
    "sysid",
    "lat",
    "thrusters",
    "port",
    "node",
    "guidance",
    "lookahead_m",
    "LOS_DELTA",
    "rate_hz",
    "interface",
    "channel",
]


@st.composite
def config_docs(draw):
    tree = draw(st.dictionaries(st.sampled_from(KEYS), yaml_tree, max_size=5))
    for k in list(tree)[:2]:
        if isinstance(tree[k], dict):
            tree[k].update(draw(st.dictionaries(st.sampled_from(KEYS), yaml_tree, max_size=3)))
    return tree


@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(config_docs())
def test_app_config_fails_cleanly(tmp_path, doc):
    f = tmp_path / "c.yaml"
    f.write_text(yaml.safe_dump(doc))
    try:
        load_app_config(f)
    except ConfigError as exc:
        msg = str(exc)  # one line that says where: the file (and its field), or the link's URL
        assert "\n" not in msg and (msg.startswith(f"{f}: ") or msg.startswith("link ")), msg


@settings(max_examples=300, deadline=None)
@given(yaml_tree)
def test_params_mapping_fails_cleanly(tree):
    try:
        p = params_from_mapping(tree if isinstance(tree, dict) else {"x": tree}, source="fz")
    except ConfigError as exc:
        assert str(exc).startswith("fz") and "\n" not in str(exc), str(exc)
    else:  # accepted: every value is one its spec allows
        for s in PARAMS:
            assert s.min <= p[s.name] <= s.max and math.isfinite(p[s.name]), s.name


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(st.data())
def test_dbc_loader_fails_cleanly(tmp_path, data):
    seed = (Path(__file__).resolve().parents[2] / "config" / "vesc.dbc").read_text()
    f = tmp_path / "x.dbc"
    f.write_text(mutate(seed, data))
    try:
        ThrusterCodec.from_mapping({"dbc": str(f)})
    except ConfigError as exc:
        assert "can" in str(exc)


def test_corpus_config_is_refused_with_a_field_name(tmp_path):
    with pytest.raises(ConfigError, match=r"config_types\.yaml: (mavlink|origin|can|params)\b"):
        load_app_config(CORPUS / "config_types.yaml")


@settings(max_examples=1000, deadline=None)
@given(st.integers(0, 2**29 - 1), st.binary(max_size=64))
def test_can_status_decoder_takes_any_frame(arb, data):
    ours = arb >> 8 == 9 and arb & 0xFF in (1, 2)  # STATUS_1 of node 1 (port) or 2 (stbd)
    if ours and len(data) < 8:
        with pytest.raises(CodecError, match="bytes"):
            CODEC.decode_status(arb, data)
        return
    st_ = CODEC.decode_status(arb, data)
    if not ours:
        assert st_ is None  # any other frame on the bus is none of ours, never an error
    else:
        erpm, cur, duty = struct.unpack(">ihh", bytes(data[:8]))
        assert isinstance(st_, EscStatus) and st_.name == ("port", "stbd")[(arb & 0xFF) - 1]
        assert st_.rpm == pytest.approx(erpm / 7) and st_.current_a == pytest.approx(cur / 10)


@given(
    st.integers(-(2**31), 2**31 - 1), st.integers(-32768, 32767), st.integers(-32768, 32767), st.sampled_from([1, 2])
)
def test_can_status_of_every_value_decodes(erpm, cur, duty, node):
    s = CODEC.decode_status((9 << 8) | node, struct.pack(">ihh", erpm, cur, duty))
    assert s.rpm == pytest.approx(erpm / 7) and s.current_a == pytest.approx(cur / 10)


_LINK_CHARS = st.text(alphabet=st.sampled_from(list("/:,serialdevtyUSB0123456789ro-.x ")), max_size=30)


@settings(max_examples=2000, deadline=None)
@given(
    st.one_of(
        _LINK_CHARS,
        st.text(max_size=30),
        _LINK_CHARS.map(lambda s: "serial:" + s),
        _LINK_CHARS.map(lambda s: "/" + s),
        _LINK_CHARS.map(lambda s: "udpin:" + s),
    )
)
def test_any_link_string_is_a_link_or_a_config_error_naming_it(text):
    from autopilot.runtime.links import LinkSpec

    try:
        spec = LinkSpec.parse(text)
    except ConfigError as exc:
        assert str(exc).startswith("link ") and "\n" not in str(exc)
    else:
        assert spec.kind in ("udpout", "udpin", "tcpin", "tcp", "serial") and spec.host
