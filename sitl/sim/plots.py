"""Figures like the paper's 4-11: paths against the planned path, cross-track error, force and
moment over time, the controllers of one scenario side by side -- and what the thrusters feel:
thrust per thruster against time with the thrust limits and the +/-25 % hard-reversal band, the
hard reversals per minute in the legend. matplotlib, Agg back end."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from autopilot.core.guidance.path import corners_for, planned_path  # noqa: E402


def plot_scenario(runs: list, out_dir: Path, stem: str) -> list[Path]:
    """``runs``: RunResults of one scenario (different controllers) with their logs."""
    out_dir.mkdir(parents=True, exist_ok=True)
    scenario = runs[0].scenario
    files = []

    start = np.array(scenario.start[:2])[None, :]
    planned = np.vstack((start, scenario.path))
    span_n, span_e = np.ptp(planned[:, 0]) + 10.0, np.ptp(planned[:, 1]) + 10.0
    width = 11.0
    fig, ax = plt.subplots(figsize=(width, min(9.0, max(3.5, width * span_n / span_e + 1.5))))
    ax.plot(planned[:, 1], planned[:, 0], "k--", lw=1.2, label="planned legs")
    ax.plot(scenario.path[:, 1], scenario.path[:, 0], "ko", ms=4)
    params = runs[0].params
    if params is not None:
        nan = np.full(len(planned), np.nan)
        c = corners_for(planned[:, 0], planned[:, 1], nan, nan, params)
        if c.any:
            corner_path = planned_path(planned[:, 0], planned[:, 1], c)
            ax.plot(corner_path[:, 1], corner_path[:, 0], color="0.55", lw=3.0, alpha=0.5, label="corner path")
    for r in runs:
        ax.plot(r.log["y"], r.log["x"], lw=1.2, label=r.controller)
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(f"{scenario.name}: path following")
    files.append(_save(fig, out_dir / f"{stem}_path.png"))

    for col, label, unit, name in (
        ("xtrack", "cross-track error", "m", "xtrack"),
        ("tau_u_cmd", "surge force", "N", "force"),
        ("tau_r_cmd", "yaw moment", "N m", "moment"),
    ):
        fig, ax = plt.subplots(figsize=(9, 4))
        for r in runs:
            ax.plot(r.log["t"], r.log[col], lw=1.0, label=r.controller)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{label} ({unit})")
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_title(f"{scenario.name}: {label}")
        files.append(_save(fig, out_dir / f"{stem}_{name}.png"))
    files.append(
        _thrust_figure(
            [
                (
                    r.controller,
                    r.log["t"],
                    r.log["thrust_port"],
                    r.log["thrust_stbd"],
                    r.metrics.reversals_per_min_port,
                    r.metrics.reversals_per_min_stbd,
                )
                for r in runs
            ],
            runs[0].params["THR_MAX_N"] if runs[0].params else 80.0,
            f"{scenario.name} (nav {runs[0].nav.name})",
            out_dir / f"{stem}_thrust.png",
        )
    )
    return files


def _thrust_figure(series, max_thrust_n: float, title: str, path: Path) -> Path:
    """One panel per run: port and starboard thrust command (N) against time, limits drawn."""
    from autopilot.core.vehicle.thruster_health import REVERSAL_FRACTION

    fig, axes = plt.subplots(len(series), 1, figsize=(9, 2.6 * len(series) + 0.6), sharex=True, squeeze=False)
    for ax, (label, t, port, stbd, rev_p, rev_s) in zip(axes[:, 0], series):
        ax.plot(t, port, lw=0.8, label=f"port ({rev_p:.1f} hard reversals/min)")
        ax.plot(t, stbd, lw=0.8, label=f"stbd ({rev_s:.1f}/min)")
        for y, style in (
            (max_thrust_n, "k-"),
            (-max_thrust_n, "k-"),
            (REVERSAL_FRACTION * max_thrust_n, "k:"),
            (-REVERSAL_FRACTION * max_thrust_n, "k:"),
        ):
            ax.axhline(y, color=style[0], ls=style[1:], lw=0.8)
        ax.set_ylabel(f"{label}\nthrust (N)")
        ax.set_ylim(-1.1 * max_thrust_n, 1.1 * max_thrust_n)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    axes[0, 0].set_title(f"{title}: thrust per thruster (limits solid, +/-25 % reversal band dotted)")
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_control_log(path: Path, out_dir: Path) -> list[Path]:
    """Path, cross-track error, force and moment of an autopilot control log (CSV)."""
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="ascii")
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = Path(path).stem
    files = []
    fig, ax = plt.subplots(figsize=(9, 6))
    ax.plot(data["y"], data["x"], lw=1.2, label="vehicle")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{stem}: path")
    files.append(_save(fig, out_dir / f"{stem}_path.png"))
    for cols, label, name in (
        (("xtrack",), "cross-track error (m)", "xtrack"),
        (("tau_u_cmd", "tau_u"), "surge force (N)", "force"),
        (("tau_r_cmd", "tau_r"), "yaw moment (N m)", "moment"),
    ):
        fig, ax = plt.subplots(figsize=(9, 4))
        for c in cols:
            ax.plot(data["t"], data[c], lw=1.0, label=c)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend()
        files.append(_save(fig, out_dir / f"{stem}_{name}.png"))
    if "thrust_port" in (data.dtype.names or ()):
        from autopilot.core.vehicle.thruster_health import ThrusterHealth

        dt = float(np.median(np.diff(data["t"]))) if len(data) > 1 else 0.02
        thrust = np.column_stack((data["thrust_port"], data["thrust_stbd"]))
        armed = data["armed"] > 0 if "armed" in data.dtype.names else np.ones(len(data), bool)
        f = ThrusterHealth.from_series(thrust[armed], 80.0, dt)
        files.append(
            _thrust_figure(
                [("autopilot", data["t"], data["thrust_port"], data["thrust_stbd"], *f.reversals_per_min)],
                80.0,
                stem,
                out_dir / f"{stem}_thrust.png",
            )
        )
    return files
