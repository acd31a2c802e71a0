# Scenario 2 of the paper (§4.2): exploration for sparse goals with a charging spot.
# A 10x8 planar grid; the drone starts in the south-east corner and two balls lie far to the
# west, so positive wind levels (blowing toward +x) are headwinds on the way out. The layout
# makes the paper's result visible (energies of the cheapest tours, battery percent):
#   w/Wmax  -1    -0.5   0     0.5   1
#   direct  23.6  23.0  45.9  81.0  124.9   <- at Wmax no path without the charger finishes
#   longest leg through the charger: 78.8 at Wmax (so recharging makes it feasible)
# At W/2 the direct tour fits in one battery but with little margin: the case where the paper
# saw SARSA visit the charger and Q-learning go straight for goal 2.
description: "Paper scenario 2: 10x8 planar grid, 2 sparse balls far upwind, one charging spot"
world:
  size_cells: [10, 8]
  cell_m: [62.0, 62.0]
  altitudes_m: [30.0]
  start: [9, 0, 0]
  charger: [6, 5, 0]
wind:
  kind: constant
  levels: [-1.0, -0.5, 0.0, 0.5, 1.0]
goals:
  layout: fixed
  cells: [[0, 1], [3, 7]]
  radius_m: [0.4, 0.4]
