"""``uuv-tune`` end to end, as a user runs it: two worker processes flying the candidates as
lanes of one chunk each, the depth tuning in a process beside them, the files written."""

import json
import re
import subprocess
import sys

import pytest
import yaml

from autopilot.config import LANE_PARAMS
from tests.sim.test_campaign import SHORT


def test_uuv_tune_flies_the_candidates_as_lanes_of_a_chunk_a_worker_and_writes_both_planes(tmp_path):
    scenario = tmp_path / "short.yaml"
    scenario.write_text(yaml.safe_dump(SHORT))
    parm, camp = tmp_path / "tuned.parm", tmp_path / "camp"
    cmd = [sys.executable, "-m", "sitl.cli.uuv_tune", "survey-pod", "--scenario", str(scenario), "--runs", "50"]
    r = subprocess.run(
        [*cmd, "--workers", "2", "--mavproxy", str(parm), "--campaign-dir", str(camp)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode in (0, 1), r.stderr  # 1: no candidate kept the thrusters' limits on this short path
    assert "25 candidates x 2 runs" in r.stdout and "the depth loop on survey-pod" in r.stdout
    chunks = sorted(p.name for p in (camp / "chunks").glob("*.npz"))
    assert len(chunks) == 2 and all("__gall__" in name for name in chunks), chunks  # 50 lanes, 2 chunks
    chosen = int(re.search(r"chosen #(\d+)", r.stdout).group(1))
    row = json.loads((camp / "summary.json").read_text())["summary"][chosen]
    written = dict(line.split() for line in parm.read_text().splitlines() if not line.startswith("#"))
    point = {k: row[k] for k in LANE_PARAMS if k in row}  # the chosen candidate's gains, as flown
    assert point and all(float(written[k]) == pytest.approx(v) for k, v in point.items()), (point, written)
    assert "ADZ_B0" in written  # and the depth loop's, tuned beside the campaign
