name: zeng-rotary
description: The rotary-wing drone of Zeng, Xu & Zhang (2019), cruising at 15 m/s.
source: >-
  Y. Zeng, J. Xu, R. Zhang, "Energy minimization for wireless communication with rotary-wing
  UAV", IEEE TWC 18(4), 2019: eq. 12 with its Table I parameters (power in watts, so the
  endurance follows from P(V_g)). Battery 89.2 Wh assumed, as for paper-drone.
cruise_speed_mps: 15.0
battery_wh: 89.2
endurance_min: null
reserve_fraction: 0.2
power:
  model: rotary
climb_wh_per_m: 0.01
turn_wh_per_90deg: 0.0
