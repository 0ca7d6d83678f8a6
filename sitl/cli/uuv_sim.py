"""``uuv-sim``: the pilot against the MkII model in-process, as fast as the CPU allows.

By default it reproduces the paper: both scenarios x the three controllers, one table.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import yaml

from autopilot.config import CONTROLLERS, GUIDANCE_LAWS, SPECS, ConfigError, Params, params_from_mapping
from autopilot.core.model.hull import Hull
from autopilot.core.vehicle.record import format_values
from sitl.cli.options import add_nav_set, add_params
from sitl.plant.sensors import PRESETS, load_nav, with_overrides
from sitl.scenarios.scenario import load_scenario, scenario_names
from sitl.scenarios.vehicle import load_vehicle
from sitl.sim.closed_loop import LOG_COLUMNS, simulate

DEFAULT_SCENARIOS = ("paper-current", "paper-disturbance")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="uuv-sim",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=f"shipped scenarios: {', '.join(scenario_names())}",
    )
    p.add_argument(
        "--scenario",
        action="append",
        metavar="NAME|FILE",
        help=f"scenario to run (repeatable; default: {' and '.join(DEFAULT_SCENARIOS)})",
    )
    p.add_argument(
        "--controller", action="append", choices=CONTROLLERS, help="controller to run (repeatable; default: all)"
    )
    p.add_argument("--guidance", choices=GUIDANCE_LAWS, help="guidance law (default: the parameter LOS_LAW, los)")
    add_params(p, "parameter overrides")
    p.add_argument(
        "--vehicle",
        metavar="NAME|FILE",
        help="the simulated vehicle's hull and thrusters (config/vehicle/, or a file uuv-identify wrote; "
        "default: the MkII of the paper); a scenario's own hull: entries still apply on top",
    )
    p.add_argument(
        "--sysid",
        metavar="CSV",
        help="fly SYSID mode's identification manoeuvre (not the mission) in the first scenario's "
        "water and navigation, and write its control log here, for uuv-identify",
    )
    p.add_argument(
        "--hull-model",
        choices=("paper", "textbook"),
        help="current term of the simulated hull: paper (A has -m*uc*r, default) or textbook",
    )
    p.add_argument(
        "--nav",
        metavar="PRESET|FILE",
        help=f"navigation the pilot gets: {', '.join(PRESETS)} or a YAML nav mapping (rate, latency, "
        "noise, bias, dropouts, bottom-lock loss); default: each scenario's (ideal)",
    )
    add_nav_set(p)
    p.add_argument(
        "--monte-carlo",
        type=int,
        metavar="N",
        help="N vehicles at once per scenario x controller: current 0-0.5 m/s any direction, "
        "+/-30%% error in every hydrodynamic coefficient, nav conditions drawn between ideal "
        "and dvl (unless --nav is given)",
    )
    p.add_argument("--seed", type=int, help="Monte Carlo / campaign seed (default 1, or the campaign file's)")
    p.add_argument(
        "--campaign",
        metavar="FILE",
        help="run a Monte Carlo campaign (YAML: scenarios, controllers, draws, grid, n, seed; "
        "docs/campaigns.md); --monte-carlo N is the built-in one",
    )
    p.add_argument("--n", type=int, metavar="N", help="with --campaign: the number of runs (replaces the file's)")
    p.add_argument("--chunk", type=int, metavar="RUNS", help="runs simulated together as lanes (default 1000)")
    p.add_argument("--workers", type=int, default=0, metavar="K", help="run the chunks in K local processes")
    p.add_argument(
        "--dask", metavar="ADDRESS", help="run the chunks on the Dask scheduler at ADDRESS (tcp://host:8786)"
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="campaign results: chunks (kept: a second run resumes), runs.csv, summary.json "
        "(default: campaign-NAME-seedS for --campaign; --monte-carlo keeps nothing without it)",
    )
    p.add_argument("--json", metavar="PATH|-", help="write machine-readable results (- for stdout)")
    p.add_argument("--log", metavar="DIR", help="one CSV per run at loop rate, plus a scenario sidecar")
    p.add_argument("--plot", metavar="DIR", help="PNG figures like the paper's Figures 4-11")
    p.add_argument(
        "--control-log",
        action="append",
        metavar="CSV",
        help="with --plot: plot an autopilot control log instead of running simulations (repeatable)",
    )
    p.add_argument("--quiet", action="store_true", help="no table, no progress")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return _run(args)
    except ConfigError as exc:
        print(f"uuv-sim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("uuv-sim: interrupted", file=sys.stderr)
        return 130


def base_params(args) -> Params:
    """Params from ``args.config`` (parameter files, or the autopilot's configuration with its
    ``params:``; several laid over each other in order, as uuv-autopilot takes them) and
    ``args.param`` (NAME=VALUE)."""
    params = Params()
    if args.config:
        from autopilot.runtime.settings import read_config_files

        tree, _ = read_config_files(args.config)
        params = params_from_mapping(tree.get("params") or {}, params, " + ".join(args.config))
    for item in args.param:
        name, sep, value = item.partition("=")
        name = name.strip().upper()
        if not sep or name not in SPECS:
            raise ConfigError(f"--param {item!r}: expected NAME=VALUE with a known parameter name")
        try:
            number: object = float(value)
        except ValueError:
            number = value
        params = params.replace(**{name: SPECS[name].check(number, f"--param {name}")})
    return params


def _say(args, text: str) -> None:
    """The table and notes: on stdout, or on stderr when stdout carries the JSON (--json -)."""
    print(text, file=sys.stderr if args.json == "-" else sys.stdout)


def _check_outputs(args) -> None:
    """Refuse bad counts and unwritable outputs before any simulation runs."""
    if args.monte_carlo is not None and args.monte_carlo < 1:
        raise ConfigError(f"--monte-carlo {args.monte_carlo}: expected a number of vehicles >= 1")
    if args.json and args.json != "-":
        dest = Path(args.json)
        parent = dest.parent if str(dest.parent) else Path(".")
        if dest.is_dir():
            raise ConfigError(f"--json {args.json}: is a directory")
        if not parent.is_dir() or not os.access(parent, os.W_OK):
            raise ConfigError(f"--json {args.json}: cannot write there ({parent} is not a writable directory)")
    for option, d in (("--plot", args.plot), ("--log", args.log)):
        if not d:
            continue
        try:
            Path(d).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"{option} {d}: cannot create the directory ({exc.strerror or exc})") from None
        if not os.access(d, os.W_OK):
            raise ConfigError(f"{option} {d}: the directory is not writable")


def _run(args) -> int:
    _check_outputs(args)
    if args.control_log:
        if not args.plot:
            raise ConfigError("--control-log needs --plot DIR")
        from sitl.sim.plots import plot_control_log

        for f in args.control_log:
            try:
                files = plot_control_log(Path(f), Path(args.plot))
            except (OSError, ValueError) as exc:
                raise ConfigError(f"--control-log {f}: cannot read ({exc})") from None
            if not args.quiet:
                _say(args, "plots: " + ", ".join(str(x) for x in files))
        return 0
    scenarios = [load_scenario(s) for s in (args.scenario or DEFAULT_SCENARIOS)]
    if args.vehicle:
        vehicle = load_vehicle(args.vehicle)
        scenarios = [vehicle.fly_in(s) for s in scenarios]
    controllers = args.controller or list(CONTROLLERS)
    params = base_params(args)
    nav = load_nav(args.nav) if args.nav else None
    if args.nav_set:  # over --nav, or else over the first scenario's nav
        nav = with_overrides(nav or scenarios[0].nav, args.nav_set)
    show = not args.quiet
    if args.sysid:
        return _sysid(args, scenarios[0], params, nav, show)
    progress_ok = show and sys.stderr.isatty()
    if args.monte_carlo or args.campaign:
        return _campaign(args, scenarios, controllers, params, show, nav)
    results = []
    t0 = time.perf_counter()
    for sc in scenarios:
        hull = _hull(args, sc)
        for c in controllers:
            label = f"{sc.name} / {c}"
            r = simulate(
                sc,
                c,
                args.guidance,
                params,
                hull=hull,
                record=bool(args.log or args.plot),
                progress=_progress(label) if progress_ok else None,
                nav=nav or sc.nav,
            )
            if progress_ok:
                print(f"\r{'':60s}\r", end="", file=sys.stderr)
            results.append(r)
    wall = time.perf_counter() - t0
    if show:
        _say(args, format_table([r.summary() for r in results]))
        for r in results:
            if r.depth is not None:  # a scenario with depths: the vertical plane too
                d = r.depth
                _say(
                    args,
                    f"depth ({r.scenario.name}, {r.controller}): RMS {d['depth_rms_m']:.4f} m from its reference, "
                    f"deepest {d['depth_max_m']:.2f} m; vertical thruster {d['vertical_reversals_per_min']:.1f} hard "
                    f"reversals per minute, step RMS {d['vertical_step_rms_n']:.2f} N",
                )
        _say(args, f"\n{len(results)} runs in {wall:.2f} s wall")
    if args.log:
        _write_logs(Path(args.log), results)
    if args.plot:
        for sc in scenarios:
            runs = [r for r in results if r.scenario is sc]
            files = __import__("sitl.sim.plots", fromlist=["plot_scenario"]).plot_scenario(
                runs, Path(args.plot), sc.name
            )
            if show:
                _say(args, "plots: " + ", ".join(str(f) for f in files))
    if args.json:
        _write_json(args.json, {"runs": [r.summary() for r in results], "wall_s": round(wall, 3)})
    return 0 if all(r.metrics.mission_complete for r in results) else 1


def _sysid(args, scenario, params, nav, show: bool) -> int:
    from sitl.bringup.sysid_flight import fly_sysid

    dest = Path(args.sysid)
    if dest.is_dir() or not os.access(dest.parent if str(dest.parent) else Path("."), os.W_OK):
        raise ConfigError(f"--sysid {args.sysid}: cannot write a file there")
    flight = fly_sysid(scenario, params, hull=_hull(args, scenario), nav=nav or scenario.nav, seed=args.seed or 1)
    dest.write_text(_csv(flight.log))
    if show:
        _say(args, f"uuv-sim: {flight.summary()}; wrote {dest} (fit it: uuv-identify {dest})")
    return 0 if flight.complete else 1


def _hull(args, scenario) -> Hull:
    hull = scenario.make_hull()
    if args.hull_model:
        from dataclasses import replace

        hull = replace(hull, paper_current_term=args.hull_model == "paper")
    return hull


def _progress(label: str):
    def report(t: float, t_max: float) -> None:
        print(f"\r  {label}: t = {t:5.0f} s (limit {t_max:.0f} s)", end="", file=sys.stderr, flush=True)

    return report


ROWS = (
    ("mission_complete", "mission complete", "{}"),
    ("duration_s", "duration (s, sim)", "{:.1f}"),
    ("xtrack_rms_m", "xtrack RMS (m)", "{:.4f}"),
    ("xtrack_max_m", "xtrack max (m)", "{:.3f}"),
    ("xtrack_ss_m", "xtrack steady (m)", "{:.4f}"),
    ("settle_s", "settle per leg (s)", None),
    ("tau_u_overshoot", "tau_u overshoot (x steady)", "{:.2f}"),
    ("tau_r_overshoot_nm", "tau_r overshoot (N m)", "{:.2f}"),
    ("saturation_fraction", "saturated (fraction)", "{:.3f}"),
    ("reversals_per_min_port", "reversals/min port", "{:.1f}"),
    ("reversals_per_min_stbd", "reversals/min stbd", "{:.1f}"),
    ("thrust_step_rms_n", "thrust step RMS (N)", "{:.2f}"),
    ("chatter_n", "chatter (N/step^2 RMS)", "{:.3f}"),
    ("chatter_fraction", "chatter (fraction of steps)", "{:.4f}"),
    ("wall_s", "wall (s)", "{:.3f}"),
)


def format_table(summaries: list[dict]) -> str:
    head = ["", *[f"{s['scenario']}" for s in summaries]]
    sub = ["", *[f"{s['controller']} ({s['guidance']})" for s in summaries]]
    navs = ["nav", *[s.get("nav", "ideal") for s in summaries]]
    lines = [head, sub, navs]
    for key, label, fmt in ROWS:
        row = [label]
        for s in summaries:
            v = s.get(key)
            if key == "settle_s":
                row.append(" ".join("-" if x is None else f"{x:.0f}" for x in v))
            elif v is None:
                row.append("n/a")
            else:
                row.append(fmt.format(v))
        lines.append(row)
    widths = [max(len(r[i]) for r in lines) for i in range(len(head))]
    out = []
    for j, r in enumerate(lines):
        out.append("  ".join(c.ljust(widths[i]) if i == 0 else c.rjust(widths[i]) for i, c in enumerate(r)))
        if j == 2:
            out.append("-" * len(out[-1]))
    return "\n".join(out)


def _csv(log: dict) -> str:
    """A run's log (LOG_COLUMNS arrays) as the control log's CSV."""
    cols = [log[c].tolist() for c in LOG_COLUMNS]
    return "\n".join((",".join(LOG_COLUMNS), *(format_values(row) for row in zip(*cols)))) + "\n"


def _write_logs(d: Path, results) -> None:
    d.mkdir(parents=True, exist_ok=True)
    for r in results:
        stem = f"{r.scenario.name}_{r.controller}_{r.guidance}"
        (d / f"{stem}.csv").write_text(_csv(r.log))
        changed = {k: v for k, v in r.params.items() if v != SPECS[k].default}
        side = {
            "scenario": r.scenario.describe(),
            "controller": r.controller,
            "guidance": r.guidance,
            "params_changed_from_default": changed,
            "metrics": r.metrics.as_dict(),
        }
        (d / f"{stem}.scenario.yaml").write_text(yaml.safe_dump(side, sort_keys=False))


def _write_json(dest: str, payload: dict) -> None:
    text = json.dumps(payload, indent=2)
    if dest == "-":
        print(text)
    else:
        Path(dest).write_text(text + "\n")


def _campaign(args, scenarios, controllers, params, show, nav=None) -> int:
    """``--campaign FILE``, or ``--monte-carlo N``: the built-in campaign with this command line's
    scenarios, controllers, guidance, parameters, nav and hull model."""
    import tempfile
    from dataclasses import replace

    from sitl.sim.campaign import default_campaign, load_campaign
    from sitl.sim.campaign_runner import plot_campaign, print_summary, run_campaign

    if args.workers < 0:
        raise ConfigError(f"--workers {args.workers}: expected a number of processes >= 0")
    if args.chunk is not None and args.chunk < 1:
        raise ConfigError(f"--chunk {args.chunk}: expected a number of runs >= 1")
    if args.campaign:
        c = load_campaign(args.campaign, n=args.n, seed=args.seed)
    else:
        defaults = Params()
        changed = {k: params[k] for k in params if params[k] != defaults[k]}
        c = replace(
            default_campaign(args.monte_carlo, 1 if args.seed is None else args.seed),
            scenarios=tuple(args.scenario or DEFAULT_SCENARIOS),
            controllers=tuple(controllers),
            guidance=args.guidance,
            params=changed,
            nav="drawn" if nav is None else nav,
            hull_model=args.hull_model,
        )
    if args.chunk:
        c = replace(c, chunk=args.chunk)
    scratch = not args.out and not args.campaign  # --monte-carlo without --out: results not kept
    out = args.out or (f"campaign-{c.name}-seed{c.seed}" if args.campaign else tempfile.mkdtemp(prefix="uuv-mc-"))
    res = run_campaign(c, out, workers=args.workers, dask=args.dask, quiet=not show)
    if res.interrupted:
        print(
            f"uuv-sim: interrupted: {res.done} of {res.total} chunks done, kept in {out} (run again to resume)",
            file=sys.stderr,
        )
        return 130
    rows = res.summary
    nav_name = "drawn (ideal..dvl)" if c.nav == "drawn" else c.nav.name
    for r in rows:
        r["nav"] = nav_name
    if show:
        _say(
            args,
            f"campaign {c.name}: {c.n} runs per scenario x controller x grid point, seed {c.seed}, nav "
            f"{nav_name}; {res.runs_simulated} simulated in {res.wall_s:.1f} s "
            f"({res.skipped} chunks from an earlier run)" + ("" if scratch else f"; results in {out}"),
        )
        import io

        buf = io.StringIO()
        print_summary(rows, [g[0] for g in c.grid], buf)
        _say(args, buf.getvalue().rstrip())
    if args.plot:
        files = plot_campaign(c, out, args.plot)
        if show:
            _say(args, "plots: " + ", ".join(str(f) for f in files))
    if args.json:
        _write_json(args.json, {"monte_carlo" if args.monte_carlo else "campaign": rows})
    if scratch:
        import shutil

        shutil.rmtree(out, ignore_errors=True)
    return 0 if all(r["complete_fraction"] == 1.0 for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
