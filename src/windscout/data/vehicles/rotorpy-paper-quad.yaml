name: rotorpy-paper-quad
description: The rotorpy paper-quad quadrotor, calibrated in flight.
source: 'windscout calibrate --backend rotorpy planar-5x5: 24 legs (8 headings x wind
  levels 0, 0.5, 1) of the rotorpy paper-quad (flight/quadrotor.py; 1.5 kg, power
  = sum k_m w^3 / 0.75) at 22 m/s; Zeng et al. 2019 eq. 12 fitted by least squares
  on P0, P_i, d0 (tip speed, hover induced velocity, disc area from the vehicle),
  R^2 = 0.9992. Climb: m g / efficiency per metre (potential energy only). Battery:
  the scenario''s power.battery_wh.'
cruise_speed_mps: 22.0
battery_wh: 89.2
endurance_min: null
reserve_fraction: 0.2
power:
  model: rotary
  drag_file: null
  rotary:
    blade_profile_w: 73.9779455454425
    induced_w: 174.54626450824597
    tip_speed_mps: 56.34846913739799
    mean_induced_velocity_mps: 4.793489062761101
    fuselage_drag_ratio: 0.7284041303225238
    air_density_kgm3: 1.225
    rotor_solidity: 0.05
    rotor_disc_area_m2: 0.26139104229403337
climb_wh_per_m: 0.00545
turn_wh_per_90deg: 0.0
