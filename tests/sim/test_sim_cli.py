"""uuv-sim end to end: table, JSON, CSV logs with sidecars, plots, Monte Carlo, errors."""

import csv
import json

import pytest
import yaml

from sitl.cli.uuv_sim import main
from sitl.sim.closed_loop import LOG_COLUMNS

SHORT = {
    "name": "short",
    "path": [[5, 0], [20, 10]],
    "speed_ms": 1.0,
    "max_time_s": 120,
    "environment": {"current": {"speed_ms": 0.3, "direction_deg": 90}},
}


@pytest.fixture
def scenario_file(tmp_path):
    f = tmp_path / "short.yaml"
    f.write_text(yaml.safe_dump(SHORT))
    return str(f)


def test_json_logs_and_plots(tmp_path, scenario_file, capsys):
    out = tmp_path / "res.json"
    rc = main(
        [
            "--scenario",
            scenario_file,
            "--controller",
            "ds-adrc",
            "--controller",
            "pid",
            "--json",
            str(out),
            "--log",
            str(tmp_path / "logs"),
            "--plot",
            str(tmp_path / "plots"),
        ]
    )
    assert rc == 0
    table = capsys.readouterr().out
    assert "xtrack steady (m)" in table and "ds-adrc (los)" in table and "pid (los)" in table
    runs = json.loads(out.read_text())["runs"]
    assert [r["controller"] for r in runs] == ["ds-adrc", "pid"]
    keys = {
        "scenario",
        "controller",
        "guidance",
        "mission_complete",
        "duration_s",
        "wall_s",
        "xtrack_rms_m",
        "xtrack_max_m",
        "xtrack_ss_m",
        "settle_s",
        "tau_u_overshoot",
        "tau_r_overshoot_nm",
        "saturation_fraction",
        "nav",
        "reversals_per_min",
        "reversals_per_min_port",
        "reversals_per_min_stbd",
        "thrust_step_rms_n",
    }
    assert keys <= set(runs[0])
    assert runs[0]["mission_complete"] is True and len(runs[0]["settle_s"]) == 1
    csv_file = tmp_path / "logs" / "short_ds-adrc_los.csv"
    with csv_file.open() as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == LOG_COLUMNS
    assert len(rows) - 1 == pytest.approx(runs[0]["duration_s"] / 0.02, abs=2)
    t = [float(r[0]) for r in rows[1:4]]
    assert t == pytest.approx([0.0, 0.02, 0.04])
    side = yaml.safe_load((tmp_path / "logs" / "short_ds-adrc_los.scenario.yaml").read_text())
    assert side["scenario"]["environment"]["current"][0]["speed_ms"] == 0.3
    assert side["scenario"]["start"]["x_m"] == 0.0
    assert "reversals/min port" in table and runs[0]["nav"] == "ideal"
    for name in ("path", "xtrack", "force", "moment", "thrust"):
        png = tmp_path / "plots" / f"short_{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_json_to_stdout_and_guidance_choice(scenario_file, capsys):
    assert (
        main(["--scenario", scenario_file, "--controller", "ds-adrc", "--guidance", "alos", "--quiet", "--json", "-"])
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["runs"][0]["guidance"] == "alos"


def test_monte_carlo_json(scenario_file, capsys):
    assert (
        main(["--scenario", scenario_file, "--controller", "ds-adrc", "--monte-carlo", "6", "--quiet", "--json", "-"])
        == 0
    )
    row = json.loads(capsys.readouterr().out)["monte_carlo"][0]
    assert row["n"] == 6 and row["complete_fraction"] == 1.0 and row["xtrack_ss_p95_m"] >= row["xtrack_ss_p50_m"]
    assert row["nav"].startswith("drawn") and row["reversals_per_min_p95"] >= row["reversals_per_min_p50"] >= 0.0


def test_nav_preset_and_file(tmp_path, scenario_file, capsys):
    assert main(["--scenario", scenario_file, "--controller", "ds-adrc", "--nav", "dvl", "--quiet", "--json", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["runs"][0]["nav"] == "dvl"
    f = tmp_path / "nav.yaml"
    f.write_text("nav: {preset: ins, velocity_rate_hz: 10, name: ten}\n")
    assert (
        main(["--scenario", scenario_file, "--controller", "ds-adrc", "--nav", str(f), "--quiet", "--json", "-"]) == 0
    )
    assert json.loads(capsys.readouterr().out)["runs"][0]["nav"] == "ten"
    assert (
        main(
            [
                "--scenario",
                scenario_file,
                "--controller",
                "ds-adrc",
                "--nav",
                "dvl",
                "--nav-set",
                "velocity_rate_hz=8",
                "--nav-set",
                "bottom_lock_lost=[[20, 5]]",
                "--quiet",
                "--json",
                "-",
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["runs"][0]["nav"] == "dvl+"
    assert main(["--scenario", scenario_file, "--nav-set", "velocity_rate_hz=fast", "--quiet"]) == 2
    assert "velocity_rate_hz" in capsys.readouterr().err
    f.write_text("nav: {velocity_latency_s: -1}\n")
    assert main(["--scenario", scenario_file, "--nav", str(f), "--quiet"]) == 2
    assert "nav.velocity_latency_s" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--param", "LOS_DELTA=0"], "LOS_DELTA"),
        (["--param", "NOPE=1"], "NOPE"),
        (["--scenario", "nowhere"], "unknown scenario"),
        (["--nav", "fog"], "--nav fog"),
    ],
)
def test_bad_input_is_one_clear_line(args, needle, capsys):
    assert main(args + ["--quiet"]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_config_file_overrides(tmp_path, scenario_file, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("guidance:\n  lookahead_m: nine\n")
    assert main(["--scenario", scenario_file, "--config", str(cfg), "--quiet"]) == 2
    assert "guidance.lookahead_m" in capsys.readouterr().err


def test_json_to_stdout_keeps_the_table_off_stdout(scenario_file, capsys):
    assert main(["--scenario", scenario_file, "--controller", "ds-adrc", "--json", "-"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["runs"][0]["controller"] == "ds-adrc"  # stdout is the JSON alone
    assert "xtrack steady (m)" in err


@pytest.mark.parametrize("count", ["0", "-3"])
def test_a_bad_vehicle_count_is_refused(scenario_file, count, capsys):
    assert main(["--scenario", scenario_file, "--monte-carlo", count]) == 2
    out, err = capsys.readouterr()
    assert "--monte-carlo" in err and "Traceback" not in err and out == ""


@pytest.mark.parametrize("option,leaf", [("--plot", "plots"), ("--log", "logs"), ("--json", "x.json")])
def test_unwritable_outputs_are_refused_before_any_simulation(tmp_path, scenario_file, option, leaf, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    assert main(["--scenario", scenario_file, option, str(blocker / leaf)]) == 2
    out, err = capsys.readouterr()
    assert option in err and "Traceback" not in err
    assert "xtrack" not in out  # refused before the runs, not after
