# Scenario 1 of the paper (§4.1): planar path planning on a 5x5 grid with four balls placed
# on cell centres, so the complete-coverage sweep detects each ball when it reaches its cell.
# 25 cells x 5 winds x 8 actions = 1000 state-action values.
description: "Paper scenario 1: 5x5 planar grid, 62 m cells, 30 m altitude, 4 balls on cell centres"
world:
  size_cells: [5, 5]
  cell_m: [62.0, 62.0]
  altitudes_m: [30.0]
  start: [0, 0, 0]
wind:
  kind: constant
  levels: [-1.0, -0.5, 0.0, 0.5, 1.0]
goals:
  layout: fixed
  cells: [[2, 1], [1, 3], [3, 4], [0, 4]]
  radius_m: [0.4, 0.4]
