"""The one declaration of every tunable parameter, and the YAML loader that reads it.

Each :class:`ParamSpec` names a parameter once: its MAVLink ``param_id`` (<= 16 chars), its
place in the YAML config (``path``), default, range, unit and meaning. The YAML loader, the
MAVLink PARAM protocol and the parameter reference in the docs all read :data:`PARAMS`.

A :class:`Params` is an immutable, validated set of values. Changing one makes a new set, so an
accepted set is never half-updated.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml


class ConfigError(ValueError):
    """Bad user input in a config file or parameter write; the message names the field."""


def check_number(
    value: Any, where: str, lo: float | None = None, hi: float | None = None, integer: bool = False, unit: str = ""
) -> float:
    """``value`` (from YAML, a command line, a MAVLink write) as a finite number in [lo, hi], a whole
    one if ``integer``; else ConfigError naming ``where`` and what was expected. The one number
    check of the project: parameters, the app config, scenarios, hulls, CAN settings."""
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        bounds = (
            f" in [{lo:g}, {hi:g}]" if lo is not None and hi is not None else f" >= {lo:g}" if lo is not None else ""
        )
        raise ConfigError(f"{where}: expected {kind}{bounds}, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    if integer and x != round(x):
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
    if lo is not None and hi is None and x < lo:
        raise ConfigError(f"{where}: must be >= {lo:g}, got {value!r}")
    if lo is not None and hi is not None and not lo <= x <= hi:
        raise ConfigError(f"{where}: {x:g} is outside [{lo:g}, {hi:g}] {unit}".rstrip())
    return x


@dataclass(frozen=True)
class ParamSpec:
    name: str  # MAVLink param_id, at most 16 characters
    path: str  # dotted YAML path, e.g. "guidance.lookahead_m"
    default: float
    min: float
    max: float
    unit: str
    description: str
    integer: bool = False
    choices: tuple[str, ...] = ()  # names of an enumerated parameter; value = index
    disarmed_only: bool = False  # a MAVLink set while armed is refused (ArduPilot's "Param write denied")

    def check(self, value: Any, where: str | None = None) -> float:
        """Return ``value`` as this parameter's number, or raise ConfigError naming it."""
        where = where or self.path
        if self.choices and isinstance(value, str):
            key = value.strip().lower()
            if key not in self.choices:
                raise ConfigError(f"{where}: expected one of {', '.join(self.choices)}, got {value!r}")
            return float(self.choices.index(key))
        if self.choices and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise ConfigError(f"{where}: expected {self._expected()}, got {value!r}")
        return check_number(value, where, self.min, self.max, self.integer, self.unit)

    def _expected(self) -> str:
        if self.choices:
            return f"one of {', '.join(self.choices)} (or its index)"
        kind = "an integer" if self.integer else "a number"
        return f"{kind} in [{self.min:g}, {self.max:g}] {self.unit}".rstrip()


P = ParamSpec
CONTROLLERS = ("ds-adrc", "dsc", "pid")
GUIDANCE_LAWS = ("los", "ilos", "alos")

PARAMS: tuple[ParamSpec, ...] = (
    # --- which laws run ---
    P("PILOT_CTRL", "pilot.controller", 0, 0, 2, "", "Heading/surge controller", integer=True, choices=CONTROLLERS),
    P("WP_SPEED", "pilot.cruise_speed_ms", 1.0, 0.0, 3.0, "m/s", "Cruise speed over ground (paper: 1 m/s)"),
    # --- navigation timing (how late and slow samples are used) ---
    P(
        "NAV_PRED",
        "pilot.nav_timing",
        1,
        0,
        1,
        "",
        "Use nav timestamps: observers take each sample once at its measurement time, states are predicted to the "
        "control instant (0: every tick's nav is new and current, the paper's form)",
        integer=True,
    ),
    P(
        "NAV_SCHED",
        "pilot.nav_schedule",
        1,
        0,
        1,
        "",
        "Schedule the DS-ADRC observers by their channel's measured sample interval and noise (ADH_ESO_WN, "
        "ADS_ESO_WN; NAV_PRED = 1): an observer faster than its samples support passes their noise to the thrusters",
        integer=True,
    ),
    P(
        "NAV_PRED_MAX",
        "pilot.nav_predict_max_s",
        0.5,
        0.0,
        5.0,
        "s",
        "Longest a sample is carried forward; older, the observers coast on their own estimate",
    ),
    # --- station keeping (LOITER, HOLD, waypoint holds; ArduPilot Rover's names) ---
    P(
        "LOIT_RADIUS",
        "loiter.radius_m",
        2.0,
        0.5,
        100.0,
        "m",
        "Drift freely within this distance of the loiter point; pushed outside it, drive back",
    ),
    P(
        "LOIT_SPEED_GAIN",
        "loiter.speed_gain",
        0.5,
        0.01,
        10.0,
        "1/s",
        "Approach speed per metre of distance to the loiter point",
    ),
    P("LOIT_SPEED_MIN", "loiter.speed_min_ms", 0.3, 0.0, 3.0, "m/s", "Slowest approach (enough steerage to turn)"),
    P(
        "MIS_DONE_BEHAVE",
        "mission.done_behaviour",
        0,
        0,
        2,
        "",
        "After the last mission item: HOLD where the vehicle is (keeping station if HOLD_KEEP_POS), LOITER at the "
        "last waypoint (ArduPilot Rover's parameter), or SURFACE",
        integer=True,
        choices=("hold", "loiter", "surface"),
    ),
    P(
        "HOLD_KEEP_POS",
        "loiter.hold_keeps_position",
        1,
        0,
        1,
        "",
        "HOLD keeps station where it began, as LOITER (MAVSDK's hold, QGC's Pause); 0: HOLD stops the thrusters and "
        "the vehicle drifts (ArduPilot Rover's Hold)",
        integer=True,
    ),
    # --- guidance (paper eq. 3-5) ---
    P("LOS_LAW", "guidance.law", 0, 0, 2, "", "Guidance law", integer=True, choices=GUIDANCE_LAWS),
    P(
        "LOS_DELTA",
        "guidance.lookahead_m",
        6.0,
        0.5,
        50.0,
        "m",
        "LOS lookahead distance Delta (paper: 2-6 hull lengths)",
    ),
    P(
        "WP_RADIUS",
        "guidance.accept_radius_m",
        2.0,
        0.1,
        50.0,
        "m",
        "Leg switch when distance to the waypoint < R_accept",
    ),
    P(
        "WP_PASS",
        "guidance.switch_when_passed",
        1,
        0,
        1,
        "",
        "Also switch legs once past the waypoint's perpendicular (ArduPilot, PX4)",
        integer=True,
    ),
    P(
        "WP_FILLET",
        "guidance.corner_arcs",
        1,
        0,
        1,
        "",
        "Fly corners on arcs tangent to both legs, cutting at most R_accept (0: the paper's legs, switched at "
        "R_accept)",
        integer=True,
    ),
    P(
        "ATC_STR_RAT_MAX",
        "guidance.turn_rate_max_dps",
        8.0,
        1.0,
        90.0,
        "deg/s",
        "Turn rate allowed on a corner arc: the vehicle slows to rate x radius",
    ),
    P(
        "WP_ACCEL",
        "guidance.corner_accel_ms2",
        0.1,
        0.01,
        2.0,
        "m/s^2",
        "Braking before and speeding up after a corner arc or pivot",
    ),
    P(
        "WP_PIVOT_ANGLE",
        "guidance.pivot_angle_deg",
        0.0,
        0.0,
        180.0,
        "deg",
        "Pivot on the spot at corners turning more than this (0: never)",
    ),
    P("WP_PIVOT_RATE", "guidance.pivot_rate_dps", 10.0, 1.0, 90.0, "deg/s", "Turn rate of a pivot"),
    P(
        "LOS_SS_U0",
        "guidance.sideslip_fade_start_ms",
        0.2,
        0.0,
        3.0,
        "m/s",
        "Sideslip compensation off below this surge speed",
    ),
    P(
        "LOS_SS_U1",
        "guidance.sideslip_fade_full_ms",
        0.5,
        0.01,
        3.0,
        "m/s",
        "Sideslip compensation fully on above this surge speed",
    ),
    P(
        "LOS_SS_TAU",
        "guidance.sideslip_filter_s",
        0.5,
        0.0,
        60.0,
        "s",
        "Sideslip low-pass time constant (0: unfiltered, as printed)",
    ),
    P(
        "LOS_SS_SAMPLES",
        "guidance.sideslip_filter_samples",
        5.0,
        0.0,
        100.0,
        "",
        "Sideslip low-pass spans at least this many velocity sample intervals (NAV_PRED = 1): longer for a slow DVL",
    ),
    P(
        "LOS_SS_ORDER",
        "guidance.sideslip_filter_order",
        1,
        1,
        2,
        "",
        "Sideslip low-pass order: 1 one stage of LOS_SS_TAU, 2 two stages of LOS_SS_TAU/2 (same lag, steeper "
        "roll-off for noisy or slow velocity)",
        integer=True,
    ),
    P(
        "LOS_SS_SRC",
        "guidance.sideslip_source",
        0,
        0,
        1,
        "",
        "Sideslip compensation: 0 the crab measured over ground, atan2(v, u) (the paper); 1 the same less the crab "
        "the current triangle gives at the heading, plus the one it needs on the desired course (the current "
        "estimate's share no longer turns with the heading: for a hull whose sway a turn drives hard where the "
        "current is a large part of the speed over ground)",
        integer=True,
    ),
    P(
        "LOS_SS_WTAU",
        "guidance.sideslip_water_filter_s",
        10.0,
        0.5,
        120.0,
        "s",
        "LOS_SS_SRC = 1: low-pass of the water-relative sideslip and speed and of the current estimate the current "
        "triangle is drawn with (longer than the sway's transient after a turn)",
    ),
    P("ILOS_SIGMA", "guidance.ilos_sigma", 1.0, 0.0, 10.0, "", "Integral LOS gain sigma (Borhaug et al. 2008)"),
    P(
        "ALOS_GAMMA",
        "guidance.alos_gamma",
        0.02,
        0.0,
        1.0,
        "1/(m s)",
        "Adaptive LOS sideslip adaptation gain (Fossen et al. 2015)",
    ),
    P("ALOS_BMAX", "guidance.alos_beta_max_deg", 40.0, 0.0, 89.0, "deg", "Adaptive LOS sideslip estimate limit"),
    # --- DS-ADRC heading (eq. 12-32) ---
    P("ADH_TD_R", "ds_adrc.heading.td_r", 0.8, 0.01, 100.0, "rad/s^2", "Heading TD speed factor r"),
    P(
        "ADH_TD_H",
        "ds_adrc.heading.td_h",
        0.05,
        0.001,
        1.0,
        "s",
        "Heading TD filter step h0 of fhan (paper 0.02; larger widens fhan's linear zone so noise does not make it "
        "bang-bang)",
    ),
    P(
        "ADH_RATE_MAX",
        "ds_adrc.heading.td_rate_max_dps",
        0.0,
        0.0,
        360.0,
        "deg/s",
        "Turn-rate limit on the heading TD's rate v12 (0: none, as eq. 12)",
    ),
    P("ADH_DELTA", "ds_adrc.heading.fal_delta", 0.1, 1e-4, 10.0, "rad", "ESO fal linear band delta"),
    P(
        "ADH_BETA1",
        "ds_adrc.heading.beta1",
        19.5,
        0.0,
        1e5,
        "1/s",
        "ESO gain beta11 (paper 100; default: observer bandwidth 6.5 rad/s, 3 w)",
    ),
    P(
        "ADH_BETA2",
        "ds_adrc.heading.beta2",
        40.08,
        0.0,
        1e6,
        "",
        "ESO gain beta12 (paper 300; default 3 w^2 delta^0.5)",
    ),
    P(
        "ADH_BETA3",
        "ds_adrc.heading.beta3",
        48.84,
        0.0,
        1e7,
        "",
        "ESO gain beta13 (paper 1000; default w^3 delta^0.75)",
    ),
    P(
        "ADH_B0",
        "ds_adrc.heading.b0",
        0.0595,
        1e-4,
        10.0,
        "rad/s^2/(N m)",
        "Input gain b10 (model: 0.0595; paper prints 0.025)",
    ),
    P("ADH_K1", "ds_adrc.heading.k1", 2.0, 0.0, 100.0, "1/s", "First surface gain k11"),
    P("ADH_K2", "ds_adrc.heading.k2", 2.0, 0.0, 100.0, "1/s", "Second surface gain k12"),
    P("ADH_TAU", "ds_adrc.heading.tau", 0.15, 0.001, 10.0, "s", "DSC filter time constant tau11 (paper 0.1)"),
    P(
        "ADH_FB_EST",
        "ds_adrc.heading.feedback_from_eso",
        1,
        0,
        1,
        "",
        "Surfaces use the ESO's psi, r (z11, z12) carried to the control instant instead of the measurement carried "
        "there (NAV_PRED = 1 only)",
        integer=True,
    ),
    P(
        "ADH_ESO_WN",
        "ds_adrc.heading.eso_noise_bandwidth",
        4.5,
        0.0,
        100.0,
        "rad/s",
        "Heading ESO bandwidth allowed at a heading noise density (sigma^2 x sample interval) of 1e-5 rad^2 s (0.45 "
        "deg at 5 Hz), scaling as density^(-1/5); never above the bandwidth of ADH_BETA1-3 (0: not scheduled)",
    ),
    P(
        "ADH_TAU_SMP",
        "ds_adrc.heading.tau_samples",
        1.25,
        0.0,
        100.0,
        "",
        "tau11 spans at least this many heading sample intervals (NAV_SCHED = 1): 0.25 s for a 5 Hz heading, ADH_TAU "
        "at 50 Hz",
    ),
    P("ADH_ESO_SUB", "ds_adrc.heading.eso_substeps", 4, 1, 64, "", "ESO Euler substeps per control step", integer=True),
    # --- DS-ADRC surge (eq. 33) ---
    P("ADS_TD_R", "ds_adrc.surge.td_r", 0.8, 0.01, 100.0, "m/s^2", "Surge TD speed factor r"),
    P("ADS_TD_H", "ds_adrc.surge.td_h", 0.02, 0.001, 1.0, "s", "Surge TD filter step h0"),
    P("ADS_DELTA", "ds_adrc.surge.fal_delta", 0.1, 1e-4, 10.0, "m/s", "ESO fal linear band delta"),
    P("ADS_ALPHA", "ds_adrc.surge.fal_alpha", 0.5, 0.01, 1.0, "", "ESO fal exponent (paper leaves it open)"),
    P(
        "ADS_BETA1",
        "ds_adrc.surge.beta1",
        8.0,
        0.0,
        1e5,
        "1/s",
        "ESO gain beta21 (paper 100; default: observer bandwidth 4 rad/s, 2 w)",
    ),
    P("ADS_BETA2", "ds_adrc.surge.beta2", 5.06, 0.0, 1e7, "", "ESO gain beta22 (paper 1000; default w^2 delta^0.5)"),
    P(
        "ADS_B0",
        "ds_adrc.surge.b0",
        0.0241,
        1e-4,
        10.0,
        "m/s^2/N",
        "Input gain b20 (model: 1/m11 = 0.0241; paper prints 0.06)",
    ),
    P("ADS_K1", "ds_adrc.surge.k1", 5.0, 0.0, 100.0, "1/s", "Surface gain k21"),
    P(
        "ADS_FB_EST",
        "ds_adrc.surge.feedback_from_eso",
        1,
        0,
        1,
        "",
        "Surface uses the ESO's speed z21 carried to the control instant instead of the measurement (NAV_PRED = 1 "
        "only)",
        integer=True,
    ),
    P(
        "ADS_ESO_WN",
        "ds_adrc.surge.eso_noise_bandwidth",
        4.5,
        0.0,
        100.0,
        "rad/s",
        "Surge ESO bandwidth allowed at a speed noise density of 1e-4 (m/s)^2 s (0.022 m/s at 5 Hz), scaling as "
        "density^(-1/3); never above the bandwidth of ADS_BETA1-2 (0: not scheduled)",
    ),
    P("ADS_ESO_SUB", "ds_adrc.surge.eso_substeps", 4, 1, 64, "", "ESO Euler substeps per control step", integer=True),
    # --- DSC baseline (section 5), current-only gain set by default ---
    P("DSC_K11", "dsc.k11", 0.8, 0.0, 100.0, "1/s", "DSC first heading surface gain"),
    P("DSC_K12", "dsc.k12", 1.0, 0.0, 100.0, "1/s", "DSC second heading surface gain"),
    P("DSC_TAU", "dsc.tau", 0.1, 0.001, 10.0, "s", "DSC filter time constant"),
    P("DSC_K21", "dsc.k21", 1.0, 0.0, 100.0, "1/s", "DSC surge surface gain"),
    P(
        "DSC_KNOW_CUR",
        "dsc.knows_current",
        1,
        0,
        1,
        "",
        "DSC model uses the nav state's current (the paper's simulation; 0: assumes still water)",
        integer=True,
    ),
    # --- PID baseline (ArduPilot Rover style: heading -> rate -> moment; speed -> force) ---
    P("PID_HDG_P", "pid.heading_p", 2.0, 0.0, 20.0, "1/s", "Heading error to desired turn rate"),
    P("PID_RATE_MAX", "pid.rate_max_dps", 30.0, 1.0, 360.0, "deg/s", "Desired turn-rate limit"),
    P("PID_STR_FF", "pid.rate_ff", 5.0, 0.0, 1000.0, "N m s/rad", "Turn-rate feed-forward"),
    P("PID_STR_P", "pid.rate_p", 80.0, 0.0, 1000.0, "N m s/rad", "Turn-rate P"),
    P("PID_STR_I", "pid.rate_i", 5.0, 0.0, 1000.0, "N m/rad", "Turn-rate I"),
    P("PID_STR_D", "pid.rate_d", 0.0, 0.0, 1000.0, "N m s^2/rad", "Turn-rate D"),
    P("PID_STR_IMAX", "pid.rate_imax_nm", 10.0, 0.0, 100.0, "N m", "Turn-rate integrator limit"),
    P("PID_SPD_FF", "pid.speed_ff", 8.3, 0.0, 1000.0, "N s/m", "Speed feed-forward"),
    P("PID_SPD_P", "pid.speed_p", 60.0, 0.0, 1000.0, "N s/m", "Speed P"),
    P("PID_SPD_I", "pid.speed_i", 20.0, 0.0, 1000.0, "N/m", "Speed I"),
    P("PID_SPD_IMAX", "pid.speed_imax_n", 60.0, 0.0, 500.0, "N", "Speed integrator limit"),
    # --- failsafes ---
    P(
        "FS_DEPTH_TOUT",
        "failsafe.depth_timeout_s",
        1.0,
        0.1,
        10.0,
        "s",
        "A depth older than this is stale: the vertical thruster stops, depth modes are refused",
    ),
    P(
        "FS_DEPTH_ACT",
        "failsafe.depth_action",
        0,
        0,
        1,
        "",
        "Action when the depth goes stale below the surface: SURFACE (the vertical thruster up, open loop) or HOLD "
        "(station keeping; unpowered, the buoyant vehicle rises)",
        integer=True,
        choices=("surface", "hold"),
    ),
    P(
        "FS_DEPTH_ERR",
        "failsafe.depth_error_m",
        1.0,
        0.0,
        100.0,
        "m",
        "Depth more than this from the depth loop's reference for FS_DEPTH_ERR_T: SURFACE (0: off)",
    ),
    P("FS_DEPTH_ERR_T", "failsafe.depth_error_s", 10.0, 0.5, 600.0, "s", "How long the depth error may last"),
    P(
        "FS_ALT_MIN",
        "failsafe.min_altitude_m",
        1.0,
        0.0,
        100.0,
        "m",
        "The DVL's altitude over the seabed below this, below the surface: SURFACE (0: off)",
    ),
    P(
        "FS_NAV_TOUT",
        "failsafe.nav_timeout_s",
        0.5,
        0.05,
        10.0,
        "s",
        "Navigation older than this: thrusters stop, mode HOLD",
    ),
    P(
        "FS_ESC_TOUT",
        "failsafe.esc_timeout_s",
        0.5,
        0.05,
        10.0,
        "s",
        "ESC status older than this (or a bus fault) while armed: disarm",
    ),
    P(
        "FS_GCS_TOUT",
        "failsafe.gcs_timeout_s",
        5.0,
        1.0,
        600.0,
        "s",
        "No GCS heartbeat for this long (after one was seen): FS_GCS_ACT",
    ),
    P(
        "FS_GCS_ACT",
        "failsafe.gcs_action",
        1,
        0,
        2,
        "",
        "Action on GCS loss",
        integer=True,
        choices=("continue", "hold", "rtl"),
    ),
    P(
        "FS_POS_SIGMA",
        "failsafe.position_sigma_m",
        20.0,
        0.0,
        10000.0,
        "m",
        "Estimated position uncertainty (one sigma, onboard estimator) above this: arming refused, and armed the "
        "position failsafe FS_POS_ACT (0: no limit)",
    ),
    P(
        "FS_POS_ACT",
        "failsafe.position_action",
        1,
        0,
        1,
        "",
        "Action when the position is more uncertain than FS_POS_SIGMA: report (fly on by dead reckoning) or hold "
        "(HOLD, thrusters stopped: a positively buoyant hull surfaces for a fix; ArduPilot Rover's FS_EKF_ACTION)",
        integer=True,
        choices=("report", "hold"),
    ),
    P(
        "FS_DVL_TOUT",
        "failsafe.velocity_timeout_s",
        2.0,
        0.0,
        600.0,
        "s",
        "Velocity over ground not measured (DVL bottom lock lost) this long: FS_DVL_ACT",
    ),
    P(
        "FS_DVL_ACT",
        "failsafe.velocity_action",
        0,
        0,
        2,
        "",
        "Action when bottom lock is lost: crab (go on; LOS learns the crab angle from the cross-track error, as "
        "ALOS), hold, or loiter",
        integer=True,
        choices=("crab", "hold", "loiter"),
    ),
    P(
        "FS_OVR_BURST",
        "failsafe.overrun_burst",
        5,
        0,
        1000,
        "",
        "Consecutive loop overruns that switch to HOLD (the overrun failsafe; 0: off)",
        integer=True,
    ),
    # --- arming (ArduPilot's AP_Arming; core.vehicle.arming) ---
    P(
        "ARMING_CHECK",
        "arming.checks",
        1,
        0,
        2**28 - 1,
        "",
        "Pre-arm checks to run, a bitmask (ArduPilot's bits): 1 all, 2 depth sensor (baro), 8 GPS, 16 navigation "
        "(INS), 32 parameters, 256 battery, 1024 logging; the UUV's: 2^24 DVL, 2^25 acoustic positioning, "
        "2^26 ESCs, 2^27 clock sync; 0 none (the mode's own needs and the fence are always checked)",
        integer=True,
    ),
    # --- battery (ArduPilot's BATT_* names; voltage and current from the ESCs' status frames) ---
    P(
        "BATT_ARM_VOLT",
        "battery.arm_voltage_v",
        0.0,
        0.0,
        100.0,
        "V",
        "Arming refused below this pack voltage (0: off)",
    ),
    P(
        "BATT_ARM_MAH",
        "battery.arm_mah",
        0.0,
        0.0,
        1e6,
        "mAh",
        "Arming refused with less than this charge left (0: off; needs BATT_CAPACITY)",
    ),
    P(
        "BATT_CAPACITY",
        "battery.capacity_mah",
        18000.0,
        0.0,
        1e6,
        "mAh",
        "Pack capacity (0: remaining unknown; default a Blue Robotics 18 Ah pack)",
    ),
    P(
        "BATT_LOW_VOLT",
        "battery.low_voltage_v",
        14.0,
        0.0,
        100.0,
        "V",
        "Low battery below this voltage for BATT_LOW_TIMER (0: off)",
    ),
    P(
        "BATT_CRT_VOLT",
        "battery.critical_voltage_v",
        13.2,
        0.0,
        100.0,
        "V",
        "Critical battery below this voltage for BATT_LOW_TIMER (0: off)",
    ),
    P(
        "BATT_LOW_MAH",
        "battery.low_mah",
        0.0,
        0.0,
        1e6,
        "mAh",
        "Low battery when less than this charge is left (0: off)",
    ),
    P(
        "BATT_CRT_MAH",
        "battery.critical_mah",
        0.0,
        0.0,
        1e6,
        "mAh",
        "Critical battery when less than this charge is left (0: off)",
    ),
    P(
        "BATT_LOW_TIMER",
        "battery.low_timer_s",
        10.0,
        0.0,
        120.0,
        "s",
        "The voltage must stay below a threshold this long (sag under load is not a low battery)",
    ),
    P(
        "BATT_FS_LOW_ACT",
        "battery.low_action",
        0,
        0,
        2,
        "",
        "Action on a low battery (ArduPilot Rover's numbers)",
        integer=True,
        choices=("none", "rtl", "hold"),
    ),
    P(
        "BATT_FS_CRT_ACT",
        "battery.critical_action",
        2,
        0,
        2,
        "",
        "Action on a critical battery",
        integer=True,
        choices=("none", "rtl", "hold"),
    ),
    # --- motor test (MAV_CMD_DO_MOTOR_TEST, disarmed only: the first wet test) ---
    P(
        "MOT_TEST_MAX",
        "motor_test.max_percent",
        30.0,
        0.0,
        100.0,
        "%",
        "Largest thrust a motor test may ask for, as a share of full thrust",
    ),
    P("MOT_TEST_TMAX", "motor_test.max_time_s", 10.0, 0.1, 60.0, "s", "Longest a motor test may run"),
    # --- geofence (MISSION_TYPE_FENCE; ArduPilot's names) ---
    P(
        "FENCE_ENABLE",
        "fence.enable",
        1,
        0,
        1,
        "",
        "Act on the uploaded fence (no fence uploaded: nothing to breach)",
        integer=True,
    ),
    P(
        "FENCE_ACTION",
        "fence.action",
        1,
        0,
        3,
        "",
        "On a breach: report only, RTL (HOLD without a home), HOLD, or LOITER where the breach was seen (3 is this "
        "vehicle's, not Rover's)",
        integer=True,
        choices=("report", "rtl", "hold", "loiter"),
    ),
    # --- identification manoeuvre (SYSID mode, core.guidance.sysid) ---
    P(
        "SID_SPEED",
        "sysid.speed_ms",
        1.0,
        0.1,
        3.0,
        "m/s",
        "Cruise speed of the identification manoeuvre's settle and yaw segments (SYSID mode)",
    ),
    P(
        "SID_MOMENT",
        "sysid.moment_percent",
        12.0,
        1.0,
        50.0,
        "%",
        "The manoeuvre's yaw-moment excitation, as a share of the pair's full moment (2 MIX_ARM THR_MAX_N)",
    ),
    P(
        "SID_ZZ_DEG",
        "sysid.zigzag_deg",
        10.0,
        2.0,
        45.0,
        "deg",
        "The zigzag's heading switch angle either side of its start (the classic 10/10)",
    ),
    P(
        "SID_B0_SCALE",
        "sysid.b0_scale",
        2.0,
        1.0,
        10.0,
        "",
        "The manoeuvre's closed loops (its heading and speed holds) use b0 this many times ADH_B0 and ADS_B0: on a "
        "hull not identified yet a b0 above the true one only slows them, one below it makes them chatter",
    ),
    P(
        "SID_REV_MAX",
        "sysid.max_reversals_per_min",
        30.0,
        0.0,
        600.0,
        "1/min",
        "SYSID ends in HOLD when either thruster reverses hard more often than this over the last 30 s (its PRBS "
        "asks for under 15 a minute; 0: never)",
    ),
    P(
        "SID_RADIUS",
        "sysid.radius_m",
        300.0,
        10.0,
        10000.0,
        "m",
        "SYSID ends in HOLD when the vehicle is farther than this from where the manoeuvre began (it drifts with the "
        "water: 0.5 m/s of current is 180 m in its 6 minutes)",
    ),
    P(
        "SID_DEPTH",
        "sysid.heave_depth_m",
        3.0,
        0.0,
        100.0,
        "m",
        "Depth of the manoeuvre's heave segments, flown last when a depth is measured (0: none)",
    ),
    P(
        "SID_HEAVE",
        "sysid.heave_force_percent",
        30.0,
        1.0,
        80.0,
        "%",
        "The heave segment's vertical force excitation, as a share of the vertical thruster's (THR_V_MAX_N)",
    ),
    # --- logging ---
    P(
        "LOG_DISARMED",
        "log.disarmed",
        0,
        0,
        1,
        "",
        "Write the control log while disarmed too (as ArduPilot's LOG_DISARMED; 0: from arming to disarming only)",
        integer=True,
    ),
    # --- MAVLink ---
    P(
        "MIS_ITEM0_HOME",
        "mavlink.item0_is_home",
        2,
        0,
        2,
        "",
        "Mission item 0 on the wire: spec (the first item: PX4, MAVSDK's Mission plugin), home (ArduPilot: QGC, "
        "MAVProxy, Mission Planner), or auto: per upload, home when item 0 is a waypoint in an absolute-altitude "
        "global frame, as those GCSs write the home",
        integer=True,
        choices=("spec", "home", "auto"),
        disarmed_only=True,
    ),
    # --- depth ---
    P(
        "BARO_SPEC_GRAV",
        "depth.specific_gravity",
        1.0,
        0.9,
        1.1,
        "",
        "Specific gravity of the water for depth from pressure: 1.0 fresh, 1.024 salt (ArduSub's parameter; "
        "density = 1000 kg/m^3 x it)",
    ),
    P(
        "DEPTH_CTRL",
        "depth.controller",
        0,
        0,
        1,
        "",
        "Depth controller: DS-ADRC (the paper's structure in heave) or a PID",
        integer=True,
        choices=("ds-adrc", "pid"),
    ),
    P("DEPTH_SPD_DN", "depth.descent_speed_ms", 0.15, 0.01, 1.0, "m/s", "Fastest descent the depth reference asks"),
    P("DEPTH_SPD_UP", "depth.ascent_speed_ms", 0.15, 0.01, 1.0, "m/s", "Fastest ascent the depth reference asks"),
    P("DEPTH_MAX", "depth.max_depth_m", 50.0, 0.5, 1000.0, "m", "Deepest a mission, target or hold may ask (m)"),
    # --- DS-ADRC depth (the heading's structure in heave: TD, third-order ESO, two surfaces) ---
    P("ADZ_TD_R", "ds_adrc.depth.td_r", 0.05, 0.001, 10.0, "m/s^2", "Depth TD speed factor r (largest acceleration)"),
    P("ADZ_TD_H", "ds_adrc.depth.td_h", 0.1, 0.001, 1.0, "s", "Depth TD filter step h0 of fhan"),
    P("ADZ_DELTA", "ds_adrc.depth.fal_delta", 0.1, 1e-4, 10.0, "m", "Depth ESO fal linear band delta"),
    P("ADZ_BETA1", "ds_adrc.depth.beta1", 6.0, 0.0, 1e5, "1/s", "Depth ESO gain beta1 (bandwidth 2 rad/s: 3 w)"),
    P("ADZ_BETA2", "ds_adrc.depth.beta2", 3.795, 0.0, 1e6, "", "Depth ESO gain beta2 (3 w^2 delta^0.5)"),
    P("ADZ_BETA3", "ds_adrc.depth.beta3", 1.423, 0.0, 1e7, "", "Depth ESO gain beta3 (w^3 delta^0.75)"),
    P(
        "ADZ_B0",
        "ds_adrc.depth.b0",
        0.01276,
        1e-5,
        10.0,
        "m/s^2/N",
        "Heave input gain b0 = 1/(m - Z_wdot) (model: 1/78.4 kg)",
    ),
    P("ADZ_K1", "ds_adrc.depth.k1", 0.6, 0.0, 100.0, "1/s", "Depth first surface gain"),
    P("ADZ_K2", "ds_adrc.depth.k2", 1.5, 0.0, 100.0, "1/s", "Heave-rate second surface gain"),
    P("ADZ_TAU", "ds_adrc.depth.tau", 0.3, 0.001, 10.0, "s", "Depth DSC filter time constant"),
    P("ADZ_ESO_SUB", "ds_adrc.depth.eso_substeps", 4, 1, 64, "", "Depth ESO Euler substeps per step", integer=True),
    # --- PID depth (ArduSub's shape: depth error -> climb rate -> force) ---
    P("PIDZ_POS_P", "pid.depth.position_p", 0.5, 0.0, 10.0, "1/s", "Depth error to desired heave rate"),
    P("PIDZ_VEL_P", "pid.depth.velocity_p", 150.0, 0.0, 5000.0, "N s/m", "Heave-rate error to force"),
    P("PIDZ_VEL_I", "pid.depth.velocity_i", 40.0, 0.0, 5000.0, "N/m", "Heave-rate integrator (holds the net buoyancy)"),
    P("PIDZ_IMAX", "pid.depth.imax_n", 15.0, 0.0, 100.0, "N", "Heave integrator limit"),
    P("PIDZ_VEL_TAU", "pid.depth.velocity_filter_s", 0.3, 0.0, 5.0, "s", "Low-pass of the heave rate differenced"),
    # --- the vertical thruster ---
    P(
        "THR_V_MAX_N",
        "mixer.vertical_max_thrust_n",
        20.0,
        1.0,
        1000.0,
        "N",
        "Thrust of the vertical thruster at full RPM",
        disarmed_only=True,
    ),
    P(
        "THR_V_MAX_RPM",
        "mixer.vertical_max_rpm",
        100.0,
        1.0,
        20000.0,
        "rpm",
        "RPM limit of the vertical thruster",
        disarmed_only=True,
    ),
    # --- mixer and thrusters ---
    P(
        "MIX_ARM",
        "mixer.arm_m",
        0.2,
        0.01,
        2.0,
        "m",
        "Lateral distance of each thruster from the centreline",
        disarmed_only=True,
    ),
    P(
        "THR_MAX_N",
        "mixer.max_thrust_n",
        80.0,
        1.0,
        1000.0,
        "N",
        "Thrust of one thruster at full RPM",
        disarmed_only=True,
    ),
    P("THR_MAX_RPM", "mixer.max_rpm", 2000.0, 1.0, 20000.0, "rpm", "RPM limit of one thruster", disarmed_only=True),
    P(
        "THR_ASTERN",
        "mixer.astern_ratio",
        1.0,
        0.1,
        1.0,
        "",
        "Thrust astern over thrust ahead at the same RPM (real propellers 0.6-0.8; 1: the MkII's symmetric curve)",
        disarmed_only=True,
    ),
    P(
        "THR_TAU_UP",
        "mixer.lag_up_s",
        0.0,
        0.0,
        2.0,
        "s",
        "The motors' lag spinning up (|RPM| growing towards the command): DS-ADRC's observers are told the thrust "
        "through this lag instead of the command (uuv-identify's spin-up; 0: the command, as the paper)",
        disarmed_only=True,
    ),
    P(
        "THR_TAU_DN",
        "mixer.lag_down_s",
        0.0,
        0.0,
        2.0,
        "s",
        "The motors' lag spinning down or reversing (uuv-identify's spin-down; 0: THR_TAU_UP)",
        disarmed_only=True,
    ),
)
del P

SPECS: dict[str, ParamSpec] = {s.name: s for s in PARAMS}
_BY_PATH: dict[str, ParamSpec] = {s.path: s for s in PARAMS}


def spec_for(key: str) -> ParamSpec | None:
    """A parameter by its YAML path ("guidance.lookahead_m") or its MAVLink name ("LOS_DELTA")."""
    return _BY_PATH.get(key) or SPECS.get(key)


assert all(len(s.name) <= 16 for s in PARAMS), "MAVLink param_id is at most 16 characters"
assert len(SPECS) == len(PARAMS) and len(_BY_PATH) == len(PARAMS)


class Params(Mapping[str, float]):
    """An immutable, validated set of parameter values keyed by MAVLink name."""

    __slots__ = ("_values",)

    def __init__(self, values: Mapping[str, float] | None = None):
        merged = {s.name: float(s.default) for s in PARAMS}
        for name, value in (values or {}).items():
            spec = SPECS.get(name)
            if spec is None:
                raise ConfigError(f"unknown parameter {name!r}")
            merged[name] = spec.check(value, name)
        self._values = merged

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def replace(self, **values: Any) -> Params:
        """A new set with some values changed (validated); this set is unchanged."""
        return Params({**self._values, **values})

    def choice(self, name: str) -> str:
        """The name of an enumerated parameter's current value."""
        return SPECS[name].choices[int(self._values[name])]

    def __repr__(self) -> str:
        changed = {k: v for k, v in self._values.items() if v != SPECS[k].default}
        return f"Params({changed})"


# -- parameters that differ lane by lane -----------------------------------------------------
# A tuning campaign flies each candidate gain set over the same draws; one candidate a batch,
# every candidate pays the batch step's fixed cost again (sitl.bringup.tune). A LaneParams is a
# Params whose values for some of LANE_PARAMS are (N,) arrays, one value a lane: the pilot built
# from it flies every candidate in one batch, each lane with its own gains and the arithmetic it
# would have on its own (tests/unit/test_lane_params.py holds a lane of a mixed batch bitwise
# equal to the same lane flown with its own Params). LANE_PARAMS is the one list of what the
# core's lane code takes per lane: the heading loop's observer, surfaces and TD, both loops' b0,
# the sideslip's source and filter (its time constant 0 in all lanes or none) and the thrust
# curve's astern ratio. Another parameter given per lane is refused by name.
LANE_PARAMS = frozenset(
    {
        "ADH_BETA1",
        "ADH_BETA2",
        "ADH_BETA3",
        "ADH_K1",
        "ADH_K2",
        "ADH_TD_R",
        "ADH_B0",
        "ADS_B0",
        "LOS_SS_SRC",
        "LOS_SS_TAU",
        "THR_ASTERN",
    }
)


class LaneParams(Params):
    """``base`` with the parameters of ``per_lane`` as (N,) float arrays (each value checked as
    the parameter's own); ``lanes[name]`` is that array, any other name the base's value."""

    __slots__ = ("lanes", "n")

    def __init__(self, base: Params, per_lane: Mapping[str, Sequence[float]]):
        super().__init__(dict(base))
        lanes: dict[str, np.ndarray] = {}
        n = None
        for name, values in per_lane.items():
            if name not in LANE_PARAMS:
                known = ", ".join(sorted(LANE_PARAMS))
                raise ConfigError(f"{name}: cannot differ lane by lane (those that can: {known})")
            spec = SPECS[name]
            checked = np.array([spec.check(v, f"{name}[{j}]") for j, v in enumerate(values)], float)
            if n is not None and len(checked) != n:
                raise ConfigError(f"{name}: {len(checked)} lanes, the others have {n}")
            n = len(checked)
            lanes[name] = checked
        self.lanes = lanes
        self.n = n or 0

    def __getitem__(self, name: str):
        a = self.lanes.get(name)
        return self._values[name] if a is None else a

    def replace(self, **values) -> LaneParams:
        """A new set with some single values changed; a name given here no longer differs by lane."""
        base = Params(self._values).replace(**values)
        return LaneParams(base, {k: v for k, v in self.lanes.items() if k not in values})

    def choice(self, name: str) -> str:
        if name in self.lanes:
            raise ConfigError(f"{name} differs lane by lane: no one choice")
        return super().choice(name)

    def __repr__(self) -> str:
        return f"LaneParams({super().__repr__()}, per lane: {', '.join(sorted(self.lanes))}; {self.n} lanes)"


def params_from_mapping(tree: Mapping[str, Any], base: Params | None = None, source: str = "config") -> Params:
    """Params from a nested YAML mapping (paths as in :data:`PARAMS`) and/or MAVLink names.

    ``{"guidance": {"lookahead_m": 4}}``, ``{"guidance.lookahead_m": 4}`` and ``{"LOS_DELTA": 4}``
    are the same setting. Unknown keys are errors (a typo must not be silently ignored).
    """
    values: dict[str, float] = {}
    for path, value in _flatten(tree, "", source):
        spec = _BY_PATH.get(path) or SPECS.get(path)
        if spec is None:
            raise ConfigError(f"{source}: unknown parameter {path!r}")
        values[spec.name] = spec.check(value, f"{source}: {path}")
    return (base or Params()).replace(**values)


def _flatten(tree: Any, prefix: str, source: str) -> Iterator[tuple[str, Any]]:
    where = f"{source}: {prefix}" if prefix else source
    if not isinstance(tree, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {tree!r}")
    for key, value in tree.items():
        if not isinstance(key, str):
            raise ConfigError(f"{where}: key {key!r} is not a string")
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, Mapping):
            yield from _flatten(value, path, source)
        else:
            yield path, value


def load_yaml(path: str | Path) -> Any:
    """Parse a YAML file; a missing file or a syntax error becomes a ConfigError naming it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1} column {mark.column + 1}" if mark else ""
        raise ConfigError(f"{path}:{where} invalid YAML ({getattr(exc, 'problem', None) or exc})") from None


def parameter_reference() -> str:
    """The parameter reference of docs/parameters.md, made from :data:`PARAMS`."""
    lines = [
        "# Parameter reference",
        "",
        "Generated from `autopilot/config.py` (`python -m autopilot.config > docs/parameters.md`); a test",
        "keeps it in step. Each parameter is settable at its YAML path in a parameter file (`uuv-sim --config`;",
        "the autopilot's `--config` takes its sections, or the same under `params:` in its own config) and,",
        "by its name, as a MAVLink parameter. Enumerated parameters take the name or its index. A parameter",
        "marked *disarmed only* is refused over MAVLink while the vehicle is armed (a STATUSTEXT says so and",
        "the PARAM_VALUE carries the unchanged value): it describes the thrusters or the mission numbering,",
        "which must not change under a running vehicle.",
        "",
        "| name | YAML path | default | range | unit | meaning |",
        "|---|---|---|---|---|---|",
    ]
    for s in PARAMS:
        default = s.choices[int(s.default)] if s.choices else f"{s.default:g}"
        rng = " / ".join(s.choices) if s.choices else f"{s.min:g} .. {s.max:g}"
        meaning = s.description + (" (*disarmed only*)" if s.disarmed_only else "")
        lines.append(f"| `{s.name}` | `{s.path}` | {default} | {rng} | {s.unit} | {meaning} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(parameter_reference(), end="")
