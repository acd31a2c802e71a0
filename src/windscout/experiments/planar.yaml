# Paper §4.1, planar path planning (its figures "rewards_comparison" and "OptimumvsNaive").
# The paper's setup is the default; each departure from it is a variant named for it.
# - Goals: "The environment is initialized with 4 goals (N_g=4) in random spots", on cell
#   centres ("intentionally placed at the center-point of the states"): seed n flies its own
#   random layout n (layout_seed_from_seed), so the 10 seeds are 10 layouts and every
#   interval is over layouts (--quick: 3, indicative). The preset's one fixed layout is the
#   variant preset-layout.
# - State: §3.1's state holds the battery s_b: 4 bins of 25 % (battery_bins 4, the same in
#   every experiment: sparse.yaml says why). The state without it is no-battery-state.
# - Training: "constant" learns at each wind with constant ε = 0.1, the paper's first phase
#   ("taking random actions with the probability of ε for each wind scenario"), for the
#   learning curve and the episodes it takes to find all balls; "two-phase" is the paper's
#   whole plan, one agent per layout over all five winds (constant ε per wind, then all winds
#   with the episodic ε), flown greedily at each wind: the converged path. "episodic" trains
#   per wind with the episodic ε as long as "constant" (150 episodes): the two arms of the
#   episodic-ε claim, like with like.
# - Greedy flights break ties between equal action values at random (seed = the cell's seed;
#   the paper does not say how it breaks them; evaluate's default is the lowest index).
# - The sweep every row compares with: cells.STATED_SWEEP (lines along the field's long side,
#   x on this square field).
name: planar
title: "§4.1 Planar path planning: the RL planner against complete coverage"
claim: "In high wind the sweep runs out of battery just after the first ball (reward about -50);
  the RL planner finds all balls within about 10 episodes."
analysis: planar
scenario: planar-5x5
algorithms: [q]
winds: [1.0, 0.5, 0.0, -0.5, -1.0]
seeds: 10
episodes: 150
overrides: {goals.layout: random, goals.cells: null}  # 4 balls (count), on cell centres
options: {layout_seed_from_seed: true, battery_bins: 4, eval_ties: random,
          coverage_axis: long-side, coverage_axes: [x, y, best]}
variants:
  constant:
    options: {schedule: constant, epsilon: 0.1}
  episodic:
    options: {schedule: episodic, epsilon_init: 0.1}
  two-phase:
    winds: [null]
    episodes: 750  # phase 1: 75 episodes per wind at ε 0.1; phase 2: 375 over all winds
    options: {schedule: two-phase, epsilon: 0.1, epsilon_init: 0.1,
              eval_winds: [-1.0, -0.5, 0.0, 0.5, 1.0]}
  # the paper: in calm air, reducing C_r (the detection reward) makes the path shorter
  low-cr:
    winds: [null]
    episodes: 750
    overrides: {reward.detection: 25.0}
    options: {schedule: two-phase, epsilon: 0.1, epsilon_init: 0.1,
              eval_winds: [-1.0, -0.5, 0.0, 0.5, 1.0]}
  # Departures (windscout's, each beside the paper's setup in the rows' context):
  # the lower C_r without the battery in the state (beside no-battery-state)
  low-cr-no-battery-state:
    winds: [null]
    episodes: 750
    overrides: {reward.detection: 25.0}
    options: {schedule: two-phase, epsilon: 0.1, epsilon_init: 0.1, battery_bins: 1,
              eval_winds: [-1.0, -0.5, 0.0, 0.5, 1.0]}
  # the preset's one fixed layout, seeds as training runs over it (the earlier design)
  preset-layout:
    winds: [null]
    episodes: 750
    overrides: {goals.layout: fixed, goals.cells: [[2, 1], [1, 3], [3, 4], [0, 4]]}
    options: {schedule: two-phase, epsilon: 0.1, epsilon_init: 0.1, layout_seed_from_seed: false,
              eval_winds: [-1.0, -0.5, 0.0, 0.5, 1.0]}
  # the state without the battery (the paper's 1000 state-action values)
  no-battery-state:
    winds: [null]
    episodes: 750
    options: {schedule: two-phase, epsilon: 0.1, epsilon_init: 0.1, battery_bins: 1,
              eval_winds: [-1.0, -0.5, 0.0, 0.5, 1.0]}
  # "the RL path is optimal" with a state that can represent an optimal plan: the set of
  # goals found so far beside the cell and wind (--state found, its own defaults: alpha 1,
  # q_init 300, episodic ε from 0.5; no battery bins); one agent per seed (= layout) over all
  # five winds, flown greedily at each; 2 restarts, kept: the greedy flights' higher return.
  # Measured (planar-5x5 preset layout, seeds 0-2): 2.5x10^5 episodes put 14 of 15 plans
  # within 0.1 % of the optimum and the 15th at 4.4 %, 0.6-0.9 s a cell.
  found:
    winds: [null]
    episodes: 250000
    quick_episodes: 250000
    # the flights only: 10^5 episode rows a cell would be most of the results table
    # optimum: its cells solve the optimum at each wind (in the pool, cached for the analysis)
    options: {state: found, restarts: 2, coverage: false, episode_rows: false, optimum: true,
              battery_bins: 1, eval_winds: [-1.0, -0.5, 0.0, 0.5, 1.0]}
quick: {seeds: 3, episodes: 150}
