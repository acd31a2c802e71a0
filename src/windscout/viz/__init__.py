"""Pictures people would rather look at than read, drawn from saved state; nothing here flies
or trains (except `greedy_flight_gif`, which flies the agent it is given).

- `maps`: the one map drawer, `draw_map` (field, balls found and missed, charger, wind, paths
  coloured by battery), and the figures made of it: `paths_figure` (report), `write_paths_figure`
  (`compare`, `coverage --png`).
- `training`: the learning curve of a run (`write_learning_curve`).
- `scenario`: the camera streams, the rendered map and the greedy-flight GIF of a scenario.
"""

from windscout.viz.maps import (
    battery_scale,
    draw_field,
    draw_map,
    goals_found,
    map_figure,
    paths_figure,
    write_paths_figure,
)
from windscout.viz.scenario import (
    camera_figure,
    camera_positions,
    greedy_flight_gif,
    render_scenario,
)
from windscout.viz.training import write_learning_curve

__all__ = ["battery_scale", "camera_figure", "camera_positions", "draw_field", "draw_map",
           "goals_found", "greedy_flight_gif", "map_figure", "paths_figure", "render_scenario",
           "write_learning_curve", "write_paths_figure"]
