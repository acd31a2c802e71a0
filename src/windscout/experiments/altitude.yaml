# Paper §4.3, 3-D path planning on the 630 m field (its figure "3DnPlanar"): collected reward
# per 10-episode window, 3-D against planar, over the object layouts (seed n uses layout seed
# n), objects relocated every 100 episodes, wind drawn per episode; the paper's two-phase ε
# (constant ε per wind, then the episodic ε over all winds).
# Two pairs: the preset's goals (radii 0.3-0.8 m: the detector's 4-pixel minimum leaves the
# upper layers almost blind, 100/80/54/28/2 % of goals visible at 30/45/60/75/90 m), and
# "visible" goals (radii 0.5-1.2 m: 100/100/96/77/58 %), so that climbing trades a wider view
# for fewer detections, the trade-off the paper describes.
# Design: 10 seeds x 10 layouts each (the goals move every 100 of the 1000 episodes; 30
# layouts in the 3000 episodes of the visible pair; seed n draws layouts (n, 0), (n, 1), ...),
# so the learning curves average 100 layouts (300 visible) and the late-reward and objects
# claims (last 20 % of episodes) 20 (60), paired across 3-D and planar (same seed, same
# layouts and winds); the bootstrap resamples seeds. --quick: 3 seeds x 3 layouts (indicative).
# The *-fixed pairs (episodes to converge, see the decision below): 10 seeds x 1 layout each
# (seed n flies layout n in every episode), calm air, paired by seed.
name: altitude
title: "§4.3 3-D against planar exploration on the 630 m field"
claim: "Operating in 3-D gives higher rewards (more objects per battery) but converges slower."
analysis: altitude
scenario: exploration-630
algorithms: [q]
winds: [null]
seeds: 10
# Episodes: by the convergence criterion of §4.2 (half of 50 consecutive training episodes
# find every goal; the report's convergence table) none of the four paper-design runs below
# converges, and more episodes do not help: measured on seed 0 (3d, 3d-visible, planar), 1000,
# 5000 and 20000 episodes, no training episode finds all 10 goals; goals move every 100
# episodes and the table's state holds no goal, so it cannot learn where they are: "converged"
# is undefined for them. Their "slower" rows compare the reward's rise instead; convergence by
# the criterion is measured on the fixed-layout variants (*-fixed, below).
episodes: 1000
# The analysis reads the training episodes only: no sweeps, and each cell's greedy flight in
# calm air alone (not at all five winds; it stays in the store for whoever opens it).
# The paper's setup: the state holds the battery (4 bins of 25 %, as in every experiment:
# sparse.yaml says why); greedy flights break ties at random (seed = the cell's seed). The
# state without the battery is the departure pair *-no-battery-state.
options: {schedule: two-phase, epsilon: 0.1, epsilon_init: 0.1, layout_seed_from_seed: true,
          coverage: false, eval_winds: [0.0], battery_bins: 4, eval_ties: random}
variants:
  3d: {}
  planar:
    overrides: {world.altitudes_m: [30.0]}
  3d-no-battery-state:
    options: {battery_bins: 1}
  planar-no-battery-state:
    overrides: {world.altitudes_m: [30.0]}
    options: {battery_bins: 1}
  3d-visible:
    overrides: {goals.radius_m: [0.5, 1.2]}
    episodes: 3000
  planar-visible:
    overrides: {world.altitudes_m: [30.0], goals.radius_m: [0.5, 1.2]}
    episodes: 3000
  # Decision (issue 10, item 7): convergence is measured where it is defined, on fixed
  # layouts. The *-fixed pairs: the goals never relocate (seed n flies its own layout n in
  # every episode), 3-D against planar paired by seed, in calm air (one wind per cell, as
  # §4.4's cells), the paper's two-phase ε at that wind, and the discount gamma 0.95 instead
  # of the paper's 1 (§4: gamma = 1, alpha = 0.5).
  # Measured on exploration-630 (episodes to converge by the criterion above):
  # - every goal is findable on one battery: the clairvoyant optimum (planners.optimum) finds
  #   all 10 with 10-24 % of it, seeds 0-2, every wind;
  # - gamma 1: 20000 episodes converge in 0 of 3 3-D and 0 of 3 planar runs (seeds 0-2);
  #   with the episodic ε 4 of 10 3-D at 20000, 7 of 10 at 50000, the rest near 200000
  #   (~10x the budget). The paper's state holds no found goal, so an undiscounted greedy
  #   path that revisits a cell loops until the battery is empty; discounting makes it cost;
  # - 20000 episodes, 10 seeds, 3-D runs converged: gamma 0.99 4 of 10, 0.98 9 of 10, 0.95
  #   10 of 10 (3-D 1651-18027 episodes, most 16000-18000; planar 65-16643; the same for the
  #   visible pair: 3-D 15563-18003, planar 74-16643);
  # - over all five winds (two-phase, gamma 0.95) the 3-D table does not converge within
  #   budget: seed 4 censored at 50000 and 80000 episodes.
  # Under the paper's ε, which decays over the run's length, the episode of convergence scales
  # with the run (3-D seed 0: 4386 of 5000, 8455 of 10000, 16958 of 20000): the rows compare
  # 3-D and planar under the same plan. A 20000-episode cell costs ~0.3 s CPU (3-D), 0.2 s
  # planar. --quick: the preset pair only, 4000 episodes (seeds 0-2: all 12 runs of both pairs
  # converge at 4000; at 3000 one 3-D run of the preset pair and two of the visible pair are
  # censored); both pairs cost ~2.5 s CPU in a quick run, one ~1 s; indicative only.
  3d-fixed:
    overrides: {goals.relocate_every: null}
    episodes: 20000
    quick_episodes: 4000
    winds: [0.0]
    options: {gamma: 0.95}
  planar-fixed:
    overrides: {world.altitudes_m: [30.0], goals.relocate_every: null}
    episodes: 20000
    quick_episodes: 4000
    winds: [0.0]
    options: {gamma: 0.95}
  3d-visible-fixed:
    overrides: {goals.radius_m: [0.5, 1.2], goals.relocate_every: null}
    episodes: 20000
    winds: [0.0]
    options: {gamma: 0.95}
  planar-visible-fixed:
    overrides: {world.altitudes_m: [30.0], goals.radius_m: [0.5, 1.2],
                goals.relocate_every: null}
    episodes: 20000
    winds: [0.0]
    options: {gamma: 0.95}
quick: {seeds: 3, episodes: 300,
        variants: [3d, planar, 3d-visible, planar-visible, 3d-fixed, planar-fixed]}
