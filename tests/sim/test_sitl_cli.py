"""uuv-sitl's command line: bad combinations are one clear line and exit 2, before any bus opens."""

import pytest

from sitl.cli.uuv_sitl import main


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--autopilot", "--wall-clock", "--speedup", "20"], "--wall-clock"),
        (["--auto"], "--auto and --sysid need --autopilot"),
        (["--sysid"], "--auto and --sysid need --autopilot"),
        (["--autopilot", "--auto", "--sysid"], "one of them"),
        (["--speedup", "0"], "--speedup"),
        (["--can-drop", "1.5"], "--can-drop"),
        (["--esc-dead", "left", "10"], "--esc-dead left"),
        (["--nav", "fog"], "--nav fog"),
    ],
)
def test_bad_arguments_are_one_clear_line(args, needle, capsys):
    assert main(args + ["--quiet"]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
