"""Campaigns (sitl.sim.campaign, sitl.sim.campaign_runner): draws from (seed, run) alone, so per-run results
are bitwise the same whatever the chunk size, the executor (this process, worker processes, a Dask
LocalCluster) and the order; the grid sees the same draws at every point; resume skips what is
done; a bad file names the field."""

import io
import json
import math

import numpy as np
import pytest
import yaml

from autopilot.config import ConfigError
from sitl.cli.uuv_sim import main
from sitl.sim import counter_rng
from sitl.sim.campaign import Chunk, chunks, draws, load_campaign, run_chunk
from sitl.sim.campaign_runner import load_runs, print_summary, run_campaign

SHORT = {
    "name": "short",
    "path": [[5, 0], [15, 5]],
    "speed_ms": 1.0,
    "max_time_s": 40,
    "environment": {"current": {"speed_ms": 0.3, "direction_deg": 90}},
}


@pytest.fixture
def scenario(tmp_path):
    f = tmp_path / "short.yaml"
    f.write_text(yaml.safe_dump(SHORT))
    return str(f)


def campaign(scenario, **kw):
    tree = {
        "name": "t",
        "scenarios": [scenario],
        "controllers": ["ds-adrc"],
        "n": 6,
        "seed": 3,
        "chunk": 6,
        "draws": {
            "current_speed_ms": {"uniform": [0.0, 0.4]},
            "disturbance_amp_nm": {"uniform": [0, 5]},
            "disturbance_period_s": {"uniform": [10, 30]},
            "start_psi_deg": {"normal": [0, 20]},
            "nav": {"drawn": "dvl"},
        },
    }
    tree.update(kw)
    return load_campaign(tree)


def same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"), k


def test_counter_draws_depend_on_seed_stream_and_index_only():
    idx = np.arange(10_000)
    u = counter_rng.uniform(1, 2, idx)
    assert np.array_equal(u[5000:5010], counter_rng.uniform(1, 2, idx[5000:5010]))  # no state
    assert not np.array_equal(u, counter_rng.uniform(1, 3, idx)) and not np.array_equal(
        u, counter_rng.uniform(2, 2, idx)
    )
    assert abs(u.mean() - 0.5) < 0.01 and abs(u.var() - 1 / 12) < 0.003 and 0.0 <= u.min() and u.max() < 1.0
    z = counter_rng.normal(1, 2, idx)
    assert abs(z.mean()) < 0.03 and abs(z.std() - 1.0) < 0.03


def test_the_compiled_normals_are_numpys_draws_to_the_bit(monkeypatch):
    """The kernel of normal()'s two uniforms (numba) against numpy's code, in a LaneNoise's shapes
    (one stream, a sequence of streams, a sample index per lane, a subset of lanes, coordinates
    near 2^64), and both against values pinned before the kernel (a campaign's draws stay its own)."""
    pytest.importorskip("numba")
    runs = np.arange(0, 30000, 7)
    noise = counter_rng.LaneNoise(3, runs)
    k = runs % 5
    cases = [
        lambda: noise.normal(16, 4),
        lambda: noise.normal([0, 1, 2, 5], 9),
        lambda: noise.normal((0, 1), k),
        lambda: noise.normal([3], k[::3], np.arange(0, len(runs), 3)),
        lambda: counter_rng.normal(2**64 - 5, 2**40, runs, 2**33),
        lambda: counter_rng.normal(7, 16, np.array([0, 1, 123456]), np.array([0, 3, 99])),
    ]
    compiled = [f() for f in cases]
    monkeypatch.setattr(counter_rng, "_pairs", None)
    for got, f in zip(compiled, cases):
        ref = f()
        assert got.shape == ref.shape and np.array_equal(got, ref)
    pinned = [1.33668131, -0.46577378, 0.47965261]  # (d9bc1a7's numbers, to 8 decimals)
    assert np.allclose(compiled[-1], pinned, rtol=0.0, atol=5e-9)


def test_a_runs_draws_do_not_depend_on_the_runs_beside_it(scenario):
    c = campaign(scenario)
    whole = draws(c, np.arange(6))
    part = draws(c, np.array([4, 1]))
    for k, v in whole.items():
        assert np.array_equal(v[[4, 1]], part[k]), k
    assert 0.0 <= whole["current_speed_ms"].min() and whole["current_speed_ms"].max() < 0.4
    assert all(0.7 <= whole[f"hull_{n}"].min() and whole[f"hull_{n}"].max() < 1.3 for n in ("X_u", "N_r"))


def test_per_run_results_are_bitwise_the_same_for_any_chunking(scenario):
    c = campaign(scenario)
    whole = run_chunk(c, Chunk(scenario, "ds-adrc", 0, 0, 6))
    a, b = run_chunk(c, Chunk(scenario, "ds-adrc", 0, 0, 2)), run_chunk(c, Chunk(scenario, "ds-adrc", 0, 2, 6))
    same(whole, {k: np.concatenate([a[k], b[k]]) for k in whole})
    assert whole["complete"].all()


def test_in_process_worker_processes_and_a_dask_cluster_give_the_same_table(scenario, tmp_path):
    distributed = pytest.importorskip("distributed")
    c = campaign(scenario, chunk=3)
    run_campaign(c, tmp_path / "here", quiet=True)
    run_campaign(c, tmp_path / "procs", workers=2, quiet=True)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
    ) as cluster:
        res = run_campaign(c, tmp_path / "dask", dask=cluster.scheduler_address, quiet=True)
    assert res.done == res.total == 2
    ref = load_runs(c, tmp_path / "here")
    same(ref, load_runs(c, tmp_path / "procs"))
    same(ref, load_runs(c, tmp_path / "dask"))
    lines = (tmp_path / "here" / "runs.csv").read_text().splitlines()
    assert len(lines) == 7 and lines[0].startswith("scenario,controller,grid_point,run,")


def test_a_grid_gives_every_point_the_same_draws_and_its_own_parameters(scenario, tmp_path):
    c = campaign(scenario, n=3, chunk=3, grid={"LOS_DELTA": [3, 9]})
    assert len(chunks(c)) == 2
    res = run_campaign(c, tmp_path / "g", quiet=True)
    runs = load_runs(c, tmp_path / "g")
    p0, p1 = runs["grid_point"] == 0, runs["grid_point"] == 1
    assert np.array_equal(runs["current_speed_ms"][p0], runs["current_speed_ms"][p1])
    assert set(runs["LOS_DELTA"][p0]) == {3.0} and set(runs["LOS_DELTA"][p1]) == {9.0}
    assert not np.array_equal(runs["xtrack_rms_m"][p0], runs["xtrack_rms_m"][p1])  # the gain did something
    assert [r["LOS_DELTA"] for r in res.summary] == [3.0, 9.0]


def test_grid_points_flown_as_lanes_give_the_table_of_one_chunk_a_point(scenario, tmp_path):
    """points_as_lanes (uuv-tune's): the points' runs as lanes of shared chunks, each lane its
    point's gains; the joined table and the summary are bitwise those of a chunk a point."""
    grid = {"ADH_K1": [1.0, 2.5], "LOS_SS_SRC": [0, 1], "THR_ASTERN": [1.0, 0.7]}
    apart = campaign(scenario, n=3, chunk=3, grid=grid)
    mixed = campaign(scenario, n=3, chunk=5, grid=grid, points_as_lanes=True)
    assert len(chunks(apart)) == 8 and len(chunks(mixed)) == 5  # 24 lanes, 5 a chunk
    a = run_campaign(apart, tmp_path / "apart", quiet=True)
    b = run_campaign(mixed, tmp_path / "mixed", quiet=True)
    same(load_runs(apart, tmp_path / "apart"), load_runs(mixed, tmp_path / "mixed"))
    assert a.summary == b.summary
    assert len({r["xtrack_rms_p95_m"] for r in b.summary}) == 8  # every point flew its own gains


def test_a_second_run_resumes_skipping_the_chunks_already_done(scenario, tmp_path):
    c = campaign(scenario, chunk=3)
    seen = []
    first = run_campaign(c, tmp_path / "r", quiet=True, on_chunk=seen.append)
    assert first.runs_simulated == 6 and len(seen) == 2
    (tmp_path / "r" / "chunks" / f"{seen[1].key}.npz").unlink()  # as if interrupted before the second
    again = run_campaign(c, tmp_path / "r", quiet=True)
    assert again.skipped == 1 and again.runs_simulated == 3 and again.done == again.total


def test_ctrl_c_keeps_what_finished(scenario, tmp_path):
    c = campaign(scenario, chunk=2)

    def stop_after_first(chunk):
        raise KeyboardInterrupt

    res = run_campaign(c, tmp_path / "i", quiet=True, on_chunk=stop_after_first)
    assert res.interrupted and res.done == 1 and not res.summary
    assert len(list((tmp_path / "i" / "chunks").glob("*.npz"))) == 1


@pytest.mark.parametrize(
    "tree, needle",
    [
        ({"n": 0}, "n: 0 is outside [1, "),
        ({"controllers": ["lqr"]}, "controllers: unknown 'lqr'"),
        ({"draws": {"current_speed_ms": {"uniform": [0.5, 0.1]}}}, "draws.current_speed_ms.uniform: expected a <= b"),
        ({"draws": {"current_speed_ms": {"gamma": [1, 2]}}}, "draws.current_speed_ms: unknown distribution 'gamma'"),
        ({"draws": {"currents": 1}}, "draws: unknown key 'currents'"),
        ({"grid": {"LOS_DELTAX": [1, 2]}}, "grid: unknown parameter 'LOS_DELTAX'"),
        ({"grid": {"LOS_DELTA": [0.1]}}, "grid.LOS_DELTA"),
        ({"scenarios": ["atlantis"]}, "scenarios:"),
        ({"draws": {"nav": {"preset": "fast"}}}, "draws.nav.preset: unknown nav preset"),
        ({"turbo": True}, "unknown key 'turbo'"),
        ({"grid": {"LOS_DELTA": [3, 9]}, "points_as_lanes": True}, "points_as_lanes: LOS_DELTA cannot differ"),
    ],
)
def test_a_bad_campaign_file_is_one_error_naming_the_field(tmp_path, tree, needle):
    f = tmp_path / "c.yaml"
    f.write_text(yaml.safe_dump(tree))
    with pytest.raises(ConfigError) as e:
        load_campaign(f)
    assert needle in str(e.value) and str(f) in str(e.value)


def test_uuv_sim_campaign_end_to_end_with_json_plots_and_a_clear_error(scenario, tmp_path, capsys):
    f = tmp_path / "c.yaml"
    f.write_text(
        yaml.safe_dump(
            {
                "name": "e2e",
                "scenarios": [scenario],
                "controllers": ["ds-adrc", "pid"],
                "n": 2,
                "grid": {"LOS_DELTA": [4, 8]},
                "draws": {"nav": "ideal"},
            }
        )
    )
    rc = main(
        [
            "--campaign",
            str(f),
            "--out",
            str(tmp_path / "out"),
            "--plot",
            str(tmp_path / "plots"),
            "--json",
            "-",
            "--quiet",
        ]
    )
    rows = json.loads(capsys.readouterr().out)["campaign"]
    assert rc == 0 and len(rows) == 4 and {r["controller"] for r in rows} == {"ds-adrc", "pid"}
    assert all(r["n"] == 2 and r["complete_fraction"] == 1.0 and math.isfinite(r["xtrack_ss_p95_m"]) for r in rows)
    names = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert len(names) == 2 and names[0].startswith("e2e_short-") and names[0].endswith("_cdf.png")
    assert names[1].endswith("_grid.png")
    f.write_text("n: -3\n")
    assert main(["--campaign", str(f), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "n: -3 is outside" in err and "Traceback" not in err


def test_with_pyarrow_the_table_is_also_parquet_with_the_same_rows(scenario, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    c = campaign(scenario, n=2, chunk=2)
    run_campaign(c, tmp_path / "p", quiet=True)
    t = pq.read_table(tmp_path / "p" / "runs.parquet").to_pydict()
    runs = load_runs(c, tmp_path / "p")
    assert t.keys() == runs.keys() and t["run"] == [0, 1] and t["xtrack_ss_m"] == list(runs["xtrack_ss_m"])


def test_a_dask_worker_killed_mid_campaign_costs_only_its_chunk(scenario, tmp_path):
    """SIGKILL one worker process of a LocalCluster as the first chunk arrives: its nanny
    restarts it, the scheduler runs the chunk it held again, and the table is the same as in
    process."""
    import os
    import signal

    distributed = pytest.importorskip("distributed")
    c = campaign(scenario, n=8, chunk=2)
    run_campaign(c, tmp_path / "ref", quiet=True)
    killed = []
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
    ) as cluster:

        def kill_one(chunk):
            if not killed:
                nanny = next(iter(cluster.workers.values()))
                os.kill(nanny.process.process.pid, signal.SIGKILL)
                killed.append(chunk)

        res = run_campaign(c, tmp_path / "k", dask=cluster.scheduler_address, quiet=True, on_chunk=kill_one)
    assert killed and res.done == res.total == 4 and not res.interrupted
    same(load_runs(c, tmp_path / "ref"), load_runs(c, tmp_path / "k"))


def test_ctrl_c_stops_uuv_sim_and_its_workers_and_a_rerun_resumes(tmp_path):
    """A real SIGINT to `uuv-sim --campaign --workers 2` once a chunk is on disk: exit 130 with
    what is kept, every worker process gone; the same command again finishes the rest only."""
    import signal
    import subprocess
    import sys
    import time

    psutil = pytest.importorskip("psutil")
    # chunks of ~1 s each (6 000 steps of one lane): the 11 left after the first take ~6 s on two
    # workers, ample time for the signal on a loaded machine (40 s ones all finish within ~1.5 s)
    long = tmp_path / "long.yaml"
    long.write_text(
        yaml.safe_dump({**SHORT, "name": "long", "path": [[5, 0], [15, 5], [40, 5], [60, 20]], "max_time_s": 120})
    )
    f = tmp_path / "c.yaml"
    f.write_text(
        yaml.safe_dump(
            {
                "name": "stop",
                "scenarios": [str(long)],
                "controllers": ["ds-adrc"],
                "n": 12,
                "chunk": 1,
                "draws": {"nav": "ideal"},
            }
        )
    )
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "sitl.cli.uuv_sim",
        "--campaign",
        str(f),
        "--workers",
        "2",
        "--out",
        str(out),
        "--quiet",
    ]
    # a test run started in the background (`cmd &` without job control) inherits SIGINT ignored,
    # and Python then installs no KeyboardInterrupt: give the child the default a terminal gives
    p = subprocess.Popen(
        cmd, stderr=subprocess.PIPE, text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)
    )
    try:
        end = time.monotonic() + 120
        while not list((out / "chunks").glob("*.npz")) if (out / "chunks").exists() else True:
            assert time.monotonic() < end and p.poll() is None, "no chunk finished"
            time.sleep(0.05)
        children = psutil.Process(p.pid).children(recursive=True)
        assert children  # the worker processes (and the forkserver)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
        gone, alive = psutil.wait_procs(children, timeout=10)
        assert not alive, alive
        kept = len(list((out / "chunks").glob("*.npz")))
        assert 1 <= kept < 12
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    rc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert rc.returncode == 0 and len(list((out / "chunks").glob("*.npz"))) == 12
    assert len((out / "runs.csv").read_text().splitlines()) == 13


def test_monte_carlo_without_out_leaves_nothing_behind(scenario, tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    assert (
        main(["--scenario", scenario, "--controller", "ds-adrc", "--monte-carlo", "2", "--nav", "ideal", "--quiet"])
        == 0
    )
    assert list(tmp_path.iterdir()) == [tmp_path / "short.yaml"]


@pytest.mark.parametrize("name, n", [("lookahead-sweep", 2000), ("paper-100k", 100_000)])
def test_the_shipped_campaign_files_load(name, n):
    from autopilot.resources import config_file

    c = load_campaign(config_file("campaigns", f"{name}.yaml"))
    assert c.n == n and c.name == name


def test_a_campaign_with_a_diving_scenario_draws_heave_per_run_and_reports_depth(tmp_path):
    """Beside a 2-D scenario, one with depths: its runs' heave factors and depth noise come from
    (seed, run) alone, so its rows are bitwise the same however the chunks are cut; the depth
    columns are NaN in the 2-D rows; the summary and the printed table carry the depth."""
    flat, dive = tmp_path / "flat.yaml", tmp_path / "dive.yaml"
    flat.write_text(yaml.safe_dump(SHORT))
    dive.write_text(yaml.safe_dump({**SHORT, "name": "dive", "depths": [2, 2], "max_time_s": 60}))
    c = campaign(str(flat), scenarios=[str(flat), str(dive)], n=4, chunk=4)
    whole = run_chunk(c, Chunk(str(dive), "ds-adrc", 0, 0, 4))
    a, b = run_chunk(c, Chunk(str(dive), "ds-adrc", 0, 0, 1)), run_chunk(c, Chunk(str(dive), "ds-adrc", 0, 1, 4))
    same(whole, {k: np.concatenate([a[k], b[k]]) for k in whole})
    assert len(set(whole["heave_Z_wdot"])) == 4 and np.all(np.abs(whole["heave_Z_w"] - 1.0) <= 0.3)
    assert np.all(whole["depth_rms_m"] < 0.2) and np.all(whole["depth_max_m"] > 1.8)
    res = run_campaign(c, tmp_path / "out", quiet=True)
    runs = load_runs(c, tmp_path / "out")
    is_flat = runs["scenario"] == str(flat)
    assert np.isnan(runs["depth_rms_m"][is_flat]).all() and np.isnan(runs["heave_Z_w"][is_flat]).all()
    assert np.isfinite(runs["depth_rms_m"][~is_flat]).all()
    flat_row, dive_row = res.summary
    assert "depth_rms_p95_m" not in flat_row and dive_row["depth_max_m"] == runs["depth_max_m"][~is_flat].max()
    printed = io.StringIO()
    print_summary(res.summary, [], printed)
    assert "depth (dive-" in printed.getvalue() and "depth (flat-" not in printed.getvalue()
