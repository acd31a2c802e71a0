# Paper §4.1, planar path planning (its figures "rewards_comparison" and "OptimumvsNaive").
# Two arms: "constant" learns with constant ε = 0.1, the paper's first phase, for the learning
# curve and the episodes it takes to find all balls; "episodic" trains with the paper's
# episodic ε until the greedy path has converged, for the path figure.
name: planar
title: "§4.1 Planar path planning: the RL planner against complete coverage"
claim: "In high wind the sweep runs out of battery just after the first ball (reward about -50);
  the RL planner finds all balls within about 10 episodes."
analysis: planar
scenario: planar-5x5
algorithms: [q]
winds: [1.0, 0.5, 0.0, -0.5, -1.0]  # "at every wind": all five
# Design: 10 seeds; the layout is the preset's (fixed per seed 0), so seeds are training runs.
seeds: 10
episodes: 150
options: {coverage_axis: x}
variants:
  constant:
    episodes: 60
    options: {schedule: constant, epsilon: 0.1}
  episodic:
    options: {schedule: episodic, epsilon_init: 0.1}
  # the paper: in calm air, reducing C_r (the detection reward) makes the path shorter
  low-cr:
    overrides: {reward.detection: 25.0}
    options: {schedule: episodic, epsilon_init: 0.1}
  # "the RL path is optimal" with a state that can represent an optimal plan: the set of
  # goals found so far beside the cell and wind (--state found, its own defaults: alpha 1,
  # q_init 300, episodic ε from 0.5); one agent per seed over all five winds (one cell, not
  # five), flown greedily at each; 2 restarts, kept: the greedy flights' higher return.
  # Measured (planar-5x5, seeds 0-2): 2.5x10^5 episodes put 14 of 15 plans within 0.1 % of
  # the optimum and the 15th at 4.4 %, 0.6-0.9 s a cell.
  found:
    winds: [null]
    episodes: 250000
    quick_episodes: 250000
    # the flights only: 10^5 episode rows a cell would be most of the results table
    # optimum: its cells solve the optimum at each wind (in the pool, cached for the analysis)
    options: {state: found, restarts: 2, coverage: false, episode_rows: false, optimum: true,
              eval_winds: [-1.0, -0.5, 0.0, 0.5, 1.0]}
quick: {seeds: 3, episodes: 100}
