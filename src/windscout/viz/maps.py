"""The one map drawer: the field seen from above, with the saved flights over it.

`draw_map(ax, cfg, layout, wind_level, paths)` draws on a matplotlib `ax` (metres, north up)
the cell grid, the goal balls (filled where the paths' detector labels found them, hollow where
they missed), the charger, the wind arrow with its speed and every path: a line coloured by the
battery left (one 0–100 % scale for all paths) inside an outline of the path's own colour and
line style (planners told apart by both, named in the legend), an arrow on every move for the
direction of flight (evenly spaced ones on long paths), start and end markers and, on 3-D grids,
the altitude (marker size and a label where the altitude changes). Moves over the same segment
(by several paths, or one path more than once, either way) are drawn side by side, not on top
of each other (`segment_offsets`). Every map figure is panels of it: `paths_figure` for
the report, `write_paths_figure` for `compare --png` and `coverage --png`.

The drawer reads what a flight saved (`Rollout.path_m`, `battery_pct`, `labels_m`); it never
flies or trains.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.patheffects import Normal, Stroke

from windscout.config import FULL_BATTERY_PCT, ScenarioConfig
from windscout.files import write_figure, write_png_and_svg
from windscout.physics.frames import level_unit
from windscout.vision import Balls
from windscout.viz._pyplot import pyplot
from windscout.world import Grid, Rollout, goal_layout

BATTERY_CMAP = "plasma"
PLANNER_STYLES = {"rl": "-", "coverage": "--", "lawnmower": ":"}  # line style per policy
PATH_COLOURS = ("black", "tab:green", "deepskyblue", "0.55")  # outline of the n-th path
MAX_DIRECTION_ARROWS = 40  # per path: one per move up to this, then evenly spaced
MAX_ALTITUDE_LABELS = 8  # per path: "75 m" where the altitude changes, evenly spaced beyond
# Moves over one segment drawn side by side: this far apart (cells), all within this band
OFFSET_SPACING_CELLS, OFFSET_BAND_CELLS = 0.14, 0.6
PANEL_WIDTH_IN = 5.2  # of which about 0.9 in goes to the y axis' ticks and label
MARGIN_HEIGHT_IN = 2.1  # above and below a map: figure and panel titles, x axis, legend
LEGEND_COLUMNS = 4  # entries per row of the legend below a map
LEGEND_ROW_IN = 0.2  # below a map, per legend row beyond the first

LabelledPath = tuple[str, Rollout, str]  # (legend label, flight, matplotlib line style)


def battery_scale() -> ScalarMappable:
    """The colour scale of every path: battery left, 0 (empty) to 100 % (full)."""
    return ScalarMappable(Normalize(0.0, FULL_BATTERY_PCT), BATTERY_CMAP)


def goals_found(balls: Balls, labels_m, match_radius_m: float) -> np.ndarray:
    """(n_balls,) bool: a detector label lies within `match_radius_m` of the ball (the label
    matching rule of docs/model.md §3)."""
    labels = np.asarray(labels_m, float).reshape(-1, 2)
    if not len(labels):
        return np.zeros(len(balls.positions_m), bool)
    gaps_m = np.hypot(*(balls.positions_m[:, None, :] - labels[None, :, :]).transpose(2, 0, 1))
    return gaps_m.min(axis=1) <= match_radius_m


def draw_map(ax, cfg: ScenarioConfig, layout: int, wind_level: float,
             paths: Sequence[LabelledPath] = (), labels_m=None,
             legend: bool = True) -> ScalarMappable:
    """Draw the field of `layout` at `wind_level` (w/Wmax) and the `paths` over it on `ax`.

    `paths` are (label, rollout, line style); each rollout must have been flown on this layout
    and wind. Balls are drawn found or missed from the paths' `labels_m` (or from `labels_m`
    when given); with several paths, a ball some of them found is drawn pale. Returns the
    battery colour scale, for a colorbar."""
    grid = Grid.from_config(cfg.world)
    balls = goal_layout(cfg, layout)
    for label, ro, _ in paths:
        if ro.layout != layout or not math.isclose(ro.wind_level, wind_level, abs_tol=1e-9):
            raise ValueError(f"path {label!r} was flown on layout {ro.layout} at wind "
                             f"{ro.wind_level:+g}, not on the map's layout {layout} at wind "
                             f"{wind_level:+g}; draw it on its own map")
    if labels_m is not None:
        share = goals_found(balls, labels_m, cfg.detector.match_radius_m).astype(float)
    elif paths:
        share = np.mean([goals_found(balls, ro.labels_m, cfg.detector.match_radius_m)
                         for _, ro, _ in paths], axis=0)
    else:
        share = None
    _draw_field(ax, cfg, grid, balls, share, wind_level)
    scale = battery_scale()
    for label, ro, _ in paths:
        if len(np.asarray(ro.battery_pct)) != len(ro.path):
            raise ValueError(f"path {label!r} has {len(ro.path)} cells but "
                             f"{len(ro.battery_pct)} battery values; the rollout must record "
                             "battery_pct at every path cell")
    offsets = segment_offsets(grid, [ro.path for _, ro, _ in paths])
    width = _line_width(grid)
    for n, ((label, ro, style), shift) in enumerate(zip(paths, offsets)):
        _draw_path(ax, grid, ro, label, style, scale, shift,
                   PATH_COLOURS[n % len(PATH_COLOURS)], width)
    if grid.shape[2] > 1 and any(len(ro.path) for _, ro, _ in paths):
        for k, alt_m in enumerate(grid.altitudes_m):  # the marker size of each layer
            ax.scatter([], [], s=_layer_size(k, grid), c="0.6", edgecolors="k", linewidths=0.4,
                       label=f"at {alt_m:.0f} m")
    if legend:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=7, ncol=LEGEND_COLUMNS,
                  frameon=False, handlelength=3.2)  # long enough to show a line's style
    return scale


def _draw_field(ax, cfg: ScenarioConfig, grid: Grid, balls: Balls, share: np.ndarray | None,
                wind_level: float) -> None:
    """Grid lines, balls (`share`: the fraction of paths that found each; None: not known),
    charger, wind arrow and the axes in metres."""
    width_m, height_m = grid.size_m
    xs = np.arange(grid.shape[0] + 1) * grid.cell_m[0]
    ys = np.arange(grid.shape[1] + 1) * grid.cell_m[1]
    # one line, NaN between the grid lines: one artist instead of one per grid line
    gx = [v for x in xs for v in (x, x, np.nan)] + [v for _ in ys for v in (0.0, width_m, np.nan)]
    gy = [v for _ in xs for v in (0.0, height_m, np.nan)] + [v for y in ys for v in (y, y, np.nan)]
    ax.plot(gx, gy, color="0.85", lw=0.6, zorder=0)
    size = 30 + 60 * balls.radii_m  # marker area grows with the ball's radius
    # balls and charger above the paths and their start and end markers: they are what a
    # reader looks for
    if share is None:
        kinds = [(np.ones(len(size), bool), {"c": "tab:orange", "edgecolors": "k"}, "ball")]
    else:
        some = "ball, found by some paths"
        kinds = [(share >= 1.0, {"c": "tab:orange", "edgecolors": "k"}, "ball, found"),
                 ((share > 0) & (share < 1), {"c": "navajowhite", "edgecolors": "tab:orange",
                                              "linewidths": 1.5}, some),
                 (share <= 0, {"facecolors": "white", "edgecolors": "tab:orange",
                               "linewidths": 1.5}, "ball, missed")]
    for mask, style, label in kinds:
        if mask.any():
            ax.scatter(*balls.positions_m[mask].T, s=size[mask], zorder=8, label=label,
                       **style)
    if cfg.world.charger is not None:
        c = grid.centre_m(cfg.world.charger)
        ax.scatter([c[0]], [c[1]], marker="s", s=140, facecolors="none", edgecolors="tab:blue",
                   lw=2, zorder=8, label="charger")
    _draw_wind(ax, cfg, wind_level)
    ax.set_xlim(0, width_m)
    ax.set_ylim(0, height_m)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")


def _draw_wind(ax, cfg: ScenarioConfig, wind_level: float) -> None:
    """The wind arrow (length grows with |w/Wmax|) and its speed, in the lower right corner."""
    speed_mps = wind_level * cfg.wind.max_mps
    if abs(speed_mps) <= 1e-9:
        ax.text(0.86, 0.08, "no wind", transform=ax.transAxes, ha="center", fontsize=7,
                zorder=9, bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})
        return
    ux, uy = level_unit(speed_mps, cfg.wind.direction_deg)
    length = 0.12 * min(1.0, abs(wind_level)) + 0.04
    x0, y0 = 0.86 - 0.5 * length * ux, 0.08 - 0.5 * length * uy
    ax.annotate("", xy=(x0 + length * ux, y0 + length * uy), xytext=(x0, y0),
                xycoords="axes fraction", textcoords="axes fraction",
                arrowprops={"arrowstyle": "-|>", "lw": 2, "color": "k"}, zorder=9)
    ax.text(0.86, 0.15, f"wind {abs(speed_mps):.0f} m/s", transform=ax.transAxes, ha="center",
            fontsize=7, zorder=9, bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})


def _layer_size(k, grid: Grid):
    """Marker area of a path cell in altitude layer k: higher flies bigger; smaller on fields
    of many cells, so the markers of neighbouring cells do not cover each other."""
    return (10.0 + 26.0 * np.asarray(k)) * min(1.0, 8.0 / max(grid.shape[:2]))


def segment_offsets(grid: Grid, paths: Sequence[Sequence[int]]) -> list[np.ndarray]:
    """Per path (cell indices), the sideways shift in metres ((n_moves, 2)) of each move, so
    that the moves over one lateral segment — by several paths, or by one path more than
    once, in either direction — lie side by side, OFFSET_SPACING_CELLS apart (closer where
    many share it: all within OFFSET_BAND_CELLS), centred on the segment. A segment flown
    once, and a climb or descent (no lateral move), is not shifted."""
    cell_m = float(min(grid.cell_m))
    lateral = [grid.cells[np.asarray(p, int)][:, :2] if len(p) else np.zeros((0, 2), int)
               for p in paths]

    def key(a, b) -> tuple:
        return tuple(sorted((tuple(a), tuple(b))))

    uses: Counter = Counter()
    for ij in lateral:
        for n in range(len(ij) - 1):
            if (ij[n] != ij[n + 1]).any():
                uses[key(ij[n], ij[n + 1])] += 1
    seen: Counter = Counter()
    out = []
    for ij in lateral:
        shift = np.zeros((max(len(ij) - 1, 0), 2))
        for n in range(len(ij) - 1):
            k = key(ij[n], ij[n + 1])
            total = uses.get(k, 0)
            if total < 2:
                continue
            a, b = (np.asarray(e, float) for e in k)  # one direction per segment, any path
            d = (b - a) * np.asarray(grid.cell_m[:2])
            normal = np.array([-d[1], d[0]]) / np.hypot(*d)
            spacing = min(OFFSET_SPACING_CELLS, OFFSET_BAND_CELLS / (total - 1)) * cell_m
            shift[n] = normal * spacing * (seen[k] - (total - 1) / 2)
            seen[k] += 1
        out.append(shift)
    return out


def _line_width(grid: Grid) -> float:
    """Line width (points) of a path: thinner on fields of many cells, so lines side by side
    stay apart."""
    return float(np.clip(16.0 / max(grid.shape[:2]), 0.9, 2.5))


def _draw_path(ax, grid: Grid, ro: Rollout, label: str, style: str, scale: ScalarMappable,
               shift_m: np.ndarray, colour, width: float) -> None:
    """One flight: battery-coloured moves in the path's outline `colour` (each shifted by its
    row of `shift_m`), direction arrows, start and end, altitudes."""
    cells = np.asarray(ro.path, int)
    battery = np.asarray(ro.battery_pct, float)
    xy = (np.asarray(ro.path_m, float).reshape(-1, 3)[:, :2] if len(ro.path_m)
          else grid.centres_m[cells, :2])
    outline = (Stroke(linewidth=width + 2.4, foreground=colour), Normal())
    ax.plot([], [], color=colour, lw=width + 2.4, ls=style, label=label)  # the legend's key
    if not len(xy):
        return
    if len(xy) > 1:
        segments = np.stack([xy[:-1], xy[1:]], axis=1) + shift_m[:, None, :]
        lc = LineCollection(segments, cmap=scale.get_cmap(), norm=scale.norm, lw=width,
                            linestyles=style, zorder=3, path_effects=outline)
        lc.set_array(battery[1:])  # a move is coloured by the battery left on arriving
        ax.add_collection(lc)
        _draw_directions(ax, segments, battery[1:], scale, colour)
    if grid.shape[2] > 1:
        layers = grid.cells[cells, 2]
        ax.scatter(xy[:, 0], xy[:, 1], s=_layer_size(layers, grid), c=battery,
                   cmap=scale.get_cmap(), norm=scale.norm, edgecolors=colour, linewidths=0.5,
                   zorder=4)
        changed = np.flatnonzero(np.diff(layers, prepend=0))  # where the altitude changes
        labelled: set[tuple] = set()
        for n in changed[:: max(1, math.ceil(len(changed) / MAX_ALTITUDE_LABELS))]:
            where = (int(cells[n]), int(layers[n]))
            if where not in labelled:  # one label per cell and altitude
                labelled.add(where)
                ax.annotate(f"{grid.altitudes_m[layers[n]]:.0f} m", xy[n], xytext=(4, 4),
                            textcoords="offset points", fontsize=6, zorder=8,
                            bbox={"fc": "white", "ec": "none", "alpha": 0.7, "pad": 0.5})
    ax.scatter(*xy[0], marker="^", s=70, c="k", zorder=7,
               label="start" if "start" not in _legend_labels(ax) else None)
    ax.scatter(*xy[-1], marker="X", s=80, c="w", edgecolors=colour, zorder=7,
               label="end" if "end" not in _legend_labels(ax) else None)


def _draw_directions(ax, segments: np.ndarray, battery_pct: np.ndarray,
                     scale: ScalarMappable, colour) -> None:
    """An arrow head at the middle of every lateral move (evenly spaced ones beyond
    MAX_DIRECTION_ARROWS), coloured like the move, edged in the path's colour."""
    d = segments[:, 1] - segments[:, 0]
    moves = np.flatnonzero(np.hypot(*d.T) > 1e-9)  # up/down moves: none
    for n in moves[:: max(1, math.ceil(len(moves) / MAX_DIRECTION_ARROWS))]:
        mid, step = segments[n].mean(axis=0), 0.08 * d[n]
        ax.annotate("", xy=mid + step, xytext=mid - step, zorder=5,
                    arrowprops={"arrowstyle": "-|>", "fc": scale.to_rgba(battery_pct[n]),
                                "ec": colour, "lw": 0.6, "mutation_scale": 14})


def _legend_labels(ax) -> list[str]:
    return ax.get_legend_handles_labels()[1]


def map_figure(panels: Sequence[dict], title: str = ""):
    """A figure of one map per panel, side by side, a battery colorbar for all and `title`
    above. A panel is {cfg, wind, layout, title, paths: [(label, Rollout, line style)]}."""
    plt = pyplot()
    n = max(1, len(panels))
    width_m, height_m = Grid.from_config(panels[0]["cfg"].world).size_m if panels else (1, 1)
    fig, axes = plt.subplots(1, n, squeeze=False, constrained_layout=True,
                             figsize=(PANEL_WIDTH_IN * n + 1.0,  # + the colorbar
                                      (PANEL_WIDTH_IN - 0.9) * height_m / width_m
                                      + MARGIN_HEIGHT_IN))
    scale = battery_scale()
    for ax, panel in zip(axes[0], panels):
        draw_map(ax, panel["cfg"], panel["layout"], panel["wind"], panel.get("paths", ()))
        ax.set_title(panel.get("title", ""), fontsize=9)
    # room for the longest legend below its map, so the figure holds all it draws
    rows = max((math.ceil(len(_legend_labels(ax)) / LEGEND_COLUMNS) for ax in axes[0]), default=1)
    fig.set_size_inches(fig.get_size_inches()[0],
                        fig.get_size_inches()[1] + LEGEND_ROW_IN * max(rows - 1, 0))
    fig.colorbar(scale, ax=axes[0].tolist(), shrink=0.7, label="battery left (%)")
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def paths_figure(panels: Sequence[dict], path: str | Path, title: str, svg: bool = True
                 ) -> list[Path]:
    """The report's path figure: `map_figure(panels, title)` saved as PNG and (with `svg`)
    SVG at `path` (its suffix replaced); returns the paths."""
    fig = map_figure(panels, title)
    # trimmed: a legend of many entries (3-D layers, several paths) may reach below the margin
    out = write_png_and_svg(path, fig, svg=svg)
    pyplot().close(fig)
    return out


def write_paths_figure(path: str | Path, cfg: ScenarioConfig, rollouts: Sequence[Rollout],
                       title: str = "") -> Path:
    """One panel per flight (the `compare` and `coverage --png` figure): the map with its
    path, and the flight's figures in the panel title. Writes a PNG at `path`."""
    panels = [{"cfg": cfg, "wind": ro.wind_level, "layout": ro.layout,
               "paths": [(ro.policy, ro, PLANNER_STYLES.get(ro.policy, "-"))],
               "title": (f"{ro.policy}: {ro.detected_one_battery}/{ro.goals} found on one "
                         f"battery, {ro.energy:.1f} % energy,\n{ro.steps} steps, "
                         f"{ro.flight_time_s:.0f} s, {ro.termination}")}
              for ro in rollouts]
    fig = map_figure(panels, title)
    path = write_figure(path, fig, dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    return path
