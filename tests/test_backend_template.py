"""flight/backend_template.py is a working backend: made by the one factory, flown one leg
directly and through the three-process pipeline (the path `windscout fly` takes), it charges
the world model's energy and its frames show what the grid's show. The base class gives it
the documented defaults (iter_leg through fly_leg, a nadir camera, no telemetry between
captures)."""

from __future__ import annotations

import numpy as np
import pytest

from windscout.config import load_scenario
from windscout.errors import ConfigError
from windscout.flight.backend import FlightBackend, check_backend, make_backend
from windscout.flight.backend_template import PointBackend
from windscout.flight.grid import GridBackend
from windscout.flight.pipeline import FlightPipeline
from windscout.world.model import SurveyModel

SPEC = "windscout.flight.backend_template:PointBackend"
CFG = load_scenario("planar-5x5")
MODEL = SurveyModel(CFG)
START = MODEL.grid.index(CFG.world.start)
NE = 1  # the move from the start onto the ball's row (SPEC §1)
WIND = 1.0
# a leg's wall-clock limit: generous, the first leg compiles the renderer on a cold cache
LEG_TIMEOUT_S = 300.0


def _leg() -> np.ndarray:
    return MODEL.perception(0).poses(START, NE)


def test_the_factory_makes_the_template_with_the_base_class_defaults():
    backend = make_backend(SPEC, CFG, wind_level=WIND)
    assert isinstance(backend, PointBackend) and isinstance(backend, FlightBackend)
    start = backend.take_off(MODEL.grid.centres_m[START])
    assert start.energy_pct == 0.0 and start.time_s == 0.0
    assert backend.camera_rotation(start) is None and backend.telemetry() is None
    streamed = list(backend.iter_leg(_leg(), CFG.uav.ground_speed_mps, ("segmentation",),
                                     LEG_TIMEOUT_S))
    assert len(streamed) == len(_leg())
    backend.close()


def test_one_leg_charges_the_world_models_cost_and_films_the_grids_frames():
    speed = CFG.uav.ground_speed_mps
    point = make_backend(SPEC, CFG, wind_level=WIND)
    grid = GridBackend(CFG, wind_level=WIND)
    for backend in (point, grid):
        backend.take_off(MODEL.grid.centres_m[START])
    flown = point.fly_leg(_leg(), speed, ("segmentation", "depth"), LEG_TIMEOUT_S)
    expected = grid.fly_leg(_leg(), speed, ("segmentation", "depth"), LEG_TIMEOUT_S)
    end = flown[-1].telemetry
    # the straight pieces of a move cost what the move costs (the same rule, summed)
    np.testing.assert_allclose(end.energy_pct, MODEL.cost_table(WIND)[START, NE], rtol=1e-9)
    np.testing.assert_allclose(end.energy_j, expected[-1].telemetry.energy_j, rtol=1e-9)
    np.testing.assert_allclose(end.time_s, expected[-1].telemetry.time_s, rtol=1e-9)
    np.testing.assert_array_equal(end.position_m, _leg()[-1])
    for got, want in zip(flown, expected, strict=True):
        for stream in ("segmentation", "depth"):
            np.testing.assert_array_equal(got.frames[stream], want.frames[stream])
    assert not end.velocity_mps.any()  # it stops at the leg's end


def test_the_template_flies_a_leg_through_the_pipeline():
    with FlightPipeline(CFG, SPEC, leg_timeout_s=20.0) as pipe:
        took_off = pipe.begin(WIND, 0, MODEL.grid.centres_m[START])
        result = pipe.fly_move(_leg(), CFG.uav.ground_speed_mps)
    assert took_off.energy_pct == 0.0
    assert result.frames == len(_leg())
    np.testing.assert_allclose(result.telemetry.energy_pct, MODEL.cost_table(WIND)[START, NE],
                               rtol=1e-9)
    # vision found what the environment's perception finds on the same move
    np.testing.assert_allclose(result.positions_m, MODEL.perception(0).move(START, NE))


def test_its_options_are_checked_before_it_flies():
    check_backend(SPEC, {"calm": True})
    with pytest.raises(ConfigError, match="calm must be true or false"):
        check_backend(SPEC, {"calm": 1})
    with pytest.raises(ConfigError, match="has no option 'speed'; it takes calm"):
        check_backend(SPEC, {"speed": 3})
    calm = make_backend(SPEC, CFG, wind_level=WIND, calm=True)
    calm.take_off(MODEL.grid.centres_m[START])
    end = calm.fly_leg(_leg(), CFG.uav.ground_speed_mps, (), LEG_TIMEOUT_S)[-1].telemetry
    np.testing.assert_allclose(end.energy_pct, MODEL.cost_table(0.0)[START, NE], rtol=1e-9)
