# Paper §4.3, the greedy paths with and without altitude changes (its figure "3Dmovement"):
# the 3-D planner needs 5 steps to detect all objects, the planar one 7.
name: altitude-paths
title: "§4.3 Greedy paths with and without altitude changes"
claim: "The 3-D movement requires only 5 steps to detect all objects, planar motion 7."
analysis: altitude-paths
scenario: altitude-3d
algorithms: [q]
winds: [0.0]
seeds: 10
episodes: 400
options: {schedule: episodic, epsilon_init: 0.1}
variants:
  3d: {}
  planar:
    overrides: {world.altitudes_m: [30.0]}
quick: {seeds: 3, episodes: 300}
