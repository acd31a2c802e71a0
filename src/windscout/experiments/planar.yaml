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
  # goals found so far beside the cell (--state found, its own defaults: alpha 1, q_init 300,
  # episodic ε from 0.5); 2 restarts, the one whose greedy flight earns most (the env's reward).
  # Measured on planar-5x5, 5 winds x seeds 0-4: 10^5 episodes put all 25 plans within 0.1 %
  # of the optimum (0.3 s a cell), 5x10^4 (quick) 24 of 25 within 5 % (0.1 s a cell).
  found:
    episodes: 100000
    quick_episodes: 50000
    options: {state: found, restarts: 2, coverage: false}
quick: {seeds: 3, episodes: 100}
