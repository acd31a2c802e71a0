name: dji-m100
description: DJI Matrice 100 (3.71 kg, four 13-inch rotors, TB47D battery) fitted on the even-numbered
  real flights of Rodrigues et al. 2021; payload 0-750 g as a parameter. The odd-numbered flights are
  kept apart for checking.
source: 'windscout energy fit on 100 flights of flights-even.parquet (m100: DJI Matrice 100 with the data
  set''s sensor payload). Data: T. A. Rodrigues, J. Patrikar, A. Choudhry et al., In-flight positional
  and energy use data set of a DJI Matrice 100 quadcopter for small package delivery, Scientific Data
  8, 155 (2021); data doi:10.1184/R1/12683453'
power_model: zeng
camera: zenmuse-x3
logs:
- flights-even.parquet#2
- flights-even.parquet#4
- flights-even.parquet#6
- flights-even.parquet#8
- flights-even.parquet#10
- flights-even.parquet#12
- flights-even.parquet#14
- flights-even.parquet#16
- flights-even.parquet#18
- flights-even.parquet#20
- flights-even.parquet#60
- flights-even.parquet#68
- flights-even.parquet#76
- flights-even.parquet#78
- flights-even.parquet#80
- flights-even.parquet#82
- flights-even.parquet#84
- flights-even.parquet#86
- flights-even.parquet#88
- flights-even.parquet#92
- flights-even.parquet#94
- flights-even.parquet#96
- flights-even.parquet#98
- flights-even.parquet#100
- flights-even.parquet#102
- flights-even.parquet#106
- flights-even.parquet#108
- flights-even.parquet#110
- flights-even.parquet#112
- flights-even.parquet#114
- flights-even.parquet#116
- flights-even.parquet#118
- flights-even.parquet#120
- flights-even.parquet#122
- flights-even.parquet#124
- flights-even.parquet#126
- flights-even.parquet#128
- flights-even.parquet#130
- flights-even.parquet#134
- flights-even.parquet#136
- flights-even.parquet#138
- flights-even.parquet#140
- flights-even.parquet#142
- flights-even.parquet#144
- flights-even.parquet#146
- flights-even.parquet#148
- flights-even.parquet#150
- flights-even.parquet#152
- flights-even.parquet#154
- flights-even.parquet#156
- flights-even.parquet#158
- flights-even.parquet#160
- flights-even.parquet#162
- flights-even.parquet#164
- flights-even.parquet#166
- flights-even.parquet#168
- flights-even.parquet#170
- flights-even.parquet#172
- flights-even.parquet#174
- flights-even.parquet#176
- flights-even.parquet#178
- flights-even.parquet#180
- flights-even.parquet#182
- flights-even.parquet#184
- flights-even.parquet#186
- flights-even.parquet#188
- flights-even.parquet#190
- flights-even.parquet#192
- flights-even.parquet#194
- flights-even.parquet#196
- flights-even.parquet#198
- flights-even.parquet#200
- flights-even.parquet#202
- flights-even.parquet#204
- flights-even.parquet#206
- flights-even.parquet#208
- flights-even.parquet#210
- flights-even.parquet#226
- flights-even.parquet#228
- flights-even.parquet#230
- flights-even.parquet#232
- flights-even.parquet#234
- flights-even.parquet#236
- flights-even.parquet#238
- flights-even.parquet#240
- flights-even.parquet#242
- flights-even.parquet#246
- flights-even.parquet#248
- flights-even.parquet#252
- flights-even.parquet#254
- flights-even.parquet#256
- flights-even.parquet#258
- flights-even.parquet#260
- flights-even.parquet#262
- flights-even.parquet#264
- flights-even.parquet#268
- flights-even.parquet#270
- flights-even.parquet#272
- flights-even.parquet#276
- flights-even.parquet#278
terms:
  mass_kg:
    value: 3.71
    unit: kg
    source: the m100 data set's documented take-off mass
  battery_wh:
    value: 99.9
    unit: Wh
    source: the m100 data set's documented battery
  reserve_fraction:
    value: 0.2
    unit: '1'
    source: windscout's default share kept for landing
  cruise_speed_mps:
    value: 12.0
    unit: m/s
    source: given to energy fit (12)
  max_airspeed_mps:
    value: 17.26
    unit: m/s
    source: 'the fastest cruise airspeed in the logs (a lower bound: the model is not extrapolated beyond
      it)'
  hover_power_w:
    value: 452.17491474279836
    unit: W
    source: 'energy fit on 100 flights: mean power over 1 stops (7 s) at 3.71 kg'
  avionics_w:
    value: 1.5021128554955645
    unit: W
    source: 'energy fit on 100 flights: mean power over 4061 s on the ground with the motors off'
  blade_share:
    value: 0.5609286696987303
    unit: '1'
    source: 'energy fit on 100 flights: Zeng eq. 12 anchored on hover, least squares over 307 legs'' cruise
      power at 0.9-17.3 m/s airspeed'
  tip_speed_mps:
    value: 82.0
    unit: m/s
    source: 'given to energy fit (82): the M100''s 13-inch (0.330 m) rotors at about 4700 rpm in hover
      (9.1 N each at a 13x4.5 propeller''s thrust coefficient C_T ~ 0.1: n = sqrt(T / (C_T rho D^4)));
      the curve P(V) the flights pin moves under 1 W at 30-120 m/s'
  induced_velocity_mps:
    value: 9.425210106451614
    unit: m/s
    source: 'energy fit on 100 flights: Zeng eq. 12 anchored on hover, least squares over 307 legs'' cruise
      power at 0.9-17.3 m/s airspeed'
  parasite_w_per_mps3:
    value: 0.04130666902011484
    unit: W/(m/s)^3
    source: 'energy fit on 100 flights: Zeng eq. 12 anchored on hover, least squares over 307 legs'' cruise
      power at 0.9-17.3 m/s airspeed'
  accel_mps2:
    value: 2.2708303154397083
    unit: m/s^2
    source: 'energy fit on 100 flights: the times between each leg''s crossings of 0.2/0.3/0.4/0.5/0.6/0.8/1
      m/s (t = d/V + V/a + a/j less twice the time from rest to that speed) over 310 rest-to-rest legs
      at 4-12 m/s'
  jerk_mps3:
    value: 1.6060404304500995
    unit: m/s^3
    source: 'energy fit on 100 flights: the times between each leg''s crossings of 0.2/0.3/0.4/0.5/0.6/0.8/1
      m/s (t = d/V + V/a + a/j less twice the time from rest to that speed) over 310 rest-to-rest legs
      at 4-12 m/s'
  stop_wh_per_mps:
    value: 0.015007126075598122
    unit: Wh/(m/s)
    source: 'energy fit on 100 flights: predicted = measured over 310 phases'
  dwell_s:
    value: 0.032850839744491135
    unit: s
    source: 'energy fit on 100 flights: t = dwell + yaw·ψ/90 over 414 stops yawing 0-179°'
  yaw_s_per_90deg:
    value: 0.043318295155824665
    unit: s/90deg
    source: 'energy fit on 100 flights: t = dwell + yaw·ψ/90 over 414 stops yawing 0-179°'
  climb_speed_mps:
    value: 3.0675234588857547
    unit: m/s
    source: 'energy fit on 100 flights: t = h/v + v/a over 100 climbs of 4-103 m'
  vertical_accel_mps2:
    value: 1.6888271814631661
    unit: m/s^2
    source: 'energy fit on 100 flights: t = h/v + v/a over 100 climbs of 4-103 m'
  climb_power_w:
    value: 545.2395742017187
    unit: W
    source: 'energy fit on 100 flights: predicted = measured over 100 phases'
  descent_speed_mps:
    value: 2.5756100668673123
    unit: m/s
    source: 'energy fit on 100 flights: t = h/v + v/a (+ approach to the ground) over 104 descents'
  descent_power_w:
    value: 455.7942310010327
    unit: W
    source: 'energy fit on 100 flights: predicted = measured over 104 phases'
  approach_s:
    value: 10.563952110212536
    unit: s
    source: 'energy fit on 100 flights: t = h/v + v/a + approach over 100 descents to the ground from
      3-106 m'
  takeoff_wh:
    value: 0.5765688323191712
    unit: Wh
    source: 'energy fit on 100 flights: predicted = measured over 100 phases'
  takeoff_s:
    value: 5.293904699078667
    unit: s
    source: 'energy fit on 100 flights: mean time of 100 takeoffs'
  landing_wh:
    value: 0.20890482028922724
    unit: Wh
    source: 'energy fit on 100 flights: predicted = measured over 100 phases'
  landing_s:
    value: 2.0501005941677044
    unit: s
    source: 'energy fit on 100 flights: mean time of 100 landings'
