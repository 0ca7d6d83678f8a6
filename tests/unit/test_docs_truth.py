"""What README, docs/ and config/ tell a user is true: each `--flag` after `uuv-autopilot`,
`uuv-sitl`, `uuv-sim` or `python bench/X.py` is an option of that program (its own argparse
parser, what `--help` prints); a usage synopsis lists them all; Python blocks compile; YAML
blocks and shipped config files load through the real loaders; parameter names exist. A renamed
or dropped option fails here, not for a user at sea."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FLAG = re.compile(r"--[a-z][a-z0-9-]*(?![\w-])")


def _parsers():
    from autopilot.runtime.cli import build_parser as autopilot
    from sitl.cli.uuv_identify import build_parser as identify
    from sitl.cli.uuv_sim import build_parser as sim
    from sitl.cli.uuv_sitl import build_parser as sitl
    from sitl.cli.uuv_tune import build_parser as tune

    return {
        "uuv-autopilot": autopilot(),
        "uuv-sitl": sitl(),
        "uuv-sim": sim(),
        "uuv-identify": identify(),
        "uuv-tune": tune(),
    }


def _mentions(text: str):
    """(program, the rest of its line or code span) for each mention of a program as a command."""
    for span in re.findall(r"`([^`\n]+)`", text) + [
        line
        for block in re.findall(r"```[a-z]*\n(.*?)```", text, re.S)
        for line in block.replace("\\\n", " ").splitlines()
    ]:
        for m in re.finditer(r"(?<![\w/.-])(?:\S*/)?(uuv-(?:autopilot|sitl|sim|identify|tune))(?=\s|$)(.*)", span):
            rest = re.split(r"\s(?:#|&&|\||;)\s?", m.group(2))[0]
            yield m.group(1), rest


def _documented():
    out = []
    for f in DOCS:
        for prog, rest in _mentions(f.read_text()):
            out += [(f.name, prog, flag) for flag in FLAG.findall(rest)]
    return out


def test_the_docs_mention_the_programs_with_flags():
    found = _documented()
    assert len(found) > 50 and {p for _, p, _ in found} == {
        "uuv-autopilot",
        "uuv-sitl",
        "uuv-sim",
        "uuv-identify",
        "uuv-tune",
    }


def test_every_documented_flag_is_an_option_of_its_program():
    parsers = _parsers()
    missing = sorted(
        {(f, prog, flag) for f, prog, flag in _documented() if flag not in parsers[prog]._option_string_actions}
    )
    assert not missing, "flags the docs give that the program does not have: " + ", ".join(
        f"{f}: {p} {flag}" for f, p, flag in missing
    )


@pytest.mark.parametrize("script", sorted((ROOT / "bench").glob("*.py")), ids=lambda p: p.name)
def test_every_documented_bench_flag_is_in_its_script(script):
    """`python bench/X.py --flag`: the script's own text defines the flag (add_argument), or
    bench/same_run.py does for a script that ends in it (--baseline)."""
    source = script.read_text()
    if "same_run.main(" in source:
        source += (ROOT / "bench" / "same_run.py").read_text()
    used = set()
    for f in DOCS:
        for m in re.finditer(rf"bench/{re.escape(script.name)}([^`\n]*)", f.read_text()):
            used |= set(FLAG.findall(re.split(r"\s(?:#|&&|\||;)\s?", m.group(1))[0]))
    missing = sorted(flag for flag in used if f'"{flag}"' not in source and f"'{flag}'" not in source)
    assert not missing, f"docs give {script.name} {', '.join(missing)}, which it does not take"


def test_every_python_block_in_the_docs_compiles():
    """A snippet a user pastes must at least be Python (the MAVSDK one used top-level `async with`)."""
    blocks = [(f.name, b) for f in DOCS for b in re.findall(r"```python\n(.*?)```", f.read_text(), re.S)]
    assert blocks
    for name, code in blocks:
        compile(code, name, "exec")


def test_a_usage_synopsis_in_the_docs_lists_every_option_its_program_has():
    """A block that opens with `uuv-X [` is that program's synopsis: all its options, none extra."""
    parsers = _parsers()
    seen = 0
    for f in DOCS:
        for block in re.findall(r"```[a-z]*\n(.*?)```", f.read_text(), re.S):
            m = re.match(r"(uuv-(?:autopilot|sitl|sim|identify|tune)) \[", block)
            if not m:
                continue
            seen += 1
            # each option once, by the name a synopsis gives it (its first: -v for -v/--verbose)
            have = {a.option_strings[0] for a in parsers[m.group(1)]._actions if a.option_strings[0] != "-h"}
            listed = set(FLAG.findall(block)) | set(re.findall(r"\[(-[a-z])\]", block))
            assert listed == have, (
                f"{f.name}: {m.group(1)} synopsis: missing {sorted(have - listed)}, extra {sorted(listed - have)}"
            )
    assert seen >= 3


def _yaml_blocks(name: str) -> list[str]:
    return re.findall(r"```yaml\n(.*?)```", (ROOT / "docs" / name).read_text(), re.S)


def test_the_vehicle_configs_in_the_docs_load_as_the_autopilot_loads_them(tmp_path):
    from autopilot.runtime.settings import load_app_config

    blocks = _yaml_blocks("vehicle.md")
    assert len(blocks) >= 3
    for k, text in enumerate(blocks):
        f = tmp_path / f"vehicle-{k}.yaml"
        f.write_text(text)
        load_app_config(f)  # raises ConfigError naming what is wrong


def test_the_scenario_nav_and_the_campaign_in_the_docs_load():
    import yaml

    from sitl.plant.sensors import nav_conditions
    from sitl.sim.campaign import load_campaign

    (nav,) = _yaml_blocks("navigation.md")
    nav_conditions(yaml.safe_load(nav)["nav"])
    (campaign,) = _yaml_blocks("campaigns.md")
    load_campaign(yaml.safe_load(campaign))


# names the docs use that look like parameters and are not ours, on purpose
NOT_PARAMETERS = {
    "FS_EKF_ACTION",  # ArduPilot Rover's, named as the model for FS_POS_ACT
    "LOG_DIR",  # a placeholder for a directory
    "FENCE_BREACHED",  # ArduPilot's ModeReason, named in the DataFlash log's MODE.Rsn
}


def test_every_parameter_the_docs_name_exists():
    """A name with one of our parameters' prefixes (FS_, LOS_, WP_, ...) is one of our parameters,
    a MAVLink name (MAV_CMD_NAV_WAYPOINT written NAV_WAYPOINT), or listed above: a renamed
    parameter cannot linger in the docs."""
    from pymavlink.dialects.v20 import ardupilotmega as mav

    from autopilot.config import SPECS

    prefixes = {n.split("_")[0] + "_" for n in SPECS}
    mavlink = (
        {v.name for e in mav.enums.values() for v in e.values()}
        | set(mav.enums)
        | {t.msgname for t in mav.mavlink_map.values()}
    )
    unknown = set()
    for f in DOCS:
        for tok in re.findall(r"\b[A-Z][A-Z0-9]*_[A-Z0-9_]+\b", f.read_text()):
            if (
                any(tok.startswith(p) for p in prefixes)
                and tok not in SPECS
                and tok not in NOT_PARAMETERS
                and tok not in mavlink
                and f"MAV_CMD_{tok}" not in mavlink
            ):
                unknown.add(f"{f.name}: {tok}")
    assert not unknown, sorted(unknown)


def test_every_shipped_config_file_loads_as_its_kind_is_loaded():
    import cantools

    from autopilot.runtime.settings import load_app_config
    from autopilot.runtime.storage import load_mission_file
    from sitl.scenarios.scenario import load_scenario
    from sitl.scenarios.vehicle import load_vehicle
    from sitl.sim.campaign import load_campaign

    cfg = ROOT / "config"
    load_app_config(cfg / "autopilot.yaml")
    for f in sorted((cfg / "scenarios").glob("*.yaml")):
        load_scenario(str(f))
    for f in sorted((cfg / "campaigns").glob("*.yaml")):
        load_campaign(f)
    for f in sorted((cfg / "missions").iterdir()):
        _home, mission = load_mission_file(f)
        assert len(mission) > 0, f.name
    for f in sorted((cfg / "vehicle").glob("*.yaml")):
        load_vehicle(str(f))
    cantools.database.load_file(str(cfg / "vesc.dbc"))
    # a script or file a header names is there
    for f in sorted(cfg.rglob("*")):
        if f.is_file() and f.suffix in (".yaml", ".plan", ".waypoints", ".service"):
            for name in re.findall(r"\b((?:bench|config|docs)/[\w./-]+\.(?:py|yaml|md|plan|dbc))", f.read_text()):
                assert (ROOT / name).exists(), f"{f.relative_to(ROOT)} names {name}, which is not there"


def test_a_default_the_docs_state_in_brackets_is_the_parameters_default():
    """The docs' way of stating a default, `NAME` (0.5 s) or NAME (default 20), holds against
    autopilot/config.py (`NAME = 0` is a setting shown, not a default, and is not checked)."""
    from autopilot.config import SPECS

    rx = re.compile(r"`?\b([A-Z][A-Z0-9]*_[A-Z0-9_]+)\b`?\s\((?:default\s*)?(-?\d+(?:\.\d+)?)(?![\d.])")
    stated, wrong = 0, []
    for f in DOCS:
        if f.name == "parameters.md":  # generated from the code
            continue
        for m in rx.finditer(f.read_text()):
            name, value = m.groups()
            if name in SPECS:
                stated += 1
                if abs(float(value) - SPECS[name].default) > 1e-9:
                    wrong.append(f"{f.name}: {m.group(0)} (default {SPECS[name].default:g})")
    assert stated >= 10 and not wrong, wrong


def test_the_another_esc_example_works_as_written(tmp_path):
    """docs/vehicle.md's other ESC: its DBC block and its YAML, the YAML's dbc path pointed at the
    block, through the autopilot's config loader and codec: a command in plain RPM, a status and a
    power frame read back, the battery monitor on its voltage."""
    import cantools

    from autopilot.runtime.settings import load_app_config
    from drivers.can_codec import ThrusterCodec

    text = (ROOT / "docs" / "vehicle.md").read_text()
    section = text.split("### Another ESC", 1)[1].split("\n## ", 1)[0]
    (dbc,) = re.findall(r"```dbc\n(.*?)```", section, re.S)
    (block,) = re.findall(r"```yaml\n(.*?)```", section, re.S)
    (tmp_path / "myesc.dbc").write_text(dbc)
    (tmp_path / "c.yaml").write_text(block.replace("/etc/uuv/myesc.dbc", "myesc.dbc"))
    cfg = load_app_config(tmp_path / "c.yaml")
    codec = ThrusterCodec.from_mapping(cfg.can, cfg.base_dir)
    assert codec.protocol.battery_monitor
    arb, data, _ = codec.encode_command("stbd", 1234.0)
    db = cantools.database.load_file(str(tmp_path / "myesc.dbc"))
    assert arb == 768 + 2 and db.decode_message("ESC_CMD", data)["RPM"] == 1234  # plain RPM, node 2
    st = db.get_message_by_name("ESC_STAT").encode({"RPM": -500, "AMPS": 2.5, "DUTY": -0.25})
    got = codec.decode_status(1024 + 1, st)
    assert (got.name, got.rpm) == ("port", -500.0)
    pw = codec.decode_power(1280 + 1, db.get_message_by_name("ESC_POWER").encode({"VOLTS": 15.2, "AMPS_IN": 3.1}))
    assert pw is not None and pw.voltage_v == pytest.approx(15.2) and pw.current_a == pytest.approx(3.1)


def test_the_speed_table_is_written_between_its_markers_in_the_results(tmp_path):
    """bench/speed_table.py --write: docs/results.md has the markers, and only what is between
    them is replaced (the page around it stays as it was)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("speed_table", ROOT / "bench" / "speed_table.py")
    speed_table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(speed_table)
    results = (ROOT / "docs" / "results.md").read_text()
    assert results.count(speed_table.BEGIN) == 1 and results.count(speed_table.END) == 1
    page = tmp_path / "results.md"
    page.write_text(f"before\n{speed_table.BEGIN}\nold table\n{speed_table.END}\nafter\n")
    speed_table.write("| new | table |\n", page)
    assert page.read_text() == f"before\n{speed_table.BEGIN}\n| new | table |\n{speed_table.END}\nafter\n"
    page.write_text("no markers\n")
    with pytest.raises(SystemExit, match="markers"):
        speed_table.write("x\n", page)


def test_the_speed_tables_depth_ratio_is_of_the_best_rounds_with_each_rounds_own_beside():
    """bench/speed_table.py: the depth's ratio is the best dive over the best flat case, and its
    row shows each round's own ratio (its two cases back to back): their range and median."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("speed_table", ROOT / "bench" / "speed_table.py")
    speed_table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(speed_table)
    keys = dict.fromkeys(speed_table.LOWER_BETTER, 1.0)
    rounds = [
        {**keys, "one_vehicle_real_time": 900.0, "flat_ideal_us": 0.20, "dive_ideal_us": 0.26},
        {**keys, "one_vehicle_real_time": 1000.0, "flat_ideal_us": 0.25, "dive_ideal_us": 0.24},
    ]
    best = speed_table.best(rounds)
    assert best["depth_ideal_ratio"] == pytest.approx(0.24 / 0.20)
    assert best["depth_ideal_rounds"] == pytest.approx([1.3, 0.96])
    assert best["one_vehicle_real_time"] == 1000.0
    row = [r for r in speed_table.rows(best, None, None, 10) if r[0].endswith("ideal nav") and "depths" in r[0]]
    assert row[0][1] == "1.20x (rounds 0.96-1.30x, median 1.13x)" and row[0][3].endswith("not met")
