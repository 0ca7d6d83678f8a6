"""uuv-autopilot's configuration errors: one line naming the field, exit code 2, no traceback."""

import pytest

from autopilot.config import ConfigError
from autopilot.runtime.cli import main
from autopilot.runtime.settings import load_app_config


@pytest.mark.parametrize(
    "yaml_text,needle",
    [
        ("mavlink: {sysid: 300}\n", "mavlink.sysid"),
        ("mavlink: {gcs: [udp:1.2.3.4:5]}\n", "expected udpout"),
        ("origin: {lat: 95, lon: 10}\n", "origin.lat"),
        ("loop: {rate_hz: 0}\n", "loop.rate_hz"),
        ("loop: {rt_priority: 100}\n", "loop.rt_priority"),
        ("loop: {rt_priority: 2.5}\n", "loop.rt_priority"),
        ("params: {guidance: {lookahead_m: -1}}\n", "guidance.lookahead_m"),
        (
            "can: {thrusters: {port: {node: 1}, stbd: {node: 1}}}\n",
            "bad.yaml: can.thrusters.stbd.node: 1 is port's node too",
        ),
        ("cann: {}\n", "unknown section"),
        ("mavlink: [1, 2\n", "invalid YAML"),
    ],
)
def test_config_errors_name_the_field(tmp_path, capsys, yaml_text, needle):
    f = tmp_path / "bad.yaml"
    f.write_text(yaml_text)
    rc = main(
        ["--config", str(f), "--can", "virtual:t", "--state-dir", str(tmp_path / "s"), "--log-dir", str(tmp_path / "l")]
    )
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--can", "socketcan"], "INTERFACE:CHANNEL"),
        (["--gcs", "tcpin:127.0.0.1:notaport"], "not a number"),
        (["--signing-key", "abc"], "64 hex"),
        (["--mission", "/nonexistent/m.plan"], "cannot read"),
        (["--rt-priority", "-1"], "--rt-priority -1"),
    ],
)
def test_command_line_errors(tmp_path, capsys, args, needle):
    rc = main(args + ["--state-dir", str(tmp_path / "s"), "--log-dir", str(tmp_path / "l")])
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and "Traceback" not in err


def test_malformed_mission_file_names_the_line(tmp_path, capsys):
    f = tmp_path / "m.waypoints"
    f.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n1\t0\t3\t16\t0\t0\t0\n")
    rc = main(["--mission", str(f), "--can", "virtual:t", "--state-dir", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert rc == 2 and "line 3" in err and "12 fields" in err


def test_defaults_load_and_user_file_merges(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("mavlink: {sysid: 7}\nparams: {WP_RADIUS: 3}\n")
    cfg = load_app_config(f)
    assert cfg.sysid == 7 and cfg.compid == 1 and cfg.params["WP_RADIUS"] == 3.0
    assert "tcpin:127.0.0.1:5760" in cfg.gcs  # the default list survives a partial mavlink section


def test_rt_priority_puts_the_process_under_sched_fifo_or_says_why_not():
    """Run in a child: the scheduler is the process's. Either the kernel now reports SCHED_FIFO at
    that priority, or use_fifo said why not and the scheduler is what it was."""
    import os
    import subprocess
    import sys

    code = (
        "import os; from autopilot.runtime.realtime import use_fifo; before = os.sched_getscheduler(0); "
        "why = use_fifo(7); print(repr(why), before, os.sched_getscheduler(0), os.sched_getparam(0).sched_priority, "
        "os.SCHED_FIFO); print(repr(use_fifo(0)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True).stdout
    first, second = out.splitlines()
    why, before, after, prio, fifo = first.rsplit(" ", 4)
    assert second == "None"  # 0 leaves the scheduler alone and is not an error
    if why == "None":  # and a process it forks runs time-shared (SCHED_RESET_ON_FORK, in the policy's bits)
        assert int(after) == int(fifo) | os.SCHED_RESET_ON_FORK and int(prio) == 7
    else:
        assert "SCHED_FIFO" in why and int(after) == int(before)


def test_uuv_autopilot_rt_priority_runs_the_process_under_sched_fifo(tmp_path):
    """The flag reaches the running process: the kernel reports SCHED_FIFO for it, or it warned why not."""
    import os
    import signal
    import subprocess
    import sys

    from helpers import free_port

    ap = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "autopilot.runtime.cli",
            "--sim-clock",
            "--rt-priority",
            "3",
            "--can",
            "virtual:rt-test",
            "--nav",
            f"udpin:127.0.0.1:{free_port()}",
            "--gcs",
            f"udpout:127.0.0.1:{free_port()}",
            "--state-dir",
            str(tmp_path / "s"),
            "--log-dir",
            str(tmp_path / "l"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        report = [ap.stdout.readline() for _ in range(5)]  # the start-up report, after the scheduler is set
        policy, prio = os.sched_getscheduler(ap.pid), os.sched_getparam(ap.pid).sched_priority
    finally:
        ap.send_signal(signal.SIGINT)
        _, err = ap.communicate(timeout=30)
    loop_line = next(ln for ln in report if "loop 50 Hz" in ln)
    if policy & ~os.SCHED_RESET_ON_FORK == os.SCHED_FIFO:
        assert prio == 3 and "at SCHED_FIFO 3" in loop_line and policy & os.SCHED_RESET_ON_FORK
    else:
        assert "warning" in err and "SCHED_FIFO" in err and "SCHED_FIFO" not in loop_line
    assert ap.returncode == 130  # stopped by SIGINT


@pytest.mark.parametrize("name", ["paper-gains.yaml", "perfect-nav.yaml"])
def test_a_shipped_parameter_file_is_the_autopilots_config_as_its_header_says(name):
    """config/params/*.yaml name both uuv-sim's and the autopilot's --config: the autopilot takes
    their top-level parameter sections as its params, to the same values uuv-sim reads."""
    from autopilot.config import load_yaml, params_from_mapping
    from autopilot.resources import config_file

    f = config_file("params") / name
    assert "autopilot's --config" in f.read_text()
    assert load_app_config(f).params == params_from_mapping(load_yaml(f))


def test_a_section_that_is_neither_is_named_with_both_lists(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("guidanse: {lookahead_m: 4}\n")
    with pytest.raises(ConfigError, match="unknown section.s. guidanse .*or a parameter section: .*guidance"):
        load_app_config(f)


def test_parameter_sections_beside_a_params_that_is_not_a_mapping_is_an_error_not_a_crash(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("guidance: null\nparams: 1\n")  # what the loader fuzz test found
    with pytest.raises(ConfigError, match="params: expected a mapping, got 1"):
        load_app_config(f)


def test_the_banner_names_the_navigation_as_configured(tmp_path):
    """ODOMETRY from an external estimator, or the onboard estimator and the sensors it reads."""
    from autopilot.runtime.cli import report
    from autopilot.runtime.settings import load_app_config

    assert "navigation: ODOMETRY on udpin:127.0.0.1:14660" in report(load_app_config(), None)
    f = tmp_path / "s.yaml"
    f.write_text(
        "origin: {lat: 59.9, lon: 10.7}\n"
        "navigation: {source: sensors, dvl: {host: 192.168.194.95}, ugps: {url: 'http://192.168.2.94'}}\n"
    )
    line = report(load_app_config(f), None).splitlines()[2]
    assert line.startswith("  navigation: the onboard estimator on AHRS (ATTITUDE) on udpin:127.0.0.1:14660")
    assert "DVL 192.168.194.95:16171" in line and "Underwater GPS http://192.168.2.94" in line
    assert "ODOMETRY" not in line


def test_a_zero_sigma_start_without_an_origin_is_refused(tmp_path):
    """navigation.estimator.initial_sigma_m 0 says the vehicle starts at the origin: a file that
    does not give one would fly from the shipped default's, silently."""
    from autopilot.config import ConfigError
    from autopilot.runtime.settings import load_app_config

    f = tmp_path / "s.yaml"
    f.write_text("navigation: {source: sensors, dvl: {host: 192.168.194.95}}\n")
    with pytest.raises(ConfigError, match=r"s.yaml: origin: required with navigation.estimator.initial_sigma_m 0"):
        load_app_config(f)
    f.write_text("origin: {lat: 59.9, lon: 10.7}\nnavigation: {source: sensors, dvl: {host: 192.168.194.95}}\n")
    assert load_app_config(f).origin.lat_deg == 59.9
    f.write_text("navigation: {source: sensors, dvl: {host: h}, estimator: {initial_sigma_m: 1000}}\n")
    load_app_config(f)  # waits for a GPS fix: no origin claimed


def test_configuration_files_overlay_in_order_and_each_value_names_its_file(tmp_path, capsys):
    """A vehicle's configuration, then a tuned parameter file (top-level parameter sections, as
    uuv-tune --out writes them): the later file wins a value, by YAML path or MAVLink name alike;
    --show-config says which file set each; a bad value is blamed on the file that gave it."""
    from autopilot.config import ConfigError
    from autopilot.runtime.settings import load_app_config

    base, tuned, bad = tmp_path / "vehicle.yaml", tmp_path / "tuned.yaml", tmp_path / "bad.yaml"
    base.write_text("mavlink: {sysid: 3}\nparams: {LOS_DELTA: 5, WP_SPEED: 0.8}\n")
    tuned.write_text("guidance: {lookahead_m: 7}\nds_adrc: {heading: {b0: 0.02}}\n")
    bad.write_text("mavlink: {sysid: 300}\n")
    cfg = load_app_config([base, tuned])
    assert cfg.sysid == 3 and cfg.params["LOS_DELTA"] == 7 and cfg.params["WP_SPEED"] == 0.8
    assert cfg.params["ADH_B0"] == 0.02
    assert dict(cfg.set_by) == {
        "mavlink.sysid": str(base),
        "params.LOS_DELTA": str(tuned),
        "params.WP_SPEED": str(base),
        "params.ADH_B0": str(tuned),
    }
    with pytest.raises(ConfigError, match=r"bad.yaml: mavlink.sysid: 300 is outside"):
        load_app_config([base, bad])
    bad.write_text("guidance: {lookahed_m: 7}\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: params: unknown parameter 'guidance.lookahed_m'"):
        load_app_config([base, bad])
    assert main(["--config", str(base), "--config", str(tuned), "--show-config"]) == 0
    out = capsys.readouterr().out
    assert f"  params.LOS_DELTA: {tuned}" in out and f"{base} sets 2: mavlink.sysid, params.WP_SPEED" in out


def test_the_simulators_take_the_autopilots_configuration_and_overlays(tmp_path):
    """uuv-sim and uuv-identify --config: the application configuration (its params:, its other
    sections ignored) and a parameter file over it, as uuv-autopilot reads them."""
    import argparse

    from sitl.cli.uuv_sim import base_params

    app, tuned = tmp_path / "autopilot.yaml", tmp_path / "tuned.yaml"
    app.write_text("mavlink: {sysid: 2}\ncan: {interface: socketcan, channel: can0}\nparams: {MIX_ARM: 0.3}\n")
    tuned.write_text("mixer: {arm_m: 0.25}\n")
    p = base_params(argparse.Namespace(config=[str(app)], param=[]))
    assert p["MIX_ARM"] == 0.3
    assert base_params(argparse.Namespace(config=[str(app), str(tuned)], param=[]))["MIX_ARM"] == 0.25
