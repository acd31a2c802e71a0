# Scenario 3 of the paper (§4.3): 3-D path planning. The 5x5 grid of scenario 1 with three
# altitude layers (actions 8 up and 9 down). A higher camera sees more ground (footprint
# 2h x 1.125h) but small balls fall under the detector's 4-pixel minimum: the 0.35 m ball is
# found only from 30 m, the 1.2 m balls up to about 135 m. With this layout the fewest moves
# that detect all four balls are 7 in the plane and 5 with altitude changes (the paper's
# 7 against 5), counted by breadth-first search over what the detector reports per move.
description: "Paper scenario 3: 5x5x3 grid (30, 75, 120 m), balls of 0.35 m and 1.2 m"
world:
  size_cells: [5, 5]
  cell_m: [62.0, 62.0]
  altitudes_m: [30.0, 75.0, 120.0]
  start: [0, 0, 0]
wind:
  kind: constant
  levels: [-1.0, -0.5, 0.0, 0.5, 1.0]
goals:
  layout: fixed
  cells: [[1, 1], [3, 3], [3, 4], [0, 3]]
  radii_m: [0.35, 1.2, 1.2, 1.2]
