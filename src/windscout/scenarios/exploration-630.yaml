# Scenario 4 of the paper (§4.3-4.4): energy-aware exploration of a 630 m x 630 m field,
# 21x21 cells of 30 m at 5 altitude layers (2205 states; x 5 winds x 10 actions = 110250).
# Ten balls of random radius lie anywhere in the field and are relocated every 100 episodes;
# the wind is drawn per episode. The battery is sized so the no-wind sweep at the lowest layer
# uses exactly one battery (the paper sized the field so a sweep takes one battery life).
# Small balls vanish at the upper layers: at 30 m a ball needs r >= 0.27 m to cover 4 pixels,
# at 90 m r >= 0.8 m.
description: "Paper scenario 4: 630 m field, 21x21x5, 10 random balls relocated every 100 episodes"
world:
  size_cells: [21, 21]
  cell_m: [30.0, 30.0]
  altitudes_m: [30.0, 45.0, 60.0, 75.0, 90.0]
  start: [0, 0, 0]
wind:
  kind: constant
  levels: [-1.0, -0.5, 0.0, 0.5, 1.0]
battery:
  scale_to_sweep: true
goals:
  layout: random
  count: 10
  on_cell_centres: false
  radius_m: [0.3, 0.8]
  relocate_every: 100
  seed: 630
