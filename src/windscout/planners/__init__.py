"""Planners that read the world's tables and fly through `world.dynamics.step` (ARCHITECTURE:
`planners/` reads `world/` only); each returns a `Rollout`.

- `optimum`: the exact optimum with known goals (label setting over cell × goals found, with
  the battery and the charger; a compiled Dijkstra for large instances), replayed through
  `fly` before it is returned; `goal_sets`: which goals each move's detections find.
- `coverage`: the boustrophedon sweep and the lawnmower (paper §4), along x, along y, or the
  axis the energy model says is cheaper for the wind (`best`).
- `greedy`: from the current cell, fly to the cheapest cell the camera has not yet seen.
- `baselines`: every baseline by name, flown on one set of tables, with the choices it made.
"""
