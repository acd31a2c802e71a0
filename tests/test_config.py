"""Configs: presets, dotted overrides, and a clear one-line error for every bad input."""

from __future__ import annotations

import subprocess

import pytest

from tests.cli_run import cli
from windscout import ConfigError, load_scenario, preset_names
from windscout.config import scenario_to_yaml

PRESETS = ["altitude-3d", "exploration-630", "planar-5x5", "sparse-charging"]


def test_the_four_paper_presets_ship():
    assert preset_names() == PRESETS


def test_paper_sizes():
    # SPEC §1: 25 cells · 5 winds · 8 actions = 1000; 2205 states · 5 · 10 = 110 250
    planar = load_scenario("planar-5x5")
    assert planar.world.n_cells * 5 * 8 == 1000
    big = load_scenario("exploration-630")
    assert big.world.n_cells == 2205 and big.world.n_cells * 5 * 10 == 110_250
    assert big.goals.count == 10 and big.goals.relocate_every == 100
    assert load_scenario("altitude-3d").world.shape == (5, 5, 3)
    assert load_scenario("sparse-charging").world.charger is not None


def test_dotted_overrides():
    cfg = load_scenario("planar-5x5", {"world.start": [2, 2, 0], "reward.detection": 10})
    assert cfg.world.start == (2, 2, 0) and cfg.reward.detection == 10


def test_show_yaml_round_trips(tmp_path):
    for name in PRESETS:
        cfg = load_scenario(name)
        path = tmp_path / f"{name}.yaml"
        path.write_text(scenario_to_yaml(cfg))
        assert load_scenario(path) == cfg


BAD = [
    ({"world.start": [9, 0, 0]}, "world.*start.*outside the grid.*allowed i in 0..4"),
    ({"goals.layout": "random", "goals.count": 26, "goals.cells": None},
     "goals.count 26 is more than the 25 cells"),
    ({"world.size_cells": [-5, 5]}, "size_cells.*at least 1 cell"),
    ({"world.strat": [0, 0, 0]}, "unknown override key 'world.strat'.*known: size_cells"),
    ({"world.cell_m": "big"}, "world.cell_m"),
    ({"wind.kind": "hurricane"}, "wind.kind.*'constant', 'shear', 'gridded' or 'gusts'"),
    ({"detector.min_area_px": 0}, "min_area_px.*at least 1"),
    ({"world.altitudes_m": [60, 30]}, "altitudes must rise"),
]


@pytest.mark.parametrize(("overrides", "pattern"), BAD)
def test_bad_values_get_a_clear_error(overrides, pattern):
    with pytest.raises(ConfigError, match=pattern):
        load_scenario("planar-5x5", overrides)


def test_unknown_scenario():
    with pytest.raises(ConfigError, match="unknown scenario 'nowhere'; presets: altitude-3d"):
        load_scenario("nowhere")


def test_malformed_yaml(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("world:\n  size_cells: [5, 5\n")
    with pytest.raises(ConfigError, match="malformed YAML at line"):
        load_scenario(path)


def test_wrong_typed_yaml(tmp_path):
    path = tmp_path / "typed.yaml"
    path.write_text("world:\n  size_cells: five\n")
    with pytest.raises(ConfigError, match="world.size_cells"):
        load_scenario(path)
    path.write_text("- just\n- a list\n")
    with pytest.raises(ConfigError, match="top level must be a mapping"):
        load_scenario(path)


def test_unknown_field_in_yaml(tmp_path):
    path = tmp_path / "extra.yaml"
    path.write_text("world:\n  colour: blue\n")
    with pytest.raises(ConfigError, match="world.colour: unknown field"):
        load_scenario(path)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return cli(*args)


@pytest.mark.parametrize("args", [
    ["show", "nowhere"],
    ["show", "planar-5x5", "--set", "world.start=[9,0,0]"],
    ["show", "planar-5x5", "--set", "goals.cells=[[0,0],[0,0]]"],
    ["show", "planar-5x5", "--set", "world.size_cells=[-1,5]"],
    ["show", "planar-5x5", "--set", "world.nope=1"],
    ["show", "planar-5x5", "--set", "novalue"],
    ["render", "planar-5x5", "--set", "power.drag_file=/nonexistent.csv"],
    ["render", "planar-5x5", "--wind", "nan"],
    ["demo", "--wind", "50"],
    ["render", "planar-5x5", "--out", "/proc/windscout-cannot-write-here"],
    ["show", "planar-5x5", "--set", "wind.levels=[0, 5000]"],
])
def test_cli_bad_input_exits_2_with_one_line(args):
    result = _cli(*args)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert result.stderr.startswith("error:")


def test_cli_drag_file_missing_column(tmp_path):
    drag = tmp_path / "drag.csv"
    drag.write_text("angle_deg,speed,cd\n0,12,0.1\n")
    result = _cli("render", "planar-5x5", "--out", str(tmp_path), "--set",
                  f"power.drag_file={drag}")
    assert result.returncode == 2 and "missing column(s) airspeed_mps" in result.stderr


def test_cli_malformed_yaml(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("world: [\n")
    result = _cli("show", str(path))
    assert result.returncode == 2 and "malformed YAML" in result.stderr


def test_written_files_get_the_usual_permissions(tmp_path):
    import os
    import stat

    from windscout.files import write_text

    old = os.umask(0o022)
    try:
        path = write_text(tmp_path / "a.txt", "hello")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644 and path.read_text() == "hello"
