"""Physics of the paper's drone: drag table, power models, wind fields (docs/model.md §2)."""

from pathlib import Path

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError, DataFileError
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


def check_data_files(cfg: ScenarioConfig, source: str) -> None:
    """Load the data files the scenario names now (its drag table, its wind grid), so a
    command that only reads the config (`show`) fails where a run would: a one-line
    `ConfigError` naming `source`."""
    try:
        if cfg.power.drag_file is not None:
            DragTable.from_csv(cfg.power.drag_file)
        if cfg.wind.kind == "gridded" and cfg.wind.grid_file is not None:
            if not Path(cfg.wind.grid_file).is_file():
                raise DataFileError(f"wind.grid_file {cfg.wind.grid_file} does not exist")
    except DataFileError as exc:
        raise ConfigError(f"{source}: {exc}") from None


__all__ = [
    "ConstantWind", "DragTable", "GriddedWind", "GustWind", "PaperPowerModel", "PowerModel",
    "RotaryWingParameters", "RotaryWingPowerModel", "ShearWind", "WindField", "airspeed_and_angle",
    "check_data_files", "make_wind", "wind_vector",
]
