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


def test_no_two_instances_share_a_port():
    """Instances side by side (the e2e tests run 30 of them): every UDP port and every TCP port of
    every instance is its own. (The nav port was 14660+10N, instance N+11's GCS port: that
    instance's ATTITUDE reached this one's nav link and was taken for its AHRS.)"""
    from sitl.cli.uuv_sitl import ports
    from sitl.devices.server import can_bus_for_instance, sensor_ports_for_instance

    udp, tcp = [], []
    for n in range(100):
        p, s = ports(n), sensor_ports_for_instance(n)
        udp += [p["udp"], p["nav"], s.gps_port, can_bus_for_instance(n)[2]["port"]]
        tcp += [p["tcp"], s.dvl_port, s.ugps_port]
    assert len(set(udp)) == len(udp) and len(set(tcp)) == len(tcp)
