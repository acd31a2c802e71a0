"""Physics of the paper's drone: drag table, power models, wind fields (docs/model.md §2)."""

from windscout.physics.drag import DragTable
from windscout.physics.power import (
    PaperPowerModel,
    PowerModel,
    RotaryWingParameters,
    RotaryWingPowerModel,
    airspeed_and_angle,
)
from windscout.physics.wind import (
    ConstantWind,
    GriddedWind,
    GustWind,
    ShearWind,
    WindField,
    make_wind,
    wind_vector,
)

__all__ = [
    "ConstantWind", "DragTable", "GriddedWind", "GustWind", "PaperPowerModel", "PowerModel",
    "RotaryWingParameters", "RotaryWingPowerModel", "ShearWind", "WindField", "airspeed_and_angle",
    "make_wind", "wind_vector",
]
