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
name: altitude
title: "§4.3 3-D against planar exploration on the 630 m field"
claim: "Operating in 3-D gives higher rewards (more objects per battery) but converges slower."
analysis: altitude
scenario: exploration-630
algorithms: [q]
winds: [null]
seeds: 10
# Episodes: by the convergence criterion of §4.2 (half of 50 consecutive training episodes
# find every goal; the report's convergence table) none of these runs converges, and more
# episodes do not help: measured on seed 0 (3d, 3d-visible, planar), 1000, 5000 and 20000
# episodes, no training episode finds all 10 goals; goals move every 100 episodes and the
# table's state holds no goal, so it cannot learn where they are. 20000 episodes cost 6-7 s
# a 3-D cell against 1.1 s planar; not worth it for a criterion no run reaches.
episodes: 1000
options: {schedule: two-phase, epsilon: 0.1, epsilon_init: 0.1, layout_seed_from_seed: true}
variants:
  3d: {}
  planar:
    overrides: {world.altitudes_m: [30.0]}
  3d-visible:
    overrides: {goals.radius_m: [0.5, 1.2]}
    episodes: 3000
  planar-visible:
    overrides: {world.altitudes_m: [30.0], goals.radius_m: [0.5, 1.2]}
    episodes: 3000
quick: {seeds: 3, episodes: 300}
