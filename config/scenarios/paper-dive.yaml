# Paper case 2 (paper-disturbance) flown below the surface: the first three waypoints at 3 m, the
# rest at 6 m, held by the depth loop against the heave (uuv-sim, one vehicle; SITL flies the same
# waypoints from config/missions/paper-dive.waypoints). The paper's disturbances are horizontal.
name: paper-dive
description: "Paper case 2 at 3 m, then 6 m from the fourth waypoint"
start: {x_m: 0.0, y_m: 0.0, psi_deg: 0.0, u_ms: 0.0, v_ms: 0.0, r_dps: 0.0}
path: [[5, 0], [50, 50], [50, 100], [5, 150], [5, 200], [50, 200], [50, 250]]
depths: [3, 3, 3, 6, 6, 6, 6]
speed_ms: 1.0
environment:
  current: {speed_ms: 0.5, direction_deg: 45.0}
  yaw_disturbance: {amplitude_nm: 0.2, period_s: 62.83185307179586}
max_time_s: 900
params: {guidance: {corner_arcs: 0}}
controller_params:
  dsc: {dsc: {k11: 0.5, tau: 0.4, k12: 1.0, k21: 2.0}}
