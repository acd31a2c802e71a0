"""The map drawer and the figures built on it: paths coloured by the battery the rollout
recorded (never re-flown), balls found and missed from its labels, the charger, 3-D altitudes,
empty paths; figures written as PNG with no title on top of another; agents import no viz."""

from __future__ import annotations

import ast
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from windscout.config import load_scenario  # noqa: E402
from windscout.planners.coverage import fly_coverage  # noqa: E402
from windscout.viz import (  # noqa: E402
    draw_map,
    goals_found,
    map_figure,
    paths_figure,
    write_learning_curve,
    write_paths_figure,
)
from windscout.world.goals import goal_layout  # noqa: E402
from windscout.world.grid import Grid  # noqa: E402
from windscout.world.rollout import Rollout  # noqa: E402

SRC = Path(__file__).resolve().parents[1] / "src" / "windscout"
PNG = b"\x89PNG\r\n\x1a\n"
# scenario, wind level, coverage layer: planar, 3-D (the sweep climbs to 75 m), charger
FLIGHTS = {"planar-5x5": (1.0, 0), "altitude-3d": (0.5, 1), "sparse-charging": (-1.0, 0)}


@pytest.fixture(scope="module")
def flights():
    """name -> (cfg, coverage rollout) for each scenario of FLIGHTS."""
    out = {}
    for name, (wind, layer) in FLIGHTS.items():
        cfg = load_scenario(name)
        out[name] = cfg, fly_coverage(cfg, wind, 0, layer=layer)
    return out


@pytest.fixture
def ax():
    fig, ax = plt.subplots()
    yield ax
    plt.close(fig)


def _path_lines(ax) -> list[LineCollection]:
    return [c for c in ax.collections if isinstance(c, LineCollection)]


def _labelled(ax, label: str):
    return [c for c in ax.collections if c.get_label() == label]


@pytest.mark.parametrize("name", list(FLIGHTS))
def test_path_colours_are_the_rollouts_battery(flights, ax, name):
    cfg, ro = flights[name]
    draw_map(ax, cfg, ro.layout, ro.wind_level, [("sweep", ro, "--")])
    (lc,) = _path_lines(ax)
    np.testing.assert_array_equal(lc.get_array(), np.asarray(ro.battery_pct[1:]))
    assert (lc.norm.vmin, lc.norm.vmax) == (0.0, 100.0)  # one scale for every path
    xy = np.asarray(ro.path_m)[:, :2]
    np.testing.assert_allclose([s[0] for s in lc.get_segments()], xy[:-1])
    np.testing.assert_allclose([s[-1] for s in lc.get_segments()], xy[1:])
    assert "sweep" in ax.get_legend_handles_labels()[1]
    assert {"start", "end"} <= set(ax.get_legend_handles_labels()[1])


@settings(max_examples=15, deadline=None)
@given(moves=st.lists(st.integers(0, 7), max_size=12),
       drops=st.lists(st.floats(0, 9), min_size=12, max_size=12))
def test_any_recorded_battery_is_drawn_as_recorded(moves, drops):
    """A battery no flight could give (random drops) is drawn as is: the drawer never flies."""
    cfg = load_scenario("planar-5x5")
    grid = Grid.from_config(cfg.world)
    path = [grid.index(tuple(cfg.world.start))]
    for a in moves:
        if grid.next_cell[path[-1], a] >= 0:
            path.append(int(grid.next_cell[path[-1], a]))
    battery = list(100.0 - np.cumsum([0.0] + drops[: len(path) - 1]))
    ro = Rollout(policy="rl", wind_level=0.0, layout=0, path=path,
                 path_m=grid.centres_m[path].tolist(), battery_pct=battery)
    fig, ax = plt.subplots()
    try:
        draw_map(ax, cfg, 0, 0.0, [("rl", ro, "-")])
        lines = _path_lines(ax)
        if len(path) > 1:
            np.testing.assert_array_equal(lines[0].get_array(), battery[1:])
        else:
            assert not lines
    finally:
        plt.close(fig)


def _there_and_back(cfg):
    """A planar-5x5 flight east along the bottom row and back the same way."""
    grid = Grid.from_config(cfg.world)
    row = [grid.index((i, 0, 0)) for i in range(4)]
    path = row + row[-2::-1]
    return grid, Rollout(policy="rl", wind_level=0.0, layout=0, path=path,
                         path_m=grid.centres_m[path].tolist(),
                         battery_pct=list(np.linspace(100, 60, len(path))))


def test_moves_over_one_segment_are_drawn_side_by_side(ax):
    """The issue's "readable when several paths overlap": two planners flying the same
    segment, and one planner flying it twice, draw parallel lines, not one line."""
    from windscout.viz.maps import OFFSET_SPACING_CELLS

    cfg = load_scenario("planar-5x5")
    grid, ro = _there_and_back(cfg)
    draw_map(ax, cfg, 0, 0.0, [("rl", ro, "-"), ("sweep", ro, "--")])
    drawn = np.concatenate([np.asarray(lc.get_segments()) for lc in _path_lines(ax)])
    lines = {}  # each segment's drawn copies by their sideways position (y: the row runs east)
    for seg in drawn:
        lines.setdefault(tuple(np.round(sorted(seg[:, 0]), 6)), []).append(seg[0, 1])
    assert len(lines) == 3 and all(len(ys) == 4 for ys in lines.values())  # 2 paths x 2 ways
    gap_m = OFFSET_SPACING_CELLS * min(grid.cell_m)
    for ys in lines.values():  # four parallel lines one spacing apart, centred on the row
        np.testing.assert_allclose(np.diff(sorted(ys)), gap_m)
        assert np.mean(ys) == pytest.approx(grid.centres_m[0, 1])


def test_every_move_of_a_short_path_has_a_direction_arrow(ax):
    cfg = load_scenario("planar-5x5")
    _, ro = _there_and_back(cfg)
    draw_map(ax, cfg, 0, 0.0, [("rl", ro, "-")])
    arrows = [t for t in ax.texts if getattr(t, "arrow_patch", None) is not None
              and t.get_text() == ""]
    heads = [np.asarray(a.xy) - np.asarray(a.xyann) for a in arrows]  # tip minus tail
    assert len(heads) == len(ro.path) - 1
    east = len(ro.path) // 2
    assert all(h[0] > 0 for h in heads[:east]) and all(h[0] < 0 for h in heads[east:])


@pytest.mark.parametrize("name", list(FLIGHTS))
def test_balls_found_and_missed_follow_the_labels(flights, ax, name):
    cfg, ro = flights[name]
    balls = goal_layout(cfg, ro.layout)
    found = goals_found(balls, ro.labels_m, cfg.detector.match_radius_m)
    assert found.sum() == ro.detected  # the sweep's labels are the balls it found
    draw_map(ax, cfg, ro.layout, ro.wind_level, [("sweep", ro, "--")])
    for label, mask in (("ball, found", found), ("ball, missed", ~found)):
        drawn = np.concatenate([c.get_offsets() for c in _labelled(ax, label)] or [[]])
        np.testing.assert_allclose(np.asarray(drawn).reshape(-1, 2), balls.positions_m[mask])


@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_a_ball_is_found_when_a_label_lies_within_the_match_radius(data):
    cfg = load_scenario("altitude-3d")
    balls = goal_layout(cfg, 0)
    r = cfg.detector.match_radius_m
    chosen = data.draw(st.lists(st.booleans(), min_size=len(balls.positions_m),
                                max_size=len(balls.positions_m)))
    angles = data.draw(st.lists(st.floats(0, 2 * np.pi), min_size=len(chosen),
                                max_size=len(chosen)))
    gaps = data.draw(st.lists(st.floats(0, 0.99 * r), min_size=len(chosen),
                              max_size=len(chosen)))
    labels = [p + g * np.array([np.cos(a), np.sin(a)])
              for p, c, a, g in zip(balls.positions_m, chosen, angles, gaps) if c]
    np.testing.assert_array_equal(goals_found(balls, labels, r), chosen)


def test_two_paths_mark_balls_only_some_found(flights, ax):
    cfg, ro = flights["planar-5x5"]
    nothing = Rollout(policy="rl", wind_level=ro.wind_level, layout=ro.layout,
                      path=ro.path[:1], path_m=ro.path_m[:1], battery_pct=ro.battery_pct[:1])
    draw_map(ax, cfg, ro.layout, ro.wind_level, [("sweep", ro, "--"), ("rl", nothing, "-")])
    assert sum(len(c.get_offsets()) for c in _labelled(ax, "ball, found by some paths")) \
        == ro.detected
    assert not _labelled(ax, "ball, found")


def test_3d_paths_show_their_altitude(flights, ax):
    cfg, ro = flights["altitude-3d"]
    draw_map(ax, cfg, ro.layout, ro.wind_level, [("sweep", ro, "--")])
    layers = np.asarray(Grid.from_config(cfg.world).cells[ro.path, 2])
    assert layers.max() == 1  # the fixture climbs to 75 m
    sized = [c for c in ax.collections
             if not isinstance(c, LineCollection) and len(c.get_sizes()) == len(ro.path)]
    assert len(sized) == 1 and np.all(np.diff(sized[0].get_sizes()[np.argsort(layers)]) >= 0)
    assert "75 m" in [t.get_text() for t in ax.texts]
    assert {"at 30 m", "at 75 m", "at 120 m"} <= set(ax.get_legend_handles_labels()[1])


def test_the_charger_is_drawn_at_its_cell(flights, ax):
    cfg, ro = flights["sparse-charging"]
    draw_map(ax, cfg, ro.layout, ro.wind_level, [("sweep", ro, "--")])
    (charger,) = _labelled(ax, "charger")
    centre = Grid.from_config(cfg.world).centre_m(cfg.world.charger)[:2]
    np.testing.assert_allclose(charger.get_offsets(), [centre])


def test_the_wind_arrow_gives_its_speed(flights, ax):
    cfg, ro = flights["sparse-charging"]
    draw_map(ax, cfg, ro.layout, ro.wind_level)
    assert f"wind {cfg.wind.max_mps:.0f} m/s" in [t.get_text() for t in ax.texts]


def test_an_empty_path_draws_the_field_only(ax):
    cfg = load_scenario("altitude-3d")
    draw_map(ax, cfg, 0, 0.0, [("rl", Rollout(policy="rl", wind_level=0.0, layout=0), "-")])
    assert not _path_lines(ax)
    labels = ax.get_legend_handles_labels()[1]
    assert "rl" in labels and "start" not in labels and "ball, missed" in labels


def test_bad_paths_get_a_clear_error(flights, ax):
    cfg, ro = flights["planar-5x5"]
    short = Rollout(policy="rl", wind_level=ro.wind_level, layout=0, path=ro.path,
                    path_m=ro.path_m, battery_pct=ro.battery_pct[:-1])
    with pytest.raises(ValueError, match="battery_pct"):
        draw_map(ax, cfg, 0, ro.wind_level, [("rl", short, "-")])
    with pytest.raises(ValueError, match="layout 1"):
        draw_map(ax, cfg, 1, ro.wind_level, [("sweep", ro, "-")])


def test_figures_write_png_files(flights, tmp_path):
    cfg, ro = flights["planar-5x5"]
    path = write_paths_figure(tmp_path / "cmp.png", cfg, [ro, ro], "compare")
    assert path.read_bytes()[:8] == PNG
    panels = [{"cfg": c, "wind": r.wind_level, "layout": r.layout, "title": name,
               "paths": [("sweep", r, "--")]} for name, (c, r) in flights.items()]
    written = paths_figure(panels, tmp_path / "report" / "paths", "paths")
    assert [p.suffix for p in written] == [".png", ".svg"]
    assert written[0].read_bytes()[:8] == PNG and written[1].stat().st_size > 0
    records = pd.DataFrame({"episode": range(40), "return": np.linspace(-50, 80, 40),
                            "detected": [4] * 40, "goals": [4] * 40,
                            "epsilon": np.linspace(0.5, 0.1, 40), "phase": [1] * 20 + [2] * 20})
    assert write_learning_curve(tmp_path / "curve.png", records, "q").read_bytes()[:8] == PNG


@pytest.mark.parametrize("legend_below", [False, True])
def test_one_rendering_gives_the_png_savefig_trims_to(tmp_path, legend_below):
    """`write_png_and_svg` cuts its one rendering to the tight box; savefig with
    bbox_inches="tight" renders again: the same size to the pixel, the same ink at the same
    place (savefig renders at a sub-pixel shift, so anti-aliased edges differ). A legend
    placed below the canvas is only in savefig's own trimming, which is then used."""
    from PIL import Image

    from windscout.files import write_png_and_svg

    def figure():
        fig, ax = plt.subplots(figsize=(4, 3), constrained_layout=True)
        ax.plot([0, 1, 2], [1, 0, 2], label="a path")
        ax.set_title("a title")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.4 if legend_below else 1.0))
        return fig

    fig = figure()
    png, svg = write_png_and_svg(tmp_path / "one", fig)
    assert svg.suffix == ".svg" and svg.read_text().lstrip().startswith("<?xml")
    reference = figure()
    reference.savefig(tmp_path / "ref.png", dpi=110, bbox_inches="tight")
    ours = np.asarray(Image.open(png).convert("RGB"), float)
    ref = np.asarray(Image.open(tmp_path / "ref.png").convert("RGB"), float)
    assert ours.shape == ref.shape

    def ink(image):  # where something is drawn, and its bounding box
        dark = image.mean(axis=2) < 128
        rows, cols = np.flatnonzero(dark.any(axis=1)), np.flatnonzero(dark.any(axis=0))
        return dark.mean(), np.array([rows[0], rows[-1], cols[0], cols[-1]])

    (share, box), (ref_share, ref_box) = ink(ours), ink(ref)
    assert abs(share - ref_share) < 0.1 * ref_share
    assert np.abs(box - ref_box).max() <= 1
    assert write_png_and_svg(tmp_path / "png-only", figure(), svg=False) == [
        tmp_path / "png-only.png"]
    assert not (tmp_path / "png-only.svg").exists()


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


@pytest.mark.parametrize("names", [["planar-5x5", "planar-5x5"], ["altitude-3d"],
                                   ["sparse-charging", "sparse-charging"]])
def test_no_title_overlaps_another_title_the_legend_or_the_colorbar(flights, names):
    panels = [{"cfg": flights[n][0], "wind": flights[n][1].wind_level, "layout": 0,
               "title": f"{n}: a panel title\nof two lines", "paths": [("sweep", flights[n][1],
                                                                        "--")]}
              for n in names]
    fig = map_figure(panels, "A figure title, long enough to reach across the panels below")
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        maps = [ax for ax in fig.axes if ax.get_title()]
        (colorbar,) = [ax for ax in fig.axes if ax not in maps]
        titles = [fig._suptitle] + [ax.title for ax in maps]
        boxes = [t.get_window_extent(renderer) for t in titles]
        others = ([ax.get_legend().get_window_extent(renderer) for ax in maps]
                  + [colorbar.get_tightbbox(renderer)]
                  + [ax.get_window_extent(renderer) for ax in maps])
        inside = fig.bbox
        for n, box in enumerate(boxes):
            assert inside.x0 <= box.x0 and box.x1 <= inside.x1 and box.y1 <= inside.y1
            assert not any(_overlap(box, b) for b in boxes[n + 1:] + others)
    finally:
        plt.close(fig)


def test_agents_import_nothing_from_viz():
    """viz sits below agents (ARCHITECTURE): agents must not import it."""
    assert not (SRC / "agents" / "plots.py").exists()
    for source in (SRC / "agents").rglob("*.py"):
        for node in ast.walk(ast.parse(source.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [f"{node.module}." + a.name for a in node.names]
                     if isinstance(node, ast.ImportFrom) and node.module else [])
            assert not [n for n in names if n.startswith("windscout.viz")], source
