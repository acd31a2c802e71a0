# Paper §4.4, energy-aware exploration (its figure "traversed_time"): 10 objects on the 630 m
# field, one layout per seed (seed n flies goal layout seed n), normalised wind 0, 0.5 and 1.
# (A) flight time to detect all objects with unlimited battery "after 10 learning episodes"
#     (the 10th learning episode's own flight, the greedy flight after 10 beside it) and
#     after 1000 (windscout's count: the paper names none), against the coverage sweep;
# (B) objects detected within one battery life.
# The paper's setup is the default; each departure from it is a variant named for it.
# - Battery: "The search domain size is adjusted so that a quadrotor can sweep the entire
#   domain with 50% overlap in a common SOTA flight time of 20 minutes": one complete sweep
#   takes the battery. The sweep with 50 % overlap of the 60 m footprint flies 30 m lanes,
#   every cell centre (441 cells); the paper's own numbers (21 x 21 cells of 30 m at 22 m/s)
#   make it 10 minutes, so "20 minutes" and "the sweep takes the battery" cannot both hold;
#   the design intent is the second: the preset's battery is one calm sweep
#   (battery.scale_to_sweep, 1213.0 units). The 20-minute battery (1200 s x 22 m/s / 30 m per
#   cell x 2.7568 units per calm cell = 2426.0 units, two sweeps) is the variant
#   battery-20min. Row 4.4-battery flies the calm sweep through the env's own step.
# - State: §3.1's state holds s_b: 4 bins of 25 % (battery_bins 4, as in every experiment:
#   sparse.yaml says why; 2205 cells x 5 winds x 4 bins x 10 actions = 441 000 entries);
#   the state without it (the paper's 110 250 count) is the variant no-battery-state.
# - Greedy flights break ties at random (seed = the cell's seed): after 10 episodes most
#   action values are still equal, and the lowest index flies east into the same cells.
# - The sweep: cells.STATED_SWEEP (lines along the long side; x on this square field); the
#   sweeps along x, y and the axis of lower planned energy (best) are flown too, as the
#   rows' context columns.
# - ε: the paper is silent on §4.4's schedule; windscout's episodic ε at the cell's wind.
# Design: 20 seeds x 1 layout each = 20 layouts (the goals never move, so an agent learns the
# layout it is scored on), paired across planners (RL and the sweeps fly the same layouts);
# the layout is the unit the bootstrap resamples; --quick: 3 seeds (indicative only).
name: exploration
title: "§4.4 Energy-aware exploration: objects per battery and time to find them all"
claim: "Within one battery the RL planner detects more than 2x the sweep's objects at w/Wmax =
  0.5 and about 4x at 1."
analysis: exploration
scenario: exploration-630
algorithms: [q, sarsa]
winds: [0.0, 0.5, 1.0]
seeds: 20
episodes: 2000
options: {schedule: episodic, epsilon_init: 0.1, layout_seed_from_seed: true, battery_bins: 4,
          eval_ties: random, coverage_axis: long-side, coverage_axes: [x, y, best]}
overrides: {goals.relocate_every: null}  # the preset's battery: one calm sweep
variants:
  one-battery:
    options: {battery_sweep: true}
  # Departures:
  battery-20min:  # the paper's "20 minutes" taken literally: two calm sweeps
    overrides: {battery.scale_to_sweep: false, battery.capacity: 2426.0}
    options: {battery_sweep: true}
  no-battery-state:
    options: {battery_bins: 1}
  # A: unlimited battery; its untrained flights are long (thousands of moves)
  unlimited:
    overrides: {battery.unlimited: true}
    episodes: 10
  unlimited-1000:  # its cells also solve their layout's optimum (the gap and the ceiling)
    overrides: {battery.unlimited: true}
    episodes: 1000
    options: {optimum: true}
  # Departure: the same without the battery in the state, at the claim's wind (no wind)
  unlimited-1000-no-battery-state:
    overrides: {battery.unlimited: true}
    episodes: 1000
    winds: [0.0]
    options: {battery_bins: 1}
quick: {seeds: 3, episodes: 300, variants: [one-battery, battery-20min, unlimited,
                                            unlimited-1000]}
