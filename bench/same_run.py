"""A bench's figures beside a baseline's, measured in the same run.

  python bench/bench_X.py [its own options] [--baseline REV|CHECKOUT] [--baseline-rounds N]

These machines are shared: absolute times move by 2x from day to day, a ratio taken within one
run holds. With ``--baseline`` the bench runs N rounds (default 1); each round runs this bench
file in a fresh process on this tree's code, then in another on the baseline's, and the figures
each recorded are kept, the best of the rounds. Printed: this tree's own report (its first round),
then every figure beside the baseline's and the ratio (> 1: this tree is better, faster or
smaller). REV is a git revision of this repository, unpacked once (``git archive``) into
``$XDG_CACHE_HOME/uuv-autopilot/baselines/<commit>`` and kept there, so its compiled kernels are
cached as this tree's are; CHECKOUT is the path of another checkout. Without ``--baseline`` the
bench runs once, here, and says "baseline not given".

The bench file is this tree's in both processes; the project's packages (autopilot, sitl,
drivers, config) are the code's under test, for the bench's child processes too (PYTHONPATH;
each process runs in its code's root directory, where a child's ``python -m`` looks first).

A bench imports this module before the project and calls :func:`use_code` (the code under test
first on sys.path), records each figure it reports with :func:`figure`, takes its options from
the ``argv`` it is given, and ends with ``same_run.main(run)``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tarfile
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]  # this tree (the bench files' own)
_CODE = "UUV_BENCH_CODE"  # env: the checkout whose packages a probe process runs
_FIGURES = "UUV_BENCH_FIGURES"  # env: where a probe process writes its figures (JSON)
# a lane batch's warm-up before timing (s): kernels loaded or compiled, and long enough that the
# depth sensor's second sample has arrived (10 Hz, 50 ms late: at 0.15 s), so the depth observer's
# first catch-up has loaded its kernel, which no flat case with ideal nav runs (~11 ms, once a process)
WARM_S = 0.3


@dataclass
class Figure:
    name: str
    value: float
    unit: str
    better: str = "lower"  # "lower" (a time, a size) or "higher" (a rate)
    target: float | None = None  # the bench's own target, in ``unit`` (met: at or on the better side)

    def ratio(self, base: float) -> float:
        """How many times better this figure is than ``base`` (> 1: better)."""
        num, den = (base, self.value) if self.better == "lower" else (self.value, base)
        return num / den if den else math.inf if num else 1.0

    def best(self, other: Figure) -> Figure:
        """The better of two measurements of this figure."""
        if self.better == "lower":
            return other if other.value < self.value else self
        return other if other.value > self.value else self


_recorded: list[Figure] = []


def figure(name: str, value: float, unit: str, better: str = "lower", target: float | None = None) -> float:
    """Record one figure this bench reports (``better``: "lower" or "higher"); returns ``value``."""
    if better not in ("lower", "higher"):
        raise ValueError(f"figure {name!r}: better must be 'lower' or 'higher', not {better!r}")
    if any(f.name == name for f in _recorded):  # (the baseline's figure is found by its name)
        raise ValueError(f"figure {name!r} recorded twice")
    _recorded.append(Figure(name, float(value), unit, better, target))
    return value


def use_code(root: Path | None = None) -> Path:
    """The code under test first on sys.path: ``root``, or this tree, or in a baseline's probe the
    baseline checkout, then also first on the child processes' PYTHONPATH, and an editable
    install's finder of this tree removed (else it would hand out this tree's modules). Returns
    its root."""
    root = Path(root or os.environ.get(_CODE) or ROOT).resolve()
    sys.path.insert(0, str(root))
    if root != ROOT:  # (this tree's own run leaves the environment as it was)
        sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in type(f).__name__.lower()]
        os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(root), os.environ.get("PYTHONPATH")) if p)
    return root


def checkout(spec: str, repo: Path = ROOT) -> Path:
    """The baseline's root: ``spec`` if it is a directory, else the revision ``spec`` of ``repo``
    unpacked into the user's cache (once; a later run finds it there)."""
    path = Path(spec).expanduser()
    if path.is_dir():
        return path.resolve()
    r = subprocess.run(
        ["git", "-C", str(repo), "rev-parse", "--verify", "--quiet", f"{spec}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        raise SystemExit(f"--baseline {spec}: neither a directory nor a revision of {repo}")
    sha = r.stdout.strip()
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "uuv-autopilot" / "baselines"
    dest = cache / sha
    if (dest / ".unpacked").exists():
        return dest
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=cache, prefix=f".{sha[:12]}-") as tmp:
        archive = subprocess.Popen(["git", "-C", str(repo), "archive", "--format=tar", sha], stdout=subprocess.PIPE)
        with tarfile.open(fileobj=archive.stdout, mode="r|") as tar:
            tar.extractall(tmp, filter="data")
        if archive.wait() != 0:
            raise SystemExit(f"--baseline {spec}: git archive {sha} failed")
        (Path(tmp) / ".unpacked").write_text(f"{sha}\n")
        try:
            os.rename(tmp, dest)  # (another run may have unpacked it meanwhile: keep that one)
        except OSError:
            if not (dest / ".unpacked").exists():
                raise
        else:
            os.mkdir(tmp)  # for TemporaryDirectory's clean-up
    return dest


def _probe(bench: Path, argv: list[str], code: Path, echo: bool) -> dict[str, Figure]:
    """Run ``bench`` with ``argv`` in a fresh process on ``code``'s packages: its figures by name."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "figures.json"
        env = {**os.environ, _CODE: str(code), _FIGURES: str(out)}
        pipe = subprocess.PIPE
        cmd = [sys.executable, str(bench), *argv]
        # (in the code's root: a child's ``python -m`` or ``-c`` looks in its working directory first)
        r = subprocess.run(cmd, env=env, cwd=code, stdout=None if echo else pipe, stderr=pipe, text=True)
        if not out.exists():  # (a bench may exit 1 on a missed target: its figures still count)
            tail = (r.stderr or "").strip().splitlines()[-3:]
            raise SystemExit(f"{bench.name} on {code}: failed (rc {r.returncode})" + "".join(f"\n  {t}" for t in tail))
        if echo and r.stderr:
            sys.stderr.write(r.stderr)
        return {f["name"]: Figure(**f) for f in json.loads(out.read_text())}


def _best(rounds: list[dict[str, Figure]]) -> dict[str, Figure]:
    out = dict(rounds[0])
    for r in rounds[1:]:
        for name, f in r.items():
            out[name] = out[name].best(f) if name in out else f
    return out


def report(ours: dict[str, Figure], base: dict[str, Figure], label: str, rounds: int) -> list[str]:
    """The comparison's lines: each of this tree's figures, the baseline's, the ratio, the target."""
    lines = [f"beside the baseline {label}, measured in this run (best of {rounds}; ratio > 1: this tree better):"]
    width = max((len(n) for n in ours), default=0)
    for name, f in ours.items():
        b = base.get(name)
        target = ""
        if f.target is not None:
            met = f.value <= f.target if f.better == "lower" else f.value >= f.target
            op = "<=" if f.better == "lower" else ">="
            target = f"  (target {op} {f.target:g}: {'OK' if met else 'MISS'}, this host)"
        there = "baseline: not measured there" if b is None else f"baseline {b.value:.4g}  {f.ratio(b.value):.2f}x"
        lines.append(f"  {name:<{width}}  {f.value:.4g} {f.unit}  {there}{target}")
    return lines


def main(run: Callable[[list[str]], int | None], argv: list[str] | None = None) -> None:
    """A bench's entry point: ``run(argv)`` once here, or the rounds against ``--baseline``."""
    ap = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    ap.add_argument("--baseline")
    ap.add_argument("--baseline-rounds", type=int, default=1)
    opts, rest = ap.parse_known_args(sys.argv[1:] if argv is None else argv)
    out = os.environ.pop(_FIGURES, None)  # (a child process running this bench file again is no probe)
    if out or opts.baseline is None:
        rc = run(rest) or 0
        if out:
            code = Path(os.environ.get(_CODE) or ROOT).resolve()
            loaded = sys.modules.get("autopilot")
            if loaded is not None and not str(Path(loaded.__file__).resolve()).startswith(str(code)):
                raise SystemExit(f"ran {loaded.__file__}, not the code under test in {code}")
            Path(out).write_text(json.dumps([asdict(f) for f in _recorded]))
        elif rc == 0 and "-h" not in rest and "--help" not in rest:
            print("baseline not given (--baseline REV or CHECKOUT: every figure beside it, measured in this run)")
        raise SystemExit(rc)
    if opts.baseline_rounds < 1:
        raise SystemExit("--baseline-rounds: at least 1")
    base_root = checkout(opts.baseline)
    bench = Path(sys.argv[0]).resolve()
    ours, base = [], []
    for k in range(opts.baseline_rounds):
        ours.append(_probe(bench, rest, ROOT, echo=k == 0))
        base.append(_probe(bench, rest, base_root, echo=False))
    print("\n".join(report(_best(ours), _best(base), opts.baseline, opts.baseline_rounds)))
