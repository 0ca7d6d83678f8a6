"""Telemetry: what the vehicle streams, at what rate, built from one snapshot. Sans-I/O.

A :class:`Snapshot` is the vehicle's state at one instant (the runtime fills it each tick);
:class:`Telemetry` decides which messages are due (per-message intervals, changed by
SET_MESSAGE_INTERVAL) and builds them. HEARTBEAT goes at 1 Hz whatever else is set. Rates are
on the caller's clock (wall time in SITL: a GCS's timeouts are wall time).

Controller internals go out as NAMED_VALUE_FLOAT (names <= 10 chars): ``psi_d`` (deg),
``xtrack`` (m), ``eso_hdg`` (the heading ESO's total-disturbance estimate z3, rad/s^2),
``eso_spd`` (surge ESO z2, m/s^2), ``tau_u`` (N), ``tau_r`` (N m), ``loop_dt`` (ms); with the onboard
estimator ``cur_n``, ``cur_e`` (the water current it estimates, m/s north, east), ``cur_sd`` (its
sigma, m/s), ``pos_sd`` (the position's sigma, m) and ``hdg_bias`` (the AHRS's heading bias it
estimates, deg) with ``hdg_sd`` (its sigma, deg). The last acoustic position fix goes out as
GPS2_RAW (h_acc its sigma; fix type 2D while it was taken and is recent, NO_FIX when refused).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as APM

from autopilot.core.geometry.angles import body_to_ne
from autopilot.core.geometry.geo import Home
from autopilot.core.navigation.estimator import FIX_FRESH_S, EstimatorStatus
from autopilot.core.navigation.nav_predict import predict_nav
from autopilot.core.vehicle.arming import Check
from autopilot.core.vehicle.battery import BatteryLevel, BatteryState
from autopilot.core.vehicle.modes import MODES, Mode
from autopilot.protocol.common import MAV, MSG_ID_PROTOCOL_VERSION, ProtocolVersionMessage
from autopilot.types import NavState

VERSION = (0, 1, 0)

BASE_CUSTOM = MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
# The identity the ground stations key their behaviour on (docs/mavlink.md): ArduPilot's
# autopilot type with a boat's MAV_TYPE, so QGroundControl (ArduRover plugin), MAVSDK and
# MAVProxy read and set the modes from ArduPilot Rover's table, whose numbers core.vehicle.modes.Mode uses.
MAV_TYPE = MAV.MAV_TYPE_SURFACE_BOAT
MAV_AUTOPILOT = MAV.MAV_AUTOPILOT_ARDUPILOTMEGA
# HEARTBEAT's base_mode flags of each mode, from what the mode's class says of itself (core.vehicle.modes)
MODE_FLAGS = {
    m: (MAV.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED if cls.manual_input else 0)
    | (MAV.MAV_MODE_FLAG_AUTO_ENABLED if cls.auto else 0)
    | (MAV.MAV_MODE_FLAG_GUIDED_ENABLED if cls.guided else 0)
    for m, cls in MODES.items()
}
CAPABILITIES = (
    MAV.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | MAV.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | MAV.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | MAV.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | MAV.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | MAV.MAV_PROTOCOL_CAPABILITY_FTP
)
# not claimed: MISSION_RALLY (answered UNSUPPORTED), FTP (answered with NAKs), SET_POSITION_TARGET_*


NAV_CARRY_MAX_S = 2.0  # the longest a nav sample is carried to the tick for the ground station (s)


@dataclass
class Snapshot:
    time_s: float = 0.0  # time since boot (s), the vehicle's clock
    nav: NavState | None = None
    home: Home | None = None  # HOME_POSITION (the RTL target; DO_SET_HOME moves it)
    origin: Home | None = None  # the nav frame's origin: x, y of ODOMETRY are metres from here
    armed: bool = False
    mode: Mode = Mode.HOLD
    failsafe_active: bool = False  # a failsafe is in force (HEARTBEAT: MAV_STATE_CRITICAL, as ArduPilot)
    psi_d_rad: float = math.nan
    xtrack_m: float = math.nan
    wp_dist_m: float = math.nan
    target_bearing_rad: float = math.nan
    mission_seq: int = 0  # on the wire (item-0 convention applied)
    mission_total: int = 0
    mission_state: int = MAV.MISSION_STATE_NO_MISSION
    rpm_port: float = 0.0
    rpm_stbd: float = 0.0
    max_rpm: float = 2000.0
    tau_u_n: float = 0.0
    tau_r_nm: float = 0.0
    eso_heading: float = 0.0
    eso_surge: float = 0.0
    loop_period_ms: float = math.nan
    nav_ok: bool = False
    depth_present: bool = False  # a depth sensor is configured (SYS_STATUS ABSOLUTE_PRESSURE, as ArduSub's)
    depth_ok: bool = False  # ... and its depth is fresh
    thrusters_ok: bool = False
    battery: BatteryState = field(default_factory=BatteryState)
    fence_present: bool = False  # a fence with a zone is stored
    fence_enabled: bool = False  # ... and FENCE_ENABLE
    fence_breached: bool = False
    load_permille: int = 0
    estimator: EstimatorStatus | None = None  # the onboard estimator's (None: navigation from ODOMETRY)
    depth_m: float = math.nan  # below the surface (m, down; NaN: no depth known)
    pressure_pa: float = math.nan  # the depth sensor's absolute pressure and temperature (NaN: none)
    water_temp_c: float = math.nan
    altitude_m: float = math.nan  # over the seabed, the DVL's (NaN: none)
    depth_error_m: float = math.nan  # depth less the depth loop's reference (m; > 0: deeper than asked)
    battery_monitored: bool = False  # a battery monitor is configured (SYS_STATUS BATTERY present even when silent)
    devices: tuple = ()  # every configured device's health (core.vehicle.arming.DeviceStatus)
    log_ok: bool = True  # the log directory writable (SYS_STATUS LOGGING)
    prearm_enabled: bool = True  # ARMING_CHECK is not 0
    prearm_ok: bool = False  # every pre-arm check passes now (SYS_STATUS PREARM_CHECK)

    def take_nav(self, nav: NavState | None) -> None:
        """The nav sample the tick steered by, carried from its measurement to the tick (``take``
        first): the ground station sees the vehicle where it is, not where a DVL's last ping was
        (up to the estimator's lock timeout before lock is lost)."""
        self.nav = None if nav is None else predict_nav(nav, self.time_s, NAV_CARRY_MAX_S)

    def take(self, rec) -> None:
        """The control tick's record (core.vehicle.record.TickRecord): what was commanded and, while the
        pilot follows a route, the guidance's figures (NaN without one; the ESOs keep their last)."""
        self.time_s = rec.t
        self.rpm_port, self.rpm_stbd, self.tau_u_n, self.tau_r_nm = rec.rpm_port, rec.rpm_stbd, rec.tau_u, rec.tau_r
        self.psi_d_rad, self.xtrack_m, self.wp_dist_m, self.target_bearing_rad = (
            rec.psi_d,
            rec.xtrack,
            rec.wp_dist,
            rec.target_bearing,
        )
        self.depth_m, self.altitude_m = rec.depth, rec.altitude
        ref = rec.depth_v1 if math.isfinite(rec.depth_v1) else rec.depth_d
        self.depth_error_m = rec.depth - ref  # (NaN without a depth held)
        if rec.wp_index >= 0:
            self.eso_heading, self.eso_surge = rec.eso_hdg_z3, rec.eso_spd_z2


def system_status(s: Snapshot) -> int:
    """HEARTBEAT's MAV_STATE: CRITICAL while a failsafe is in force, ACTIVE armed, STANDBY disarmed."""
    if s.failsafe_active:
        return MAV.MAV_STATE_CRITICAL
    return MAV.MAV_STATE_ACTIVE if s.armed else MAV.MAV_STATE_STANDBY


DEFAULT_INTERVALS_S = {
    MAV.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    MAV.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    MAV.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.2,
    MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 0.2,
    MAV.MAVLINK_MSG_ID_ATTITUDE: 0.1,
    MAV.MAVLINK_MSG_ID_VFR_HUD: 0.5,
    MAV.MAVLINK_MSG_ID_HOME_POSITION: 5.0,
    MAV.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: 0.2,
    MAV.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    MAV.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 0.5,
    MAV.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 0.5,
    APM.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 0.5,
    MAV.MAVLINK_MSG_ID_GPS2_RAW: 1.0,
    MAV.MAVLINK_MSG_ID_SCALED_PRESSURE2: 1.0,
    MAV.MAVLINK_MSG_ID_DISTANCE_SENSOR: 0.5,
}


def _i(v: float, lo: int, hi: int) -> int:
    return 0 if not math.isfinite(v) else max(lo, min(hi, int(round(v))))


def rpm_to_pwm(rpm: float, max_rpm: float) -> int:
    """SERVO_OUTPUT_RAW convention: 1500 us stop, 1100..1900 us full astern..ahead."""
    return _i(1500.0 + 400.0 * rpm / max_rpm, 1100, 1900)


@dataclass
class Telemetry:
    sysid: int = 1
    compid: int = 1
    intervals: dict = field(default_factory=lambda: dict(DEFAULT_INTERVALS_S))
    _next: dict = field(default_factory=dict)

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL semantics: -1 stop, 0 default, > 0 the interval in us."""
        if msg_id not in BUILDERS:
            return False
        if msg_id == MAV.MAVLINK_MSG_ID_HEARTBEAT and interval_us < 0:
            return False  # the heartbeat is not optional
        if interval_us < 0:
            self.intervals.pop(msg_id, None)
        elif interval_us == 0:
            self.intervals[msg_id] = DEFAULT_INTERVALS_S.get(msg_id, 1.0)
        else:
            self.intervals[msg_id] = max(interval_us * 1e-6, 0.01)
        self._next.pop(msg_id, None)
        return True

    def due(self, now: float, snap: Snapshot) -> list:
        out = []
        for msg_id, interval in self.intervals.items():
            t = self._next.get(msg_id)
            if t is None or now >= t:
                self._next[msg_id] = (now if t is None or now - t > interval else t) + interval
                out += self.build(msg_id, snap)
        return out

    def build(self, msg_id: int, snap: Snapshot) -> list:
        b = BUILDERS.get(msg_id)
        return [] if b is None else b(self, snap)

    # -- builders --------------------------------------------------------------------
    def heartbeat(self, s: Snapshot) -> list:
        base = BASE_CUSTOM | MODE_FLAGS[s.mode] | (MAV.MAV_MODE_FLAG_SAFETY_ARMED if s.armed else 0)
        return [MAV.MAVLink_heartbeat_message(MAV_TYPE, MAV_AUTOPILOT, base, int(s.mode), system_status(s), 3)]

    def protocol_version(self, s: Snapshot) -> list:
        """MAVLink 2 spoken, 1 understood (QGroundControl falls back to MAVLink 1, signing off, when
        this goes unanswered). The spec's hashes of the definitions are not known here: zeros."""
        return [ProtocolVersionMessage(200, 100, 200)]

    def autopilot_version(self, s: Snapshot) -> list:
        sw = (VERSION[0] << 24) | (VERSION[1] << 16) | (VERSION[2] << 8) | 255  # FIRMWARE_VERSION_TYPE_OFFICIAL
        return [
            MAV.MAVLink_autopilot_version_message(
                CAPABILITIES, sw, 0, 0, 0, b"\0" * 8, b"\0" * 8, b"\0" * 8, 0, 0, self.sysid, b"\0" * 18
            )
        ]

    def sys_status(self, s: Snapshot) -> list:
        """What is there, switched on and healthy, as ArduPilot's GCS_MAVLINK::get_sensor_status_flags
        sets them: the nav solution as GPS (ODOMETRY) or each sensor (the onboard estimator), the
        depth sensor as ABSOLUTE_PRESSURE (ArduSub's), acoustic positioning as GPS (an Underwater GPS
        is ArduSub's GPS), the ESCs as MOTOR_OUTPUTS, the battery monitor even while it reads nothing,
        the log, the fence, and the pre-arm verdict in PREARM_CHECK (QGroundControl's "ready")."""
        gps, motors = MAV.MAV_SYS_STATUS_SENSOR_GPS, MAV.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        b, batt = s.battery, MAV.MAV_SYS_STATUS_SENSOR_BATTERY
        fence, logging = MAV.MAV_SYS_STATUS_GEOFENCE, MAV.MAV_SYS_STATUS_LOGGING
        prearm = MAV.MAV_SYS_STATUS_PREARM_CHECK
        monitored = s.battery_monitored or b.voltage_v is not None
        present = gps | motors | logging | prearm | (batt if monitored else 0) | (fence if s.fence_present else 0)
        enabled = present & ~(0 if s.fence_enabled else fence) & ~(0 if s.prearm_enabled else prearm)
        # the GEOFENCE health bit is set whenever no fence is breached, as ArduPilot sets it
        # (MAVProxy starts "fence healthy" and says "fence breach" when it is not)
        health = (
            (gps if s.nav_ok else 0)
            | (motors if s.thrusters_ok else 0)
            | (0 if s.fence_breached else fence)
            | (batt if b.voltage_v is not None and b.level <= BatteryLevel.OK else 0)
            | (logging if s.log_ok else 0)
            | (prearm if s.armed or s.prearm_ok else 0)
        )
        if s.depth_present:  # the depth sensor, as ArduSub reports its external one
            pressure = MAV.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
            present, enabled = present | pressure, enabled | pressure
            health |= pressure if s.depth_ok else 0
        e = s.estimator
        if e is not None:  # the sensors themselves: the AHRS, the DVL (as ArduSub's, a vision position source), a GPS
            ahrs, dvl = MAV.MAV_SYS_STATUS_AHRS, MAV.MAV_SYS_STATUS_SENSOR_VISION_POSITION
            sensors = ahrs | dvl | (gps if e.gps is not None else 0)
            present = (present & ~gps) | sensors
            enabled = (enabled & ~gps) | sensors
            health = (
                (health & ~gps) | (ahrs if e.attitude_ok else 0) | (dvl if e.velocity_ok else 0) | (gps if e.gps else 0)
            )
        acoustic = [d for d in s.devices if d.check is Check.ACOUSTIC]
        if acoustic:  # an Underwater GPS or a USBL: a GPS to a ground station, healthy when every one is
            ok = all(d.healthy for d in acoustic) and (e is None or e.gps is None or e.gps)
            present, enabled = present | gps, enabled | gps
            health = (health & ~gps) | (gps if ok else 0)
        mv, ca, pct = _battery_fields(b)
        return [
            MAV.MAVLink_sys_status_message(present, enabled, health, s.load_permille, mv, ca, pct, 0, 0, 0, 0, 0, 0)
        ]

    def ekf_status_report(self, s: Snapshot) -> list:
        """EKF_STATUS_REPORT as ArduPilot sends it (flags; test ratios, 1 = at the limit), for the
        onboard estimator; nothing while navigation comes as ODOMETRY from an external one."""
        e = s.estimator
        if e is None:
            return []
        flags = (
            (APM.EKF_ATTITUDE if e.attitude_ok else 0)
            | (APM.EKF_VELOCITY_HORIZ if e.velocity_ok else 0)
            | (
                APM.EKF_POS_HORIZ_REL | APM.EKF_POS_HORIZ_ABS | APM.EKF_PRED_POS_HORIZ_REL | APM.EKF_PRED_POS_HORIZ_ABS
                if e.position_ok
                else 0
            )
            | (APM.EKF_POS_VERT_ABS if e.depth_ok else 0)
        )
        return [
            APM.MAVLink_ekf_status_report_message(
                flags, e.velocity_ratio, e.position_ratio, e.depth_ratio, e.attitude_ratio, 0.0
            )
        ]

    def gps2_raw(self, s: Snapshot) -> list:
        """The last acoustic position fix (Underwater GPS, USBL) as it came, before the estimator
        blended it: where the acoustics put the vehicle, h_acc its sigma (mm), eph unknown."""
        e = s.estimator
        origin = s.origin or s.home
        if e is None or e.acoustic is None or origin is None:
            return []
        a = e.acoustic
        lat, lon = origin.to_latlon(a.north_m, a.east_m)
        fresh = s.time_s - a.t_s <= FIX_FRESH_S
        fix = MAV.GPS_FIX_TYPE_2D_FIX if a.taken and fresh else MAV.GPS_FIX_TYPE_NO_FIX
        return [
            MAV.MAVLink_gps2_raw_message(
                _i(a.t_s * 1e6, 0, 2**63 - 1),
                fix,
                _i(lat * 1e7, -900000000, 900000000),
                _i(lon * 1e7, -1800000000, 1800000000),
                _i(origin.alt_m * 1000.0, -(2**31), 2**31 - 1),
                65535,
                65535,
                65535,
                65535,
                255,
                0,
                0,
                h_acc=_i(a.sigma_m * 1000.0, 0, 2**32 - 1),
            )
        ]

    def battery_status(self, s: Snapshot) -> list:
        """BATTERY_STATUS of the one pack, as the ESCs see it (QGC's and MAVSDK's battery)."""
        b = s.battery
        if b.voltage_v is None and b.level is BatteryLevel.UNKNOWN:
            return []
        mv, ca, pct = _battery_fields(b)
        return [
            MAV.MAVLink_battery_status_message(
                0,
                MAV.MAV_BATTERY_FUNCTION_ALL,
                MAV.MAV_BATTERY_TYPE_LION,
                0x7FFF,
                [mv] + [0xFFFF] * 9,
                ca,
                _i(b.consumed_mah, 0, 2**31 - 1),
                -1,
                pct,
                0,
                int(b.level),
            )
        ]

    def _pos(self, s: Snapshot):
        origin = s.origin or s.home
        if s.nav is None or origin is None:
            return None
        return origin.to_latlon(float(s.nav.x_m), float(s.nav.y_m))

    def global_position_int(self, s: Snapshot) -> list:
        pos = self._pos(s)
        if pos is None:
            return []
        n = s.nav
        vn, ve = body_to_ne(n.u_ms, n.v_ms, n.psi_rad)
        hdg = _i(math.degrees(n.psi_rad) % 360.0 * 100.0, 0, 35999)
        # underwater as ArduSub reports it: relative_alt = -depth (home at the surface), alt below the origin's
        depth_mm = s.depth_m * 1000.0 if math.isfinite(s.depth_m) else 0.0
        alt = _i((s.origin or s.home).alt_m * 1000.0 - depth_mm, -(2**31), 2**31 - 1)
        return [
            MAV.MAVLink_global_position_int_message(
                _i(s.time_s * 1e3, 0, 2**32 - 1),
                _i(pos[0] * 1e7, -900000000, 900000000),
                _i(pos[1] * 1e7, -1800000000, 1800000000),
                alt,
                _i(-depth_mm, -(2**31), 2**31 - 1),
                _i(vn * 100, -32768, 32767),
                _i(ve * 100, -32768, 32767),
                0,
                hdg,
            )
        ]

    def local_position_ned(self, s: Snapshot) -> list:
        if s.nav is None:
            return []
        n = s.nav
        vn, ve = body_to_ne(n.u_ms, n.v_ms, n.psi_rad)
        return [
            MAV.MAVLink_local_position_ned_message(
                _i(s.time_s * 1e3, 0, 2**32 - 1),
                n.x_m,
                n.y_m,
                s.depth_m if math.isfinite(s.depth_m) else 0.0,
                vn,
                ve,
                0.0,
            )
        ]

    def attitude(self, s: Snapshot) -> list:
        if s.nav is None:
            return []
        n = s.nav
        return [
            MAV.MAVLink_attitude_message(
                _i(s.time_s * 1e3, 0, 2**32 - 1), 0.0, 0.0, math.remainder(n.psi_rad, 2 * math.pi), 0.0, 0.0, n.r_rads
            )
        ]

    def vfr_hud(self, s: Snapshot) -> list:
        if s.nav is None:
            return []
        n = s.nav
        throttle = _i(50.0 * (abs(s.rpm_port) + abs(s.rpm_stbd)) / s.max_rpm, 0, 100)
        speed = math.hypot(n.u_ms, n.v_ms)
        alt = -s.depth_m if math.isfinite(s.depth_m) else 0.0  # ArduSub's: minus the depth
        return [
            MAV.MAVLink_vfr_hud_message(speed, speed, _i(math.degrees(n.psi_rad) % 360.0, 0, 359), throttle, alt, 0.0)
        ]

    def distance_sensor(self, s: Snapshot) -> list:
        """The DVL's altitude as a downward rangefinder, as ArduSub gets a DVL's (an A50: 0.05-50 m)."""
        if not math.isfinite(s.altitude_m):
            return []
        return [
            MAV.MAVLink_distance_sensor_message(
                _i(s.time_s * 1e3, 0, 2**32 - 1),
                5,
                5000,
                _i(s.altitude_m * 100.0, 0, 65535),
                MAV.MAV_DISTANCE_SENSOR_ULTRASOUND,
                0,
                MAV.MAV_SENSOR_ROTATION_PITCH_270,
                255,
            )
        ]

    def scaled_pressure2(self, s: Snapshot) -> list:
        """The depth sensor's pressure (hPa) and temperature (cdegC), where ArduSub sends its Bar30's."""
        if not math.isfinite(s.pressure_pa):
            return []
        temp = _i(s.water_temp_c * 100.0, -32768, 32767)
        return [
            MAV.MAVLink_scaled_pressure2_message(_i(s.time_s * 1e3, 0, 2**32 - 1), s.pressure_pa / 100.0, 0.0, temp, 0)
        ]

    def home_position(self, s: Snapshot) -> list:
        if s.home is None:
            return []
        h = s.home
        return [
            MAV.MAVLink_home_position_message(
                _i(h.lat_deg * 1e7, -900000000, 900000000),
                _i(h.lon_deg * 1e7, -1800000000, 1800000000),
                _i(h.alt_m * 1e3, -(2**31), 2**31 - 1),
                0.0,
                0.0,
                0.0,
                [1.0, 0.0, 0.0, 0.0],
                0.0,
                0.0,
                0.0,
                _i(s.time_s * 1e6, 0, 2**63 - 1),
            )
        ]

    def nav_controller_output(self, s: Snapshot) -> list:
        deg = lambda a: _i(math.degrees(a), -18000, 18000) if math.isfinite(a) else 0  # noqa: E731
        return [
            MAV.MAVLink_nav_controller_output_message(
                0.0,
                0.0,
                deg(s.psi_d_rad),
                deg(s.target_bearing_rad),
                _i(s.wp_dist_m, 0, 65535),
                s.depth_error_m if math.isfinite(s.depth_error_m) else 0.0,  # ArduSub's alt_error: target - alt
                0.0,
                s.xtrack_m if math.isfinite(s.xtrack_m) else 0.0,
            )
        ]

    def mission_current(self, s: Snapshot) -> list:
        return [MAV.MAVLink_mission_current_message(s.mission_seq, s.mission_total, s.mission_state, 0)]

    def servo_output_raw(self, s: Snapshot) -> list:
        p, q = rpm_to_pwm(s.rpm_port, s.max_rpm), rpm_to_pwm(s.rpm_stbd, s.max_rpm)
        return [MAV.MAVLink_servo_output_raw_message(_i(s.time_s * 1e6, 0, 2**32 - 1), 0, p, q, 0, 0, 0, 0, 0, 0)]

    def named_values(self, s: Snapshot) -> list:
        t = _i(s.time_s * 1e3, 0, 2**32 - 1)
        vals = (
            ("psi_d", math.degrees(s.psi_d_rad) if math.isfinite(s.psi_d_rad) else math.nan),
            ("xtrack", s.xtrack_m),
            ("eso_hdg", s.eso_heading),
            ("eso_spd", s.eso_surge),
            ("tau_u", s.tau_u_n),
            ("tau_r", s.tau_r_nm),
            ("loop_dt", s.loop_period_ms),
        )
        e = s.estimator
        if e is not None:
            vals += (
                ("cur_n", e.current_n_ms),
                ("cur_e", e.current_e_ms),
                ("cur_sd", e.current_sigma_ms),
                ("pos_sd", e.position_sigma_m),
                ("hdg_bias", math.degrees(e.heading_bias_rad)),
                ("hdg_sd", math.degrees(e.heading_bias_sigma_rad)),
            )
        return [
            MAV.MAVLink_named_value_float_message(t, name.encode(), float(v)) for name, v in vals if math.isfinite(v)
        ]


BUILDERS = {
    MAV.MAVLINK_MSG_ID_HEARTBEAT: Telemetry.heartbeat,
    MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION: Telemetry.autopilot_version,
    MSG_ID_PROTOCOL_VERSION: Telemetry.protocol_version,
    MAV.MAVLINK_MSG_ID_SYS_STATUS: Telemetry.sys_status,
    MAV.MAVLINK_MSG_ID_BATTERY_STATUS: Telemetry.battery_status,
    APM.MAVLINK_MSG_ID_EKF_STATUS_REPORT: Telemetry.ekf_status_report,
    MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: Telemetry.global_position_int,
    MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED: Telemetry.local_position_ned,
    MAV.MAVLINK_MSG_ID_ATTITUDE: Telemetry.attitude,
    MAV.MAVLINK_MSG_ID_VFR_HUD: Telemetry.vfr_hud,
    MAV.MAVLINK_MSG_ID_HOME_POSITION: Telemetry.home_position,
    MAV.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: Telemetry.nav_controller_output,
    MAV.MAVLINK_MSG_ID_MISSION_CURRENT: Telemetry.mission_current,
    MAV.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: Telemetry.servo_output_raw,
    MAV.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: Telemetry.named_values,
    MAV.MAVLINK_MSG_ID_GPS2_RAW: Telemetry.gps2_raw,
    MAV.MAVLINK_MSG_ID_SCALED_PRESSURE2: Telemetry.scaled_pressure2,
    MAV.MAVLINK_MSG_ID_DISTANCE_SENSOR: Telemetry.distance_sensor,
}


def _battery_fields(b: BatteryState) -> tuple[int, int, int]:
    """(mV, cA, %) as SYS_STATUS and BATTERY_STATUS carry them, with the spec's 'unknown' values."""
    mv = 0xFFFF if b.voltage_v is None else _i(b.voltage_v * 1000.0, 0, 0xFFFE)
    ca = -1 if b.current_a is None else _i(b.current_a * 100.0, -32768, 32767)
    pct = -1 if b.remaining_pct is None else _i(b.remaining_pct, 0, 100)
    return mv, ca, pct
