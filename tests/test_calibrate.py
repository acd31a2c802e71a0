"""Calibration: the least-squares fit recovers a known power model, `windscout calibrate`
flies legs and writes a profile the planner loads, upwind legs cost more than downwind, and
the shipped calibrated profile loads."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from windscout.cli import main as cli_main
from windscout.errors import ConfigError
from windscout.flight.calibrate import (
    CalibrationLeg,
    fit_rotary,
    vehicle_constants,
)
from windscout.flight.quadrotor import paper_quad_params
from windscout.physics.power import RotaryWingParameters, RotaryWingPowerModel
from windscout.physics.vehicle import load_vehicle, vehicle_names

CONSTANTS = vehicle_constants(paper_quad_params())


def _legs(power_of, airspeeds) -> list[CalibrationLeg]:
    return [CalibrationLeg(float(i), 0.0, (0.0, 0.0), float(v), 5.0, 110.0, float(power_of(v)))
            for i, v in enumerate(airspeeds)]


def test_the_fit_recovers_a_known_rotary_model():
    truth = RotaryWingParameters(
        blade_profile_w=70.0, induced_w=150.0, tip_speed_mps=CONSTANTS.tip_speed_mps,
        mean_induced_velocity_mps=CONSTANTS.mean_induced_velocity_mps, fuselage_drag_ratio=0.9,
        air_density_kgm3=CONSTANTS.air_density_kgm3, rotor_solidity=CONSTANTS.rotor_solidity,
        rotor_disc_area_m2=CONSTANTS.rotor_disc_area_m2)
    model = RotaryWingPowerModel(params=truth)
    fit = fit_rotary(_legs(lambda v: model.power_w(np.array([v]))[0],
                           np.linspace(5.0, 32.0, 9)), CONSTANTS)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-9)
    assert fit.blade_profile_w == pytest.approx(70.0, rel=1e-6)
    assert fit.induced_w == pytest.approx(150.0, rel=1e-6)
    assert fit.fuselage_drag_ratio == pytest.approx(0.9, rel=1e-6)
    assert np.abs(fit.residual_pct).max() < 1e-6


def test_the_fit_needs_three_legs():
    with pytest.raises(ConfigError, match="at least 3 legs"):
        fit_rotary(_legs(lambda v: 100.0 + v, [10.0, 20.0]), CONSTANTS)


def _calibrate(monkeypatch, *args: str) -> int:
    monkeypatch.setattr(sys, "argv", ["windscout", "calibrate", *args])
    with pytest.raises(SystemExit) as exit_:
        cli_main()
    return exit_.value.code


def test_calibrate_writes_a_profile_the_planner_loads(tmp_path, monkeypatch, capsys):
    """Two headings (downwind +x, upwind −x) at two levels, 10 m/s, short cruise windows."""
    out, record = tmp_path / "quad.yaml", tmp_path / "fit.json"
    code = _calibrate(monkeypatch, "--backend", "rotorpy", "planar-5x5", "--out", str(out),
                      "--headings", "2", "--levels", "0,1", "--cruise-s", "0.5",
                      "--json", str(record), "--set", "uav.ground_speed_mps=10")
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "flown vs fitted" in printed and "R²" in printed
    profile = load_vehicle(out)
    assert profile.name == "rotorpy-paper-quad" and profile.power.model == "rotary"
    assert profile.cruise_speed_mps == 10.0 and profile.endurance_min is None
    data = json.loads(record.read_text())
    legs = {(leg["heading_deg"], leg["wind_level"]): leg for leg in data["fit"]["legs"]}
    assert len(legs) == 4
    # In the 10 m/s wind toward +x, heading 180 is upwind: it costs more flown energy.
    assert legs[(180.0, 1.0)]["wh_per_km"] > 1.1 * legs[(0.0, 1.0)]["wh_per_km"]
    assert legs[(180.0, 1.0)]["airspeed_mps"] == pytest.approx(20.0, abs=0.05)
    # The profile's energy of a leg is the fit's power over the ground speed.
    east, west = np.array([[1.0, 0.0]]), np.array([[-1.0, 0.0]])
    wind = np.array([[10.0, 0.0]])
    up = profile.energy_wh(west, np.array([1000.0]), wind)[0]
    down = profile.energy_wh(east, np.array([1000.0]), wind)[0]
    assert up > down
    fitted_up = legs[(180.0, 1.0)]["fitted_w"] * 1000.0 / 10.0 / 3600.0
    assert up == pytest.approx(fitted_up, rel=1e-2)  # airspeed of the leg vs the mean wind


@pytest.mark.parametrize("args, message", [
    (("--backend", "grid"), "rotorpy only"),
    (("--levels", "zero"), "--levels"),
    (("--levels", "0,5"), "--levels"),
])
def test_calibrate_refuses_bad_input_in_one_line(tmp_path, monkeypatch, capsys, args, message):
    out = tmp_path / "quad.yaml"
    code = _calibrate(monkeypatch, "planar-5x5", "--out", str(out), *args)
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: ") and message in err and err.count("\n") == 1
    assert not out.exists()


def test_the_shipped_calibrated_profile_loads_and_charges_headwinds_more():
    assert "rotorpy-paper-quad" in vehicle_names()
    profile = load_vehicle("rotorpy-paper-quad")
    assert profile.power.model == "rotary" and profile.cruise_speed_mps == 22.0
    assert "R^2" in profile.source
    wind = np.array([[10.0, 0.0]])
    up = profile.energy_wh(np.array([[-1.0, 0.0]]), np.array([1000.0]), wind)[0]
    down = profile.energy_wh(np.array([[1.0, 0.0]]), np.array([1000.0]), wind)[0]
    assert up > 1.5 * down
    assert 15.0 < profile.endurance_s / 60.0 < 40.0  # calm cruise on the 89.2 Wh battery
