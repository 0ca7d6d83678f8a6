# uuv-autopilot configuration (the defaults; --config FILE replaces any of it).
# Parameters (gains, speeds, failsafe timeouts, ...) go under `params:` with the keys of
# docs/parameters.md; values a GCS sets later are kept in STATE_DIR/params.yaml and win.
mavlink:
  sysid: 1
  compid: 1
  gcs: [udpout:127.0.0.1:14550, tcpin:127.0.0.1:5760]   # pymavlink strings (serial: /dev/ttyUSB0,57600); ",ro" = read-only
  nav: udpin:127.0.0.1:14660                              # ODOMETRY from the INS/DVL bridge or SITL
  signing_key: null                                        # 64 hex chars or a file; null = unsigned
origin: {lat: 59.88, lon: 10.65, alt: 0.0}   # the nav frame's origin (ODOMETRY x, y are metres from it)
navigation:
  source: odometry           # odometry: ODOMETRY (and ATTITUDE) on mavlink.nav from an external estimator;
                             # sensors: the AHRS on mavlink.nav, the DVL and GPS below, the onboard estimator
  time: timesync             # stamps onto our clock: timesync (ask every sender on mavlink.nav; default),
                             # synced (the senders' clocks are ours: NTP/PTP), jitter (ArduPilot's jitter correction)
  timesync_max_rtt_ms: 50    # TIMESYNC round trips slower than this are not used
  ahrs: {sysid: 0, yaw_offset_deg: 0.0}        # ATTITUDE / ATTITUDE_QUATERNION on mavlink.nav (sysid 0: any)
  dvl: null                  # e.g. {host: 192.168.194.95, port: 16171, mount_yaw_deg: 0.0, max_fom_ms: 0.05}
  gps: null                  # e.g. {link: "serial:/dev/ttyUSB0:9600", uere_m: 2.5} (udp:HOST:PORT, tcp:HOST:PORT)
  ugps: null                 # Water Linked Underwater GPS: e.g. {url: "http://192.168.2.94", rate_hz: 4,
                             #   latency_s: 1.5, depth_m: null} (depth_m: tell a Locator-A1 the vehicle's depth)
  usbl: null                 # a USBL's fixes as NMEA GGA: e.g. {link: "udp:0.0.0.0:10120", sigma_m: 2.0, latency_s: 1.0}
  depth: {source: mavlink,   # mavlink: the flight controller's SCALED_PRESSURE<instance> on mavlink.nav (ArduSub: 2);
          instance: 2,       # bar30: the Bar30 on I2C bus i2c_bus at oversampling osr (256-8192); none
          i2c_bus: 1, osr: 4096,
          calibration_s: 2.0}  # the surface pressure: the first seconds of samples (start at the surface)
  estimator: {heading_sigma_deg: 1.0, velocity_sigma_ms: 0.02, lock_timeout_s: 1.0, lost_sigma_ms: 0.1,
              initial_sigma_m: 0.0,   # initial_sigma_m 0: launched at the origin; large: wait for a GPS fix
              current_sigma_ms: 0.5,  # the water current before anything is known of it (m/s, each axis)
              current_walk_ms: 0.005, # ... how fast it may change (m/s per sqrt s)
              water_sigma_ms: 0.03,   # how wrong the hull model's speed through the water may be (m/s)
              position_walk_ms: 0.03, # what the DVL's stated noise leaves out (m/s per sqrt s)
              heading_walk_rads: 2.0e-5}  # how fast the AHRS's heading bias may drift (rad per sqrt s)
can:
  interface: socketcan
  channel: can0
  options: {}                # passed to python-can's Bus (e.g. bitrate)
  dbc: vesc.dbc
  command: {message: VESC_SET_RPM, signal: ERPM, scale: pole_pairs}
  status: {message: VESC_STATUS_1, rpm_signal: ERPM, current_signal: CURRENT, duty_signal: DUTY}
  thrusters:
    port: {node: 1, pole_pairs: 7, direction: 1}
    stbd: {node: 2, pole_pairs: 7, direction: 1}
    vert: {node: 3, pole_pairs: 7, direction: 1}   # the vertical thruster (positive RPM pushes down); omit on a surface vehicle
loop:
  rate_hz: 50
  rt_priority: 0             # SCHED_FIFO priority 1-99 for the process; 0 = the OS default scheduler
manual:
  timeout_s: 1.0             # MANUAL_CONTROL older than this: sticks centred
logs:
  dir: logs
  control_max_mb: 20
  tlog_max_mb: 50
  keep: 10
state_dir: state
# vehicle: config/vehicle/mkii.yaml   # the autopilot's own hull model (the DSC's, the estimator's water
                                    # model): a vehicle file, e.g. one uuv-identify wrote; default the MkII
params: {}
