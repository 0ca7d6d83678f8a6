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


# the two workers (pyproject's addopts) take files in this order: the end-to-end files, a minute or
# two each, first, so that no long file starts last and runs alone while the other worker idles
FIRST = ("e2e", "runtime")


def pytest_collection_modifyitems(items):
    here = Path(__file__).parent
    for item in items:
        folder = Path(item.fspath).relative_to(here).parts[0]
        if folder not in MARKER_OF_FOLDER:
            raise pytest.UsageError(f"{item.nodeid}: a test lives in one of tests/{', tests/'.join(MARKER_OF_FOLDER)}")
        item.add_marker(getattr(pytest.mark, MARKER_OF_FOLDER[folder]))
    rank = {folder: i for i, folder in enumerate(FIRST)}
    items.sort(key=lambda it: rank.get(Path(it.fspath).relative_to(here).parts[0], len(FIRST)))
