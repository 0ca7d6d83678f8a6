"""bench/same_run.py: a bench's figures beside a baseline's, each side in its own process on its
own code. A fake baseline checkout whose ``autopilot`` package states its figures shows the
baseline's probe ran the baseline's packages (an editable install would hand out this tree's),
its child processes too, and that the ratios point the way the figure's "better" says."""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

BENCH = f"""
import subprocess, sys
sys.path.insert(0, {str(ROOT / "bench")!r})
import same_run
same_run.use_code()
import autopilot

def run(argv):
    child = subprocess.run([sys.executable, "-c", "import autopilot; print(autopilot.__file__)"],
                           capture_output=True, text=True, check=True).stdout.strip()
    print("report of", autopilot.__file__, "argv", argv)
    same_run.figure("step", getattr(autopilot, "STEP_US", 10.0), "us", target=15)
    same_run.figure("rate", getattr(autopilot, "RATE", 300.0), "x", "higher")
    same_run.figure("child on the code under test", float(child == autopilot.__file__), "", "higher")
    if getattr(autopilot, "FAIL", False):
        raise RuntimeError("the baseline broke")
    return 0

same_run.main(run)
"""


@pytest.fixture
def bench(tmp_path):
    script = tmp_path / "bench_fake.py"
    script.write_text(BENCH)
    return script


def _base(tmp_path, body: str) -> Path:
    pkg = tmp_path / "base" / "autopilot"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(body)
    return pkg.parent


def _run(script, *args):
    env = {k: v for k, v in os.environ.items() if not k.startswith("UUV_BENCH_")}
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, env=env, timeout=120)


def test_every_figure_is_printed_beside_the_baselines_with_the_ratio_its_direction_gives(bench, tmp_path):
    base = _base(tmp_path, "STEP_US = 20.0\nRATE = 600.0\n")
    r = _run(bench, "--quick", "3", "--baseline", str(base), "--baseline-rounds", "2")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    # this tree's own report, once (the first round's); the baseline's stays in its process
    assert out.count("report of") == 1 and f"report of {ROOT / 'autopilot' / '__init__.py'}" in out
    assert "argv ['--quick', '3']" in out  # the bench's own options reach it, --baseline does not
    lines = {ln.split()[0]: ln for ln in out.splitlines() if ln.startswith("  ")}
    assert "10 us  baseline 20  2.00x" in lines["step"]  # half the time: twice as good
    assert "(target <= 15: OK, this host)" in lines["step"]
    assert "300 x  baseline 600  0.50x" in lines["rate"]  # half the rate: half as good
    assert "1   baseline 1  1.00x" in lines["child"]  # each side's child process ran its own code


def test_without_a_baseline_the_bench_runs_once_here_and_says_so(bench):
    r = _run(bench, "--quick", "1")
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("report of") == 1 and "baseline not given" in r.stdout


def test_a_baseline_that_fails_is_named_with_its_error(bench, tmp_path):
    base = _base(tmp_path, "FAIL = True\n")
    r = _run(bench, "--baseline", str(base))
    assert r.returncode != 0
    assert f"bench_fake.py on {base}: failed" in r.stderr and "the baseline broke" in r.stderr


def test_a_baseline_neither_a_directory_nor_a_revision_is_refused_by_name(bench):
    r = _run(bench, "--baseline", "no-such-rev-or-dir")
    assert r.returncode != 0 and "--baseline no-such-rev-or-dir: neither a directory nor a revision" in r.stderr


def _same_run(monkeypatch):
    spec = importlib.util.spec_from_file_location("same_run", ROOT / "bench" / "same_run.py")
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "same_run", mod)  # (its dataclass looks its module up)
    spec.loader.exec_module(mod)
    return mod


def test_a_revision_is_unpacked_once_into_the_users_cache(tmp_path, monkeypatch):
    repo = tmp_path / "repo"
    repo.mkdir()
    git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@example.invalid"]
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    (repo / "a.py").write_text("A = 1\n")
    subprocess.run([*git, "add", "a.py"], check=True)
    subprocess.run([*git, "commit", "-qm", "one"], check=True)
    (repo / "a.py").write_text("A = 2\n")
    subprocess.run([*git, "commit", "-qam", "two"], check=True)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    same_run = _same_run(monkeypatch)
    first = same_run.checkout("HEAD~1", repo)
    assert first.parent == tmp_path / "cache" / "uuv-autopilot" / "baselines"
    assert (first / "a.py").read_text() == "A = 1\n"
    (first / "a.py").write_text("kept\n")  # a second call finds it unpacked and leaves it
    assert same_run.checkout("HEAD~1", repo) == first and (first / "a.py").read_text() == "kept\n"
    assert (same_run.checkout("HEAD", repo) / "a.py").read_text() == "A = 2\n"
    assert sorted(p.name for p in first.parent.iterdir()) == sorted(  # no half-unpacked leftovers
        subprocess.run([*git, "rev-parse", "HEAD", "HEAD~1"], capture_output=True, text=True).stdout.split()
    )
