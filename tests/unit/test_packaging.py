"""The wheel carries every shipped config file, so an installed package finds them too."""

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_wheel_contains_every_config_file(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (wheel,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {
        f"uuv_config/{p.relative_to(ROOT / 'config').as_posix()}"
        for p in (ROOT / "config").rglob("*")
        if p.is_file() and p.suffix in (".yaml", ".dbc", ".plan", ".waypoints")
    }
    assert shipped and shipped <= names, sorted(shipped - names)
    assert "autopilot/core/pilot.py" in names and "sitl/plant/model.py" in names
