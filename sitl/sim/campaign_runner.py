"""Running a campaign's chunks here, in worker processes or on a Dask cluster; keeping and summing up results.

Executors (:func:`run_campaign`): ``workers = 0`` runs the chunks in this process, ``workers = K``
in K local processes (concurrent.futures), ``dask = ADDRESS`` on an existing Dask scheduler
(distributed.Client: one machine or a cluster whose workers dask-jobqueue, dask-kubernetes or
``dask worker ADDRESS`` started; Dask re-runs the chunk of a worker that is lost). A chunk's
per-run table is written to ``OUT/chunks/KEY.npz`` as soon as it arrives, so an interrupted
campaign keeps what finished and a second run with the same OUT skips it (resume). Ctrl-C
cancels what has not started and returns what finished. Progress: a tqdm bar on a terminal
(runs done, runs/s, ETA), a plain line every few seconds elsewhere.

At the end the chunks are joined into ``OUT/runs.csv`` (``runs.parquet`` too when pyarrow is
installed), the percentile table per scenario x controller x grid point is printed and written
to ``OUT/summary.json``.
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from autopilot.config import ConfigError
from sitl.sim.campaign import Campaign, Chunk, chunks, run_chunk, scenario_label

PLAIN_EVERY_S = 5.0


@dataclass
class CampaignResult:
    campaign: Campaign
    out: Path
    done: int  # chunks with results (this run's and earlier ones')
    total: int
    skipped: int  # chunks found from an earlier run
    interrupted: bool = False
    wall_s: float = 0.0
    runs_simulated: int = 0  # by this invocation
    summary: list = field(default_factory=list)


def _save(out: Path, chunk: Chunk, table: dict) -> None:
    path = out / "chunks" / f"{chunk.key}.npz"
    tmp = path.with_name(path.name + ".partial")  # not *.npz: never taken for a result
    with open(tmp, "wb") as f:
        np.savez(f, **table)
    tmp.replace(path)  # a chunk file is whole or absent: an interrupted write is not a result


def _load(path: Path) -> dict:
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


class _Progress:
    def __init__(self, total_runs: int, already: int, quiet: bool):
        self.quiet = quiet
        self.t0 = time.monotonic()
        self.last = -math.inf
        self.done = already
        self.total = total_runs
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(
                total=total_runs, initial=already, unit="run", unit_scale=True, dynamic_ncols=True, file=sys.stderr
            )

    def add(self, runs: int) -> None:
        self.done += runs
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(runs)
            return
        now = time.monotonic()
        if now - self.last >= PLAIN_EVERY_S or self.done == self.total:
            self.last = now
            rate = (self.done) / max(now - self.t0, 1e-9)
            eta = (self.total - self.done) / rate if rate > 0 else math.inf
            print(
                f"campaign: {self.done}/{self.total} runs, {rate:.0f} runs/s, ETA {eta:.0f} s",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_campaign(
    c: Campaign,
    out: str | Path,
    workers: int = 0,
    dask: str | None = None,
    quiet: bool = False,
    on_chunk: Callable[[Chunk], None] | None = None,
) -> CampaignResult:
    """Run every chunk of ``c`` not already in ``out``; join and sum up. KeyboardInterrupt stops
    cleanly (what finished is kept; ``interrupted`` says so)."""
    out = Path(out)
    (out / "chunks").mkdir(parents=True, exist_ok=True)
    for stale in (out / "chunks").glob("*.partial"):  # a write an interruption cut short
        stale.unlink()
    (out / "campaign.json").write_text(json.dumps(c.describe(), indent=2) + "\n")
    todo, have = [], 0
    all_chunks = chunks(c)
    for ch in all_chunks:
        if (out / "chunks" / f"{ch.key}.npz").exists():
            have += 1
        else:
            todo.append(ch)
    res = CampaignResult(c, out, have, len(all_chunks), have)
    size = lambda ch: ch.stop - ch.start  # noqa: E731
    prog = _Progress(sum(map(size, all_chunks)), sum(map(size, all_chunks)) - sum(map(size, todo)), quiet)
    t0 = time.monotonic()

    def took(ch: Chunk, table: dict) -> None:
        _save(out, ch, table)
        res.done += 1
        res.runs_simulated += size(ch)
        prog.add(size(ch))
        if on_chunk is not None:
            on_chunk(ch)

    try:
        if dask:
            _run_dask(c, todo, dask, took)
        elif workers and workers > 1:
            _run_processes(c, todo, workers, took)
        else:
            for ch in todo:
                took(ch, run_chunk(c, ch))
    except KeyboardInterrupt:
        res.interrupted = True
    finally:
        prog.close()
        res.wall_s = time.monotonic() - t0
    if res.done == res.total:
        res.summary = summarise(c, out)
    return res


def _run_processes(c: Campaign, todo: list[Chunk], workers: int, took) -> None:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    # forkserver: workers start from a clean interpreter (no threads or sockets of ours inherited)
    ctx = multiprocessing.get_context("forkserver")
    with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        pending = {}
        queue = list(todo)
        try:
            while queue or pending:
                while queue and len(pending) < 2 * workers:  # a couple queued per worker, not all at once
                    ch = queue.pop(0)
                    pending[pool.submit(run_chunk, c, ch)] = ch
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    took(pending.pop(fut), fut.result())
        except KeyboardInterrupt:
            for fut in pending:
                fut.cancel()
            # a running chunk can take a minute: stop its process rather than wait for it (the
            # executor has no public way; what it kept of that chunk is nothing, by design)
            for proc in list(getattr(pool, "_processes", {}).values()):
                proc.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def _run_dask(c: Campaign, todo: list[Chunk], address: str, took) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError("--dask needs the distributed package: pip install 'dask[distributed]'") from None
    try:
        client = Client(address, timeout="10s")
    except OSError as exc:
        raise ConfigError(f"--dask {address}: no Dask scheduler there ({exc})") from None
    try:
        futures = client.map(
            run_chunk,
            [c] * len(todo),
            todo,
            key=[f"uuv-{c.name}-{c.seed}-{ch.key}" for ch in todo],
            retries=3,
            pure=False,
        )
        by_key = {f.key: ch for f, ch in zip(futures, todo)}
        try:
            for fut in as_completed(futures):
                took(by_key[fut.key], fut.result())
        except KeyboardInterrupt:
            client.cancel(futures)
            raise
    finally:
        client.close()


# -- results ------------------------------------------------------------------------------------
def load_runs(c: Campaign, out: str | Path) -> dict[str, np.ndarray]:
    """Every chunk's table of ``c`` in ``out`` joined, with scenario and controller columns, in
    chunk order (scenario, controller, grid point, run)."""
    out = Path(out)
    parts = []
    for ch in chunks(c):
        t = _load(out / "chunks" / f"{ch.key}.npz")
        n = len(t["run"])
        t = {
            "scenario": np.array([ch.scenario] * n),
            "controller": np.array([ch.controller] * n),
            "grid_point": np.full(n, ch.grid_index),  # (the points as lanes: the table's own column)
            **t,
        }
        parts.append(t)
    keys = list(dict.fromkeys(k for p in parts for k in p))  # a 2-D scenario's rows have no heave draws: NaN
    return {k: np.concatenate([p[k] if k in p else np.full(len(p["run"]), np.nan) for p in parts]) for k in keys}


def write_table(runs: dict[str, np.ndarray], out: Path) -> list[Path]:
    keys = list(runs)
    paths = [out / "runs.csv"]
    with open(paths[0], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        cols = [runs[k] for k in keys]
        for row in zip(*cols):
            w.writerow(
                [
                    repr(float(v))
                    if isinstance(v, np.floating)
                    else (int(v) if isinstance(v, (np.integer, np.bool_)) else v)
                    for v in row
                ]
            )
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return paths
    pq.write_table(pa.table({k: runs[k] for k in keys}), out / "runs.parquet")
    paths.append(out / "runs.parquet")
    return paths


def _pct(a: np.ndarray, q: float) -> float:
    a = a[np.isfinite(a)]
    return float(np.percentile(a, q)) if a.size else math.nan


def summarise(c: Campaign, out: str | Path) -> list[dict]:
    out = Path(out)
    runs = load_runs(c, out)
    write_table(runs, out)
    rows = []
    points = c.grid_points
    for sc in c.scenarios:
        for ctl in c.controllers:
            for gi, point in enumerate(points):
                sel = (runs["scenario"] == sc) & (runs["controller"] == ctl) & (runs["grid_point"] == gi)
                ss, rev = runs["xtrack_ss_m"][sel], runs["reversals_per_min"][sel]
                rows.append(
                    {
                        "scenario": sc,
                        "controller": ctl,
                        **point,
                        "n": int(sel.sum()),
                        "complete_fraction": float(runs["complete"][sel].mean()),
                        "xtrack_ss_p50_m": _pct(ss, 50),
                        "xtrack_ss_p95_m": _pct(ss, 95),
                        "xtrack_ss_max_m": _pct(ss, 100),
                        "xtrack_rms_p95_m": _pct(runs["xtrack_rms_m"][sel], 95),
                        "reversals_per_min_p50": _pct(rev, 50),
                        "reversals_per_min_p95": _pct(rev, 95),
                        "reversals_per_min_max": _pct(rev, 100),
                        "saturation_p95": _pct(runs["saturation_fraction"][sel], 95),
                        "thrust_step_rms_p95_n": _pct(runs["thrust_step_rms_n"][sel], 95),
                    }
                )
                if "depth_rms_m" in runs and np.isfinite(runs["depth_rms_m"][sel]).any():  # a scenario with depths
                    rows[-1].update(
                        {
                            "depth_rms_p95_m": _pct(runs["depth_rms_m"][sel], 95),
                            "depth_max_m": _pct(runs["depth_max_m"][sel], 100),
                            "vertical_reversals_per_min_p95": _pct(runs["vertical_reversals_per_min"][sel], 95),
                            "vertical_saturation_p95": _pct(runs["vertical_saturation"][sel], 95),
                        }
                    )
    (out / "summary.json").write_text(json.dumps({"campaign": c.describe(), "summary": rows}, indent=2) + "\n")
    return rows


def print_summary(rows: list[dict], grid_names: list[str], file=sys.stdout) -> None:
    head = f"{'scenario':20s} {'controller':10s} " + "".join(f"{g:>12s} " for g in grid_names)
    print(
        head + f"{'complete':>9s} {'ss p50 (m)':>11s} {'ss p95 (m)':>11s} {'ss max (m)':>11s} {'rev/min p95':>12s} "
        f"{'rev/min max':>12s} {'sat p95':>8s}",
        file=file,
    )
    for r in rows:
        print(
            f"{scenario_label(r['scenario']):20s} {r['controller']:10s} "
            + "".join(f"{r[g]:12g} " for g in grid_names)
            + f"{r['complete_fraction']:9.1%} {r['xtrack_ss_p50_m']:11.4f} {r['xtrack_ss_p95_m']:11.4f} "
            f"{r['xtrack_ss_max_m']:11.4f} {r['reversals_per_min_p95']:12.1f} {r['reversals_per_min_max']:12.1f} "
            f"{r['saturation_p95']:8.3f}",
            file=file,
        )
    for r in rows:
        if "depth_rms_p95_m" in r:
            print(
                f"depth ({scenario_label(r['scenario'])}, {r['controller']}"
                + "".join(f", {g} {r[g]:g}" for g in grid_names)
                + f"): RMS p95 {r['depth_rms_p95_m']:.4f} m from its reference, deepest {r['depth_max_m']:.2f} m; "
                f"vertical thruster {r['vertical_reversals_per_min_p95']:.1f} hard reversals/min p95, "
                f"saturated {100.0 * r['vertical_saturation_p95']:.2f} % p95",
                file=file,
            )


def plot_campaign(c: Campaign, out: str | Path, plot_dir: str | Path) -> list[Path]:
    """CDFs of steady-state cross-track and reversals per controller (one figure per scenario);
    for a one- or two-parameter grid, the p95 steady-state error over the grid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = load_runs(c, out)
    plot_dir = Path(plot_dir)
    plot_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for sc in c.scenarios:
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for ctl in c.controllers:
            for gi, point in enumerate(c.grid_points):
                sel = (runs["scenario"] == sc) & (runs["controller"] == ctl) & (runs["grid_point"] == gi)
                label = ctl + ("" if not point else " " + " ".join(f"{k}={v:g}" for k, v in point.items()))
                for ax, key in zip(axes, ("xtrack_ss_m", "reversals_per_min")):
                    v = np.sort(runs[key][sel][np.isfinite(runs[key][sel])])
                    if v.size:
                        ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=label)
        axes[0].set_xlabel("steady-state cross-track RMS (m)")
        axes[1].set_xlabel("hard reversals per minute (worse thruster)")
        for ax in axes:
            ax.set_ylabel("fraction of runs")
            ax.grid(True, alpha=0.3)
        axes[0].set_xscale("log")
        axes[1].legend(fontsize=7)
        fig.suptitle(f"{c.name}: {scenario_label(sc)}, {c.n} runs")
        paths.append(_finish(fig, plot_dir / f"{c.name}_{scenario_label(sc)}_cdf.png"))
    if c.grid and len(c.grid) <= 2:
        rows = json.loads((Path(out) / "summary.json").read_text())["summary"]
        names = [g[0] for g in c.grid]
        for sc in c.scenarios:
            fig, ax = plt.subplots(figsize=(6, 4))
            for ctl in c.controllers:
                mine = [r for r in rows if r["scenario"] == sc and r["controller"] == ctl]
                if len(names) == 1:
                    ax.plot([r[names[0]] for r in mine], [r["xtrack_ss_p95_m"] for r in mine], "o-", label=ctl)
                    ax.set_xlabel(names[0])
                else:
                    xs, ys = sorted({r[names[0]] for r in mine}), sorted({r[names[1]] for r in mine})
                    z = np.array(
                        [
                            [
                                next(r["xtrack_ss_p95_m"] for r in mine if r[names[0]] == x and r[names[1]] == y)
                                for x in xs
                            ]
                            for y in ys
                        ]
                    )
                    im = ax.imshow(z, origin="lower", aspect="auto", extent=(min(xs), max(xs), min(ys), max(ys)))
                    fig.colorbar(im, ax=ax, label=f"{ctl}: ss p95 (m)")
                    ax.set_xlabel(names[0])
                    ax.set_ylabel(names[1])
                    break  # one heat map per figure: the first controller
            if len(names) == 1:
                ax.set_ylabel("steady-state cross-track p95 (m)")
                ax.legend()
            ax.set_title(f"{c.name}: {scenario_label(sc)}")
            paths.append(_finish(fig, plot_dir / f"{c.name}_{scenario_label(sc)}_grid.png"))
    return paths


def _finish(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
