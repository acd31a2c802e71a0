# Paper §4.3, 3-D path planning on the 630 m field (its figure "3DnPlanar"): collected reward
# per 10-episode window, 3-D against planar, over 5 object layouts (seed n uses layout seed n),
# objects relocated every 100 episodes, wind drawn per episode.
name: altitude
title: "§4.3 3-D against planar exploration on the 630 m field"
claim: "Operating in 3-D gives higher rewards (more objects per battery) but converges slower."
analysis: altitude
scenario: exploration-630
algorithms: [q]
winds: [null]
seeds: 5
episodes: 1000
options: {schedule: episodic, epsilon_init: 0.1, layout_seed_from_seed: true}
variants:
  3d: {}
  planar:
    overrides: {world.altitudes_m: [30.0]}
quick: {seeds: 2, episodes: 300}
