# Paper §4.4, energy-aware exploration (its figure "traversed_time"): 10 objects on the 630 m
# field, one layout per seed (seed n flies goal layout seed n), normalised wind 0, 0.5 and 1.
# (A) flight time to detect all objects with unlimited battery, RL after 10 learning episodes
#     (the paper's protocol) and after 1000, against the coverage sweep;
# (B) objects detected within one battery life.
name: exploration
title: "§4.4 Energy-aware exploration: objects per battery and time to find them all"
claim: "Within one battery the RL planner detects more than 2x the sweep's objects at w/Wmax =
  0.5 and about 4x at 1."
analysis: exploration
scenario: exploration-630
algorithms: [q, sarsa]
winds: [0.0, 0.5, 1.0]
# Design: 20 seeds x 1 layout each = 20 layouts (seed n trains on and flies goal layout n;
# the goals never move, so an agent learns the layout it is scored on, as in the paper's
# protocol), paired across planners (RL and the sweeps fly the same layouts). The §4.4 claims
# are averages over layouts (objects per battery, time to find all, the optimality gap), so
# the layout is the unit the bootstrap resamples; --quick: 3 seeds (indicative only).
seeds: 20
episodes: 2000
# the sweep along x (lines along the wind), and also across it (y) and the axis of lower
# planned energy (best): the §4.4 verdicts depend on which one the paper flew
options: {schedule: episodic, epsilon_init: 0.1, layout_seed_from_seed: true, coverage_axis: x,
          coverage_axes: [y, best]}
# One layout per seed; the paper's battery: 20 min at 22 m/s in calm air (26.4 km). Capacity
# in cost units = 1200 s x 22 m/s / 30 m per cell x 2.7568 units per calm cell = 2426.0
# (tests/test_claims.py checks it); the scenario preset sizes it to one calm sweep (13.2 km),
# which the variant one-battery-ours keeps.
overrides: {goals.relocate_every: null, battery.scale_to_sweep: false, battery.capacity: 2426.0}
variants:
  one-battery: {}
  one-battery-ours:
    overrides: {battery.scale_to_sweep: true}
  unlimited:  # the claim is at no wind; its untrained flights are long (thousands of moves)
    overrides: {battery.unlimited: true}
    episodes: 10
    winds: [0.0]
  unlimited-1000:  # its cells also solve their layout's optimum (the gap and the ceiling)
    overrides: {battery.unlimited: true}
    episodes: 1000
    options: {optimum: true}
quick: {seeds: 3, episodes: 300, variants: [one-battery, unlimited, unlimited-1000]}
