"""Vehicle profiles: the shipped files load, energy in Wh follows the profile, bad files say
what is wrong."""

import numpy as np
import pytest
import yaml

from windscout.errors import ConfigError
from windscout.physics.vehicle import (
    DEFAULT_VEHICLE,
    VehicleProfile,
    load_vehicle,
    vehicle_names,
    vehicle_to_yaml,
)

COMPASS = np.radians(np.arange(0, 360, 45))
UNITS = np.c_[np.cos(COMPASS), np.sin(COMPASS)]


@pytest.mark.parametrize("name", vehicle_names())
def test_shipped_profile_round_trips_and_drains_its_battery_over_its_endurance(name):
    v = load_vehicle(name)
    assert VehicleProfile.model_validate(yaml.safe_load(vehicle_to_yaml(v))) == v
    endurance_m = v.endurance_s * v.cruise_speed_mps
    calm = v.energy_wh(UNITS, np.full(8, endurance_m), np.zeros((8, 2)))
    np.testing.assert_allclose(calm, v.battery_wh, rtol=1e-12)


@pytest.mark.parametrize("name", vehicle_names())
def test_headwind_costs_more_than_tailwind(name):
    v = load_vehicle(name)
    wind = np.tile([6.0, 0.0], (8, 1))  # blowing towards +x: heading +x is a tailwind
    e = v.energy_wh(UNITS, np.full(8, 1000.0), wind)
    assert e[4] > e[2] > e[0]  # into the wind > across > with it


def test_default_is_the_papers_drone():
    v = load_vehicle()
    assert v.name == DEFAULT_VEHICLE
    assert (v.cruise_speed_mps, v.endurance_min) == (22.0, 20.0)
    assert v.usable_wh == pytest.approx(v.battery_wh * 0.8)


def test_unknown_vehicle_names_the_shipped_ones():
    with pytest.raises(ConfigError, match="unknown vehicle 'nope'.*paper-drone"):
        load_vehicle("nope")


@pytest.mark.parametrize("patch, problem", [
    ({"battery_wh": -1}, "battery_wh: must be positive"),
    ({"reserve_fraction": 1.0}, r"reserve_fraction: must be in \[0, 1\)"),
    ({"wings": 2}, "wings: unknown field"),
    ({"endurance_min": None}, "endurance_min is needed"),
])
def test_bad_profile_is_one_line_naming_the_field(tmp_path, patch, problem):
    data = yaml.safe_load(vehicle_to_yaml(load_vehicle()))
    data.update(patch)
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=problem) as err:
        load_vehicle(path)
    assert "\n" not in str(err.value)
