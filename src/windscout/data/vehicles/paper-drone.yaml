name: paper-drone
description: The paper's quadrotor (Asli et al.), the default of `windscout plan`.
source: >-
  Paper §2 and §4.5: 22 m/s ground speed and a 20-minute flight ("a common SOTA flight time of
  20 minutes"); power against heading and wind from the paper's CFD drag table (docs/model.md §2). The
  paper gives no battery energy: 89.2 Wh is assumed (a DJI Phantom 4-class pack). Climb: the
  simulator's default, one calm 62 m cell per 15 m layer (0.003379 Wh/m calm x 62/15).
cruise_speed_mps: 22.0
battery_wh: 89.2
endurance_min: 20.0
reserve_fraction: 0.2
power:
  model: paper
  drag_file: null
climb_wh_per_m: 0.013967
turn_wh_per_90deg: 0.0
