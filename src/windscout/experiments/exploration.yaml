# Paper §4.4, energy-aware exploration (its figure "traversed_time"): 10 objects on the 630 m
# field, 5 layouts (seed n uses layout seed n), normalised wind 0, 0.5 and 1.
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
seeds: 5
episodes: 2000
options: {schedule: episodic, epsilon_init: 0.1, layout_seed_from_seed: true, coverage_axis: x}
overrides: {goals.relocate_every: null}  # one layout per seed: the paper's 5 goal distributions
variants:
  one-battery: {}
  unlimited:
    overrides: {battery.unlimited: true}
    episodes: 10
  unlimited-1000:
    overrides: {battery.unlimited: true}
    episodes: 1000
quick: {seeds: 1, episodes: 400}
