"""Suite-wide: each test's marker from its folder, the slow folders first, the machine to itself
for a test marked ``alone``, and hypothesis's example database outside the checkout (a test run
leaves the source tree as git left it)."""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import tempfile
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
    "e2e/test_sitl_wall_clock.py",  # alone: first, so the other worker waits for it once, at the start
    "e2e/test_sitl_sysid.py",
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


# A test marked `alone` measures on the wall clock what a vehicle's computer gives the autopilot
# (sample ages, thruster reversals): beside the other worker's SITL flights it measured the test
# machine's load instead. While it runs no other test does: it takes the machine's lock
# exclusively, every other test takes it shared, and a gate lock makes the exclusive request
# wait only for the tests already running (flock alone would let shared ones starve it). The
# locks live in a directory the controlling process makes; the workers inherit its path.
_LOCKS = "UUV_TEST_LOCKS"


def pytest_configure(config):
    if _LOCKS not in os.environ:
        config._uuv_locks = os.environ[_LOCKS] = tempfile.mkdtemp(prefix="uuv-tests-")


def pytest_unconfigure(config):
    made = getattr(config, "_uuv_locks", None)
    if made is not None:
        shutil.rmtree(made, ignore_errors=True)
        os.environ.pop(_LOCKS, None)


@contextlib.contextmanager
def _share_of_the_machine(alone: bool):
    d = Path(os.environ[_LOCKS])
    with open(d / "gate", "a") as gate, open(d / "machine", "a") as machine:
        fcntl.flock(gate, fcntl.LOCK_EX)
        try:
            fcntl.flock(machine, fcntl.LOCK_EX if alone else fcntl.LOCK_SH)
        finally:
            if not alone:
                fcntl.flock(gate, fcntl.LOCK_UN)
        try:
            yield
        finally:
            fcntl.flock(machine, fcntl.LOCK_UN)
            fcntl.flock(gate, fcntl.LOCK_UN)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Setup, call and teardown (a module's fixtures too) under the machine's lock."""
    with _share_of_the_machine(item.get_closest_marker("alone") is not None):
        return (yield)
