name: rotorpy-paper-quad
description: The rotorpy paper-quad quadrotor, calibrated in flight (windscout calibrate).
source: 'windscout calibrate --backend rotorpy planar-5x5: calibration flights of the rotorpy paper-quad
  (flight/quadrotor.py) at wind levels 0, 0.5, 1, fitted by energy fit''s model (physics/vehicle.py)'
power_model: zeng
terms:
  mass_kg:
    value: 1.5
    unit: kg
    source: the rotorpy vehicle's mass (flight/quadrotor.py)
  battery_wh:
    value: 89.2
    unit: Wh
    source: the scenario's power.battery_wh
  reserve_fraction:
    value: 0.2
    unit: '1'
    source: windscout's default share kept for landing
  cruise_speed_mps:
    value: 22.0
    unit: m/s
    source: the scenario's uav.ground_speed_mps
  max_airspeed_mps:
    value: 31.87
    unit: m/s
    source: 'the fastest cruise airspeed in the logs (a lower bound: the model is not extrapolated beyond
      it)'
  hover_power_w:
    value: 158.40689091421146
    unit: W
    source: 'energy fit on 3 flights: Zeng eq. 12 with hover as P(0) (no stop of 2 s to measure it on),
      least squares over 72 legs'' cruise power at 0.0-31.9 m/s airspeed'
  avionics_w:
    value: 0.0
    unit: W
    source: not pinned by the logs (no ground phase with the motors off in the logs); default 0
  blade_share:
    value: 0.01895845230975929
    unit: '1'
    source: 'energy fit on 3 flights: Zeng eq. 12 with hover as P(0) (no stop of 2 s to measure it on),
      least squares over 72 legs'' cruise power at 0.0-31.9 m/s airspeed'
  tip_speed_mps:
    value: 56.34846913739799
    unit: m/s
    source: 'the rotorpy vehicle''s rotors: hover rotor speed × radius (flight/quadrotor.py)'
  induced_velocity_mps:
    value: 20.414912122335657
    unit: m/s
    source: 'energy fit on 3 flights: Zeng eq. 12 with hover as P(0) (no stop of 2 s to measure it on),
      least squares over 72 legs'' cruise power at 0.0-31.9 m/s airspeed'
  parasite_w_per_mps3:
    value: 0.00812174995433889
    unit: W/(m/s)^3
    source: 'energy fit on 3 flights: Zeng eq. 12 with hover as P(0) (no stop of 2 s to measure it on),
      least squares over 72 legs'' cruise power at 0.0-31.9 m/s airspeed'
  accel_mps2:
    value: 6.4449148896186665
    unit: m/s^2
    source: 'energy fit on 3 flights: the times between each leg''s crossings of 0.3/0.6/1 m/s (t = d/V
      + V/a + a/j less twice the time from rest to that speed) over 72 rest-to-rest legs at 9.99426-21.9843
      m/s'
  jerk_mps3:
    value: 17.927338235978777
    unit: m/s^3
    source: 'energy fit on 3 flights: the times between each leg''s crossings of 0.3/0.6/1 m/s (t = d/V
      + V/a + a/j less twice the time from rest to that speed) over 72 rest-to-rest legs at 9.99426-21.9843
      m/s'
  stop_wh_per_mps:
    value: 0.0034197861817791774
    unit: Wh/(m/s)
    source: 'energy fit on 3 flights: predicted = measured over 72 phases'
  dwell_s:
    value: 0.12511181200894275
    unit: s
    source: 'energy fit on 3 flights: t = dwell + yaw·ψ/90 over 81 stops yawing 0-180°'
  yaw_s_per_90deg:
    value: 0.0
    unit: s/90deg
    source: 'energy fit on 3 flights: t = dwell + yaw·ψ/90 over 81 stops yawing 0-180°'
  climb_speed_mps:
    value: 5.0
    unit: m/s
    source: the logs' commanded climb speed
  vertical_accel_mps2:
    value: 2.8733691126297813
    unit: m/s^2
    source: 'energy fit on 3 flights: t = h/v + v/a over 6 climbs'
  climb_power_w:
    value: 163.74430596727476
    unit: W
    source: 'energy fit on 3 flights: predicted = measured over 6 phases'
  descent_speed_mps:
    value: 3.0
    unit: m/s
    source: the logs' commanded descent speed
  descent_power_w:
    value: 146.11628088148944
    unit: W
    source: 'energy fit on 3 flights: predicted = measured over 6 phases'
  approach_s:
    value: 0.0
    unit: s
    source: not pinned by the logs (the descents to the ground do not vary in height); default 0
  takeoff_wh:
    value: 0.06671579205447135
    unit: Wh
    source: 'energy fit on 3 flights: predicted = measured over 3 phases'
  takeoff_s:
    value: 1.1565533550133995
    unit: s
    source: 'energy fit on 3 flights: mean time of 3 takeoffs'
  landing_wh:
    value: 0.06066443463319674
    unit: Wh
    source: 'energy fit on 3 flights: predicted = measured over 3 phases'
  landing_s:
    value: 1.0285752052570274
    unit: s
    source: 'energy fit on 3 flights: mean time of 3 landings'
