"""One control tick's record: the schema of the control log, the telemetry snapshot's source and
the simulators' logs, so the vehicle, ``uuv-sitl`` and ``uuv-sim`` name every quantity alike. Pure.

:func:`tick_record` fills what the pilot's step and the navigation say; the writer adds what only
it knows (the loop's timing and the sample's arrival on a vehicle, the measurement age in a
simulator) by field name. Writers go by :data:`COLUMNS` and :data:`FORMATS`, never by position.
docs/architecture.md lists the columns with their units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

nan = math.nan


@dataclass(slots=True)
class TickRecord:
    t: float  # the control clock (s): sim time, or time.monotonic() on the vehicle
    x: float = nan  # the state steered by (the nav estimate; the simulator's truth in uuv-sim): m north
    y: float = nan  # m east
    psi: float = nan  # heading (rad)
    u: float = nan  # surge, sway over ground (m/s)
    v: float = nan
    r: float = nan  # yaw rate (rad/s)
    mode: str = "AUTO"  # core.vehicle.modes.Mode name (uuv-sim flies its mission as AUTO, armed)
    armed: int = 1
    wp_index: int = -1  # the guidance's leg (1-based; -1: no route followed)
    psi_d: float = nan  # desired heading (rad)
    speed_d: float = nan  # desired surge speed (m/s)
    xtrack: float = nan  # cross-track error from the path flown (m, > 0 to starboard)
    eso_hdg_z3: float = nan  # the heading ESO's total-disturbance estimate (rad/s^2)
    eso_spd_z2: float = nan  # the surge ESO's (m/s^2)
    tau_u_cmd: float = 0.0  # the controllers' surge force (N) and yaw moment (N m), before the mixer
    tau_r_cmd: float = 0.0
    tau_u: float = 0.0  # the thrusters' surge force (N) and yaw moment (N m): as commanded on the
    tau_r: float = 0.0  # vehicle (no thrust sensor), as delivered by the thruster model in uuv-sim
    rpm_port: float = 0.0  # the RPM commanded
    rpm_stbd: float = 0.0
    loop_period_ms: float = nan  # the control loop's last period and lateness (the vehicle)
    loop_late_ms: float = nan
    nav_age_ms: float = nan  # since the last nav sample arrived (the vehicle)
    overruns: int = 0  # loop overruns so far
    nav_meas_age_ms: float = nan  # since the sample steered by was measured (position, velocity)
    att_meas_age_ms: float = nan  # since its heading and yaw rate were measured (an AHRS beside a DVL)
    thrust_port: float = 0.0  # the thrust of the commanded RPM (N)
    thrust_stbd: float = 0.0
    reversals_port: int = 0  # hard reversals so far (core.vehicle.thruster_health; the vehicle)
    reversals_stbd: int = 0
    vel_ok: int = 0  # velocity over ground measured (bottom lock)
    pos_sigma_m: float = nan  # the onboard estimator's position uncertainty (NaN: ODOMETRY navigation)
    fixes: int = 0  # position fixes (GPS, acoustic) the onboard estimator took so far ...
    fixes_refused: int = 0  # ... and refused (outliers beyond its innovation gate, or too late)
    current_n: float = nan  # the water current the onboard estimator learnt (m/s, north, east; NaN: none)
    current_e: float = nan
    hdg_bias: float = nan  # the AHRS's heading bias the onboard estimator learnt (rad; NaN: none) ...
    hdg_bias_sd: float = nan  # ... and its standard deviation (rad)
    xtrack_leg: float = nan  # cross-track error from the leg's straight line, the polyline (m)
    on_arc: int = 0  # on a corner's arc (core.guidance.path)
    saturated: int = 0  # the mixer limited a thruster this step
    wp_dist: float = nan  # to the waypoint, or to the station-keeping point (m)
    target_bearing: float = nan  # bearing to it (rad)
    esc_rpm_port: float = nan  # the RPM the ESCs report (NaN: no report; uuv-sim: the motor's)
    esc_rpm_stbd: float = nan
    sysid: int = 0  # the identification manoeuvre's segment (core.guidance.sysid.Segment; 0: not flying it)
    depth: float = nan  # below the surface, from the pressure sensor (m, down; NaN: unknown)
    altitude: float = nan  # over the seabed, from the DVL (m; NaN: none, or no bottom in range)
    depth_d: float = nan  # the depth asked (m, down; NaN: no depth held)
    depth_v1: float = nan  # ... as the depth loop's reference shapes it (DS-ADRC's TD, the PID's ramp)
    eso_dep_z3: float = nan  # the depth ESO's total-disturbance estimate (m/s^2)
    tau_z_cmd: float = 0.0  # the depth loop's vertical force (N, down), before the thruster's limit
    thrust_vert: float = 0.0  # the vertical thruster's thrust of the commanded RPM (N, down)
    rpm_vert: float = 0.0  # its commanded RPM
    reversals_vert: int = 0  # its hard reversals so far
    esc_rpm_vert: float = nan  # the RPM its ESC reports


COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(TickRecord))
# Each column's unit ("" a count, a flag, a name or an index): the DataFlash log's FMTU says them
_UNIT_OF = {
    "s": ("t",),
    "m": ("x", "y", "xtrack", "pos_sigma_m", "xtrack_leg", "wp_dist", "depth", "altitude", "depth_d", "depth_v1"),
    "rad": ("psi", "psi_d", "target_bearing", "hdg_bias", "hdg_bias_sd"),
    "m/s": ("u", "v", "speed_d", "current_n", "current_e"),
    "rad/s": ("r",),
    "rad/s/s": ("eso_hdg_z3",),
    "m/s/s": ("eso_spd_z2", "eso_dep_z3"),
    "N": ("tau_u_cmd", "tau_u", "thrust_port", "thrust_stbd", "tau_z_cmd", "thrust_vert"),
    "N.m": ("tau_r_cmd", "tau_r"),
    "rpm": ("rpm_port", "rpm_stbd", "esc_rpm_port", "esc_rpm_stbd", "rpm_vert", "esc_rpm_vert"),
    "ms": ("loop_period_ms", "loop_late_ms", "nav_age_ms", "nav_meas_age_ms", "att_meas_age_ms"),
}
UNITS: dict[str, str] = {c: next((u for u, cs in _UNIT_OF.items() if c in cs), "") for c in COLUMNS}
# t to 0.1 ms whatever its size (days of monotonic clock); positions to 1 mm however far from the
# origin; the rest to 6 digits
FORMATS: tuple[str, ...] = tuple("{:.4f}" if c == "t" else "{:.3f}" if c in ("x", "y") else "{:.6g}" for c in COLUMNS)


def tick_record(
    t: float,
    nav,
    p,
    tau_u: float,
    tau_r: float,
    rpm_port: float,
    rpm_stbd: float,
    thrust_port: float,
    thrust_stbd: float,
) -> TickRecord:
    """The record of a tick at ``t`` from the nav state ``nav`` (None: none yet), the pilot's step
    ``p`` (core.pilot.PilotOutput; None: no route followed) and what went to the thrusters."""
    rec = TickRecord(
        t,
        tau_u=float(tau_u),
        tau_r=float(tau_r),
        rpm_port=float(rpm_port),
        rpm_stbd=float(rpm_stbd),
        thrust_port=float(thrust_port),
        thrust_stbd=float(thrust_stbd),
    )
    if nav is not None:
        rec.x, rec.y, rec.psi = float(nav.x_m), float(nav.y_m), float(nav.psi_rad)
        rec.u, rec.v, rec.r = float(nav.u_ms), float(nav.v_ms), float(nav.r_rads)
        rec.nav_meas_age_ms = (t - nav.t_s) * 1e3
        rec.att_meas_age_ms = (t - nav.att_time_s) * 1e3
        rec.vel_ok = int(bool(nav.vel_ok))
    if p is not None:
        g = p.guidance
        rec.wp_index, rec.psi_d, rec.speed_d, rec.xtrack = (
            int(g.wp_index),
            float(g.psi_d),
            float(g.speed_d),
            float(g.xtrack_m),
        )
        rec.wp_dist, rec.target_bearing = float(g.dist_m), float(g.beta_i)
        rec.xtrack_leg = float(getattr(g, "xtrack_leg_m", nan))  # station keeping has no leg
        rec.on_arc = int(bool(getattr(g, "on_arc", False)))
        rec.eso_hdg_z3, rec.eso_spd_z2 = float(p.heading.disturbance), float(p.surge.disturbance)
        rec.tau_u_cmd, rec.tau_r_cmd = float(p.tau_u_cmd), float(p.tau_r_cmd)
        rec.saturated = int(bool(p.mix.saturated))
        rec.sysid = int(getattr(g, "segment", 0))
    return rec


def format_row(rec: TickRecord) -> str:
    """One CSV line of :data:`COLUMNS` (no newline)."""
    return format_values(getattr(rec, c) for c in COLUMNS)


def format_values(values) -> str:
    """One CSV line of the values of :data:`COLUMNS`, in that order (a simulator's log arrays)."""
    return ",".join(f.format(v) if isinstance(v, float) else str(v) for f, v in zip(FORMATS, values))
