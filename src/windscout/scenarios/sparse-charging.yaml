# Scenario 2 of the paper (§4.2): exploration for sparse goals with a charging spot.
# A 10x8 planar grid; the drone starts on the east edge, goal 1 lies half-way west, goal 2 in
# the far west, so positive wind levels (blowing toward +x) are headwinds on the way out.
# The layout makes the paper's result visible. Energy of the cheapest tour of both balls,
# battery percent (Dijkstra over the cost tables):
#   w/Wmax                         -1    -0.5   0     0.5   1
#   without the charger            2.4   5.8   28.2  71.1  110.9  <- at Wmax no direct path
#   longest leg via the charger    5.4   5.8   14.9  37.6   60.8     finishes; recharging does
# Goal 1 is reachable on one battery at every wind (53 % at Wmax), as in the paper. At W/2
# the direct tour fits with little margin: the case where the paper saw SARSA visit the
# charger and Q-learning fly straight on. The charger at (7, 7) instead (off the route, longest
# leg 89.6 % at Wmax) is the paper's "moved charging spot".
# The battery matters for the plan here, so train with battery bins (`--battery-bins 4`).
description: "Paper scenario 2: 10x8 planar grid, 2 sparse balls upwind, one charging spot"
world:
  size_cells: [10, 8]
  cell_m: [62.0, 62.0]
  altitudes_m: [30.0]
  start: [9, 4, 0]
  charger: [5, 2, 0]
wind:
  kind: constant
  levels: [-1.0, -0.5, 0.0, 0.5, 1.0]
goals:
  layout: fixed
  cells: [[5, 3], [0, 1]]
  radius_m: [0.4, 0.4]
