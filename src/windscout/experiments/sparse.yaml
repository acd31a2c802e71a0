# Paper §4.2, exploration for sparse goals (its figure "grid_prior" and the moved charger).
name: sparse
title: "§4.2 Sparse goals and a charging spot: Q-learning against SARSA"
claim: "At Wmax only paths through the charger finish; at Wmax/2 SARSA visits the charger and
  Q-learning does not; moving the charger multiplies the episodes to converge by about 10."
analysis: sparse
scenario: sparse-charging
algorithms: [q, sarsa]
winds: [-1.0, -0.5, 0.0, 0.5, 1.0]
seeds: 10
episodes: 6000
# constant ε (the paper's first phase), so the episodes to converge do not depend on the
# run's length; battery bins, because whether to recharge depends on the battery
options: {schedule: constant, epsilon: 0.1, battery_bins: 4}
variants:
  default: {}
  charger-moved:
    overrides: {world.charger: [7, 7, 0]}
    episodes: 20000
quick: {seeds: 3, episodes: 2000}
