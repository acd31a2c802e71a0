# Paper §4.2, exploration for sparse goals (its figure "grid_prior" and the moved charger).
name: sparse
title: "§4.2 Sparse goals and a charging spot: Q-learning against SARSA"
claim: "At Wmax only paths through the charger finish; at Wmax/2 SARSA visits the charger and
  Q-learning does not; moving the charger multiplies the episodes to converge by about 10."
analysis: sparse
scenario: sparse-charging
algorithms: [q, sarsa]
winds: [-1.0, -0.5, 0.0, 0.5, 1.0]
seeds: 5
episodes: 1500
options: {schedule: episodic, epsilon_init: 0.1}
variants:
  default: {}
  charger-moved:
    overrides: {world.charger: [2, 0, 0]}
quick: {seeds: 2, episodes: 600}
