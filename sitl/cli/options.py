"""Options the front ends share, declared once."""

from __future__ import annotations

import argparse


def add_nav_set(p: argparse.ArgumentParser) -> None:
    """--nav-set FIELD=VALUE: one nav field of --nav (or of the scenario's) overridden."""
    p.add_argument(
        "--nav-set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override one nav field of --nav (or of the scenario's), e.g. velocity_rate_hz=8, "
        "velocity_latency_s=0.1, bottom_lock_lost=[[100,10]] (repeatable)",
    )


def add_params(p: argparse.ArgumentParser, what: str) -> None:
    """--config FILE (repeatable) and --param NAME=VALUE: the parameters a tool starts from, read
    as uuv-autopilot reads its files (sitl.cli.uuv_sim.base_params); ``what`` says what for."""
    p.add_argument(
        "--config",
        action="append",
        metavar="FILE",
        help=f"{what}: a parameter file or the autopilot's configuration (its params:), repeatable as "
        "uuv-autopilot takes them (a later file wins)",
    )
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="one parameter over those by MAVLink name, e.g. MIX_ARM=0.25 (repeatable)",
    )
