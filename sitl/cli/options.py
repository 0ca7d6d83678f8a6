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
