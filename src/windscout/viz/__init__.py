"""Pictures people would rather look at than read, drawn from saved state (rollouts, runs,
tables); nothing here flies or trains.

- `maps`: the one map drawer, `draw_map` (field, balls found and missed, charger, wind, paths
  coloured by battery), and the figures made of it: `paths_figure` (report), `write_paths_figure`
  (`compare`, `coverage --png`).
- `training`: the learning curve of a run (`write_learning_curve`).
- `scenario`: the camera streams and the rendered map of a scenario, and a flight's GIF.
- `pyplot()`: matplotlib's pyplot on the file-only Agg backend, for every figure outside viz.
"""

from windscout.viz._pyplot import pyplot
from windscout.viz.maps import (
    battery_scale,
    draw_map,
    goals_found,
    map_figure,
    paths_figure,
    write_paths_figure,
)
from windscout.viz.scenario import (
    camera_figure,
    camera_positions,
    flight_gif,
    render_scenario,
)
from windscout.viz.training import write_learning_curve

__all__ = ["battery_scale", "camera_figure", "camera_positions", "draw_map", "flight_gif",
           "goals_found", "map_figure", "paths_figure", "pyplot", "render_scenario",
           "write_learning_curve", "write_paths_figure"]
