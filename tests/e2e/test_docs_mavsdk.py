"""The MAVSDK example in docs/sitl.md, run as the script a user would save, against uuv-sitl.

The block is taken from the page itself, so an edit that breaks it (an API renamed, a call that
the vehicle refuses, a mission that never finishes) fails here. The one thing changed is the
UDP port: the page's 14550 would collide with other tests and a ground station on this machine.
"""

from __future__ import annotations

import csv
import re
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, __file__.rsplit("/", 2)[0] + "/runtime")
from helpers import free_port, stop  # noqa: E402

pytest.importorskip("mavsdk.asyncio", reason="MAVSDK not installed (pip install -e '.[test]')")

ROOT = Path(__file__).resolve().parents[2]
INSTANCE = 37
DOC_URL = "udpin://127.0.0.1:14550"


def docs_snippet() -> str:
    text = (ROOT / "docs" / "sitl.md").read_text()
    section = text[text.index("## MAVSDK (Python)") :]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m, "docs/sitl.md's MAVSDK section has no python block"
    return m.group(1)


def test_the_docs_mavsdk_example_flies_against_sitl(tmp_path):
    code = docs_snippet()
    assert DOC_URL in code, "the example no longer connects where uuv-sitl sends by default"
    port = free_port()
    script = tmp_path / "mavsdk_example.py"
    script.write_text(code.replace(DOC_URL, f"udpin://127.0.0.1:{port}"))
    sitl = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--instance",
            str(INSTANCE),
            "--scenario",
            "calm",
            "--speedup",
            "10",
            "--gcs",
            f"udpout:127.0.0.1:{port}",
            "--state-dir",
            str(tmp_path / "state"),
            "--log-dir",
            str(tmp_path / "logs"),
            "--quiet",
        ],
        cwd=ROOT,
    )
    try:
        run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    finally:
        stop(sitl)
    assert run.returncode == 0, f"the docs' MAVSDK example failed:\n{run.stdout}\n{run.stderr}"
    # what the vehicle did, from its own log: every mode the example asks for, in its order
    rows = [r for f in sorted((tmp_path / "logs").glob("control_*.csv")) for r in csv.DictReader(f.open())]
    modes = [rows[0]["mode"]] + [b["mode"] for a, b in zip(rows, rows[1:]) if a["mode"] != b["mode"]]
    want = ["AUTO", "HOLD", "AUTO", "HOLD", "RTL", "GUIDED", "HOLD"]
    it = iter(modes)
    assert all(m in it for m in want), f"modes flown {modes}, expected {want} in that order"
