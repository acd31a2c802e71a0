# Paper §4.3, the greedy paths with and without altitude changes (its figure "3Dmovement"):
# the 3-D planner needs 5 steps to detect all objects, the planar one 7.
# The paper's setup is the default: the state holds the battery (4 bins of 25 %, as in every
# experiment: sparse.yaml says why); greedy flights break ties at random (seed = the cell's
# seed). The figure is one demonstration on one layout: the preset's (its moves counted by
# breadth-first search: 5 with altitude changes, 7 without), seeds are training runs.
# Departure: the state without the battery, *-no-battery-state.
name: altitude-paths
title: "§4.3 Greedy paths with and without altitude changes"
claim: "The 3-D movement requires only 5 steps to detect all objects, planar motion 7."
analysis: altitude-paths
scenario: altitude-3d
algorithms: [q]
winds: [0.0]
seeds: 10
episodes: 400
options: {schedule: episodic, epsilon_init: 0.1, battery_bins: 4, eval_ties: random}
variants:
  3d: {}
  planar:
    overrides: {world.altitudes_m: [30.0]}
  3d-no-battery-state:
    options: {battery_bins: 1}
  planar-no-battery-state:
    overrides: {world.altitudes_m: [30.0]}
    options: {battery_bins: 1}
quick: {seeds: 3, episodes: 300}
