# 100 000 runs of the paper's mission (case 2, the yaw disturbance) with DS-ADRC, everything drawn:
#   uuv-sim --campaign config/campaigns/paper-100k.yaml --workers 2
# bench/bench_campaign_memory.py runs it and reports the peak resident memory of all its processes.
name: paper-100k
scenarios: [paper-disturbance]
controllers: [ds-adrc]
n: 100000
seed: 1
chunk: 2500              # ~190 MB of 10 Hz series per chunk over the whole mission (~310 s)
draws:
  current_speed_ms: {uniform: [0.0, 0.5]}
  current_dir_deg: {uniform: [0, 360]}
  start_psi_deg: {normal: [0, 15]}
  hull_error: 0.3
  nav: {drawn: dvl}
