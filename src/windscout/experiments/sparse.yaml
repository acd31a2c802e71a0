# Paper §4.2, exploration for sparse goals (its figure "grid_prior" and the moved charger).
# The paper's setup is the default; each departure from it is a variant named for it.
# The world. The paper's figure of it ("baseline") is not in its text; what the text fixes:
# two goals "spread in sparse locations of the domain far from the initial state", a fixed
# start, a charging spot, five constant winds, positive levels the headwinds ("the head-wind
# fields (W_max/2, W_max) could cause a fast drop in battery level"), goal 1 reachable on one
# battery at every wind, at W_max only paths through the charger finish, and the charger
# "moved ... to (x_c, y_c) = (20, 0)", which needs a grid at least 21 cells wide. What the
# text leaves open is ours, derived from those lines: a 21 x 10 grid of 62 m cells (the
# preset's cells), the start on the east edge (20, 5), so the goals lie upwind; and as a
# battery of 100 flies at most 8 columns into W_max (12.2 % a diagonal column), both goals
# within 8 columns of x = 20, so that a charger at (20, 0) is on a feasible route:
# goal 1 (15, 9), goal 2 (14, 1), the charger at (17, 5), off the line between them (at
# W_max/2 the least-energy tour passes it by; at W_max it must stop there).
# Least energy that finds both goals (battery %, planners.optimum, the env's own rules):
#   w/Wmax                    -1     -0.5    0      0.5    1
#   charger at (17, 5)        35.0   29.6   41.5   70.1   112.7 (one recharge)
#   charger at (20, 0)        35.0   29.6   41.5   70.1   153.0 (one recharge, 21 moves)
#   no charger                35.0   29.6   41.5   70.1   none: at W_max no direct path
#   goal 1 alone               2.5    4.6   18.4   41.0    65.3 (one battery at every wind)
# The preset's invented 10 x 8 world (sparse-charging, charger (5, 2)), where (20, 0) does
# not fit, is the variant preset-world.
# State: 4 battery bins of 25 % (battery_bins 4): §3.1's state holds s_b, and whether to
# recharge depends on it; 4 is the preset's measured setting (sparse-charging trains with
# it), used in every experiment so one rule holds; 10 bins would make each state 10 times
# rarer in the same episodes (and a 630-cell table 1.1 M entries).
# Training: constant ε = 0.1 at each wind, the paper's first phase ("taking random actions
# with the probability of ε for each wind scenario ... After the first convergence"), so
# the episodes to converge are the problem's, not a share of the run's length.
# Greedy flights break ties at random (seed = the cell's seed).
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
overrides: {world.size_cells: [21, 10], world.start: [20, 5, 0], world.charger: [17, 5, 0],
            goals.cells: [[15, 9], [14, 1]]}
options: {schedule: constant, epsilon: 0.1, battery_bins: 4, eval_ties: random}
variants:
  default: {}
  # the claim is at W_max: 10x the preset charger's episodes (~2400 for Q-learning) must fit
  charger-moved:
    overrides: {world.charger: [20, 0, 0]}
    winds: [1.0]
    episodes: 40000
  # Departure: windscout's invented world of the preset (10 x 8, start (9, 4), charger (5, 2))
  preset-world:
    overrides: {world.size_cells: [10, 8], world.start: [9, 4, 0], world.charger: [5, 2, 0],
                goals.cells: [[5, 3], [0, 1]]}
quick: {seeds: 3, episodes: 2000}
