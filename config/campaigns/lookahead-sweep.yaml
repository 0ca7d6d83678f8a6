# A robustness campaign with a gain sweep: uuv-sim --campaign config/campaigns/lookahead-sweep.yaml
# Every run i draws the same current, disturbance, hull errors, start heading and nav conditions at
# every grid point, for every scenario and controller (the draws depend on (seed, i) alone).
name: lookahead-sweep
scenarios: [paper-current, paper-disturbance]
controllers: [ds-adrc]
n: 2000                  # runs per scenario x controller x grid point
seed: 1
chunk: 1000              # runs simulated together as numpy lanes (memory ~80 MB per 1000 on the paper mission)
draws:
  current_speed_ms: {uniform: [0.0, 0.5]}
  current_dir_deg: {uniform: [0, 360]}
  disturbance_amp_nm: {uniform: [0.0, 10.0]}   # a sinusoidal yaw moment; null: the scenario's own
  disturbance_period_s: {loguniform: [5, 60]}
  disturbance_phase_deg: {uniform: [0, 360]}
  start_psi_deg: {normal: [0, 30]}             # null: the scenario's start heading
  hull_error: 0.3                              # each hydrodynamic coefficient x U(0.7, 1.3)
  nav: {drawn: dvl}                            # per run between ideal and dvl; or a preset / mapping: fixed
grid:
  LOS_DELTA: [3, 4.5, 6, 9]
params: {}                                     # overrides for every run (MAVLink names or YAML paths)
