"""Suite-wide: each test's marker from its folder, the slow folders first, and hypothesis's example
database outside the checkout (a test run leaves the source tree as git left it)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings
from hypothesis.database import DirectoryBasedExampleDatabase

_CACHE = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "uuv-autopilot"
settings.register_profile("uuv", database=DirectoryBasedExampleDatabase(str(_CACHE / "hypothesis")))
settings.load_profile("uuv")

MARKER_OF_FOLDER = {
    "unit": "unit",
    "protocol": "unit",
    "sim": "unit",
    "fuzz": "unit",
    "runtime": "loopback",
    "e2e": "e2e",
}


# the two workers (pyproject's addopts) take whole files in this order: the longest first (a
# minute or two each, measured with --durations), then the other end-to-end files, then the rest,
# so that no long file starts last and runs alone while the other worker idles
LONGEST = (
    "e2e/test_sitl_sysid.py",
    "e2e/test_sitl_wall_clock.py",
    "e2e/test_load.py",
    "e2e/test_sitl_e2e.py",
    "e2e/test_mavsdk_flight.py",
)
FIRST = (*LONGEST, "e2e", "runtime")


def pytest_collection_modifyitems(items):
    here = Path(__file__).parent
    for item in items:
        folder = Path(item.fspath).relative_to(here).parts[0]
        if folder not in MARKER_OF_FOLDER:
            raise pytest.UsageError(f"{item.nodeid}: a test lives in one of tests/{', tests/'.join(MARKER_OF_FOLDER)}")
        item.add_marker(getattr(pytest.mark, MARKER_OF_FOLDER[folder]))
    rank = {key: i for i, key in enumerate(FIRST)}

    def order(item) -> int:
        rel = Path(item.fspath).relative_to(here)
        return rank.get(rel.as_posix(), rank.get(rel.parts[0], len(FIRST)))

    items.sort(key=order)
