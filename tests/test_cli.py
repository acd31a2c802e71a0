"""The first CLI: scenarios, show, render, demo."""

from __future__ import annotations

import subprocess

import imageio.v3 as iio
import yaml

from tests.cli_run import cli


def _cli(*args: str) -> subprocess.CompletedProcess:
    return cli(*args)


def test_scenarios_lists_every_preset_with_its_size():
    out = _cli("scenarios").stdout
    for name, grid in (("planar-5x5", "5x5x1"), ("sparse-charging", "10x8x1"),
                       ("altitude-3d", "5x5x3"), ("exploration-630", "21x21x5")):
        assert name in out and grid in out


def test_show_prints_the_resolved_config_with_overrides():
    result = _cli("show", "planar-5x5", "--set", "world.start=[2,2,0]", "--set", "wind.level=0.5")
    assert result.returncode == 0, result.stderr
    data = yaml.safe_load(result.stdout)
    assert data["world"]["start"] == [2, 2, 0] and data["wind"]["level"] == 0.5
    assert data["reward"]["detection"] == 50.0  # defaults are filled in
    assert yaml.safe_load(_cli("show", "planar-5x5").stdout)["world"]["start"] == [0, 0, 0]


def test_render_writes_the_map_and_three_streams(tmp_path):
    result = _cli("render", "altitude-3d", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert "map.png" in names and len(names) >= 3
    assert "camera_0_0_0.png" in names and any(n.endswith("_2.png") for n in names)
    image = iio.imread(tmp_path / "map.png")
    assert image.ndim == 3 and image.std() > 10


def test_demo_flies_and_writes_png_and_gif(tmp_path):
    result = _cli("demo", "--out", str(tmp_path), "--steps", "5")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "flight.png").exists() and (tmp_path / "flight.gif").exists()
    assert len(iio.imread(tmp_path / "flight.gif")) >= 2


def test_help_teaches():
    out = _cli("--help").stdout
    for command in ("scenarios", "show", "render", "demo"):
        assert command in out


def test_render_gif_flies_a_greedy_plan(tmp_path):
    result = _cli("render", "planar-5x5", "--out", str(tmp_path), "--gif", "--episodes", "60")
    assert result.returncode == 0, result.stderr
    frames = iio.imread(tmp_path / "flight.gif")
    assert len(frames) >= 5 and frames.shape[-1] in (3, 4)
