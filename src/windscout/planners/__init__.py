"""Planners that read the world's tables and fly through `world.dynamics.step` (ARCHITECTURE:
`planners/` reads `world/` only).

- `coverage`: the boustrophedon sweep and the lawnmower (paper §4), along x, along y, or the
  axis the energy model says is cheaper for the wind (`best`).
- `greedy`: from the current cell, fly to the cheapest cell the camera has not yet seen.
- `baselines`: every baseline by name, flown on one set of tables, with the choices it made.
"""
