"""Figures people would rather look at than read: learning curves with confidence bands,
paths over the map (wind arrow, goals, charger, battery along the path), Q-value and
greedy-policy heatmaps per altitude layer and wind level, and a flight as a GIF.

Every figure is drawn from data a run saved — rows, rollouts (`windscout.world.rollout`),
agents — never by flying or training again."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from scipy import stats  # noqa: E402

from windscout.config import PAPER_WIND_LEVELS, ScenarioConfig  # noqa: E402
from windscout.files import write_figure, write_gif  # noqa: E402
from windscout.viz import draw_field  # noqa: E402
from windscout.world.grid import ACTION_DELTAS, Grid  # noqa: E402
from windscout.world.rollout import Rollout  # noqa: E402


def save(fig, path: Path) -> list[Path]:
    """Save as PNG and SVG; return both paths."""
    out = [write_figure(path.with_suffix(".png"), fig, dpi=110, bbox_inches="tight"),
           write_figure(path.with_suffix(".svg"), fig, bbox_inches="tight")]
    plt.close(fig)
    return out


def mean_band(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over axis 0 with a 95 % t-interval band (rows = seeds)."""
    values = np.asarray(values, float)
    mean = np.nanmean(values, axis=0)
    n = np.sum(np.isfinite(values), axis=0)
    if values.shape[0] < 2:
        return mean, mean, mean
    sem = np.nanstd(values, axis=0, ddof=1) / np.sqrt(np.maximum(n, 1))
    half = stats.t.ppf(0.975, np.maximum(n - 1, 1)) * sem
    return mean, mean - half, mean + half


def curve(ax, episodes: pd.DataFrame, value: str, label: str, window: int = 1,
          colour=None) -> None:
    """Plot `value` per episode (or per `window`-episode block), mean over seeds ± 95 % CI."""
    pivot = episodes.pivot_table(index="seed", columns="episode", values=value)
    data = pivot.to_numpy()
    x = pivot.columns.to_numpy()
    if window > 1:
        n = data.shape[1] // window
        data = data[:, : n * window].reshape(len(data), n, window).sum(axis=2)
        x = x[: n * window].reshape(n, window)[:, 0] + window / 2
    mean, low, high = mean_band(data)
    line, = ax.plot(x, mean, label=f"{label} (n={len(data)})", color=colour)
    ax.fill_between(x, low, high, alpha=0.25, color=line.get_color())


def draw_path(ax, cfg: ScenarioConfig, path: list[int], battery_pct: list[float], label: str,
              style: str = "-", offset: float = 0.0):
    """A path coloured by the battery left along it (`battery_pct`, one value per cell of the
    path, as a rollout records it; one colour scale for every path, the planner told apart by
    line style); returns the line collection."""
    grid = Grid.from_config(cfg.world)
    xy = grid.centres_m[path, :2] + offset
    battery = np.asarray(battery_pct, float)[: len(xy)]
    segments = np.stack([xy[:-1], xy[1:]], axis=1)
    lc = LineCollection(segments, cmap="plasma", norm=plt.Normalize(0, 100), lw=2.5, zorder=3,
                        linestyles=style)
    lc.set_array(battery[1:] if len(battery) > 1 else battery)
    ax.add_collection(lc)
    ax.plot(*xy[0], "k^", ms=8, zorder=5)
    ax.plot(*xy[-1], "kX", ms=8, zorder=5)
    if grid.shape[2] > 1:
        layers = grid.cells[path, 2]
        for (x, y), k in zip(xy, layers):
            if k > 0:
                ax.text(x + 3, y + 3, f"z{k}", fontsize=6, zorder=6)
    ax.plot([], [], color="0.3", lw=2, ls=style, label=label)
    return lc


def path_figure(panels: list[dict], path: Path, title: str) -> list[Path]:
    """One map per panel: {cfg, wind, layout, title, paths: [(label, rollout, line style)]},
    each path and its battery taken from the saved rollout."""
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 5.0),
                             constrained_layout=True, squeeze=False)
    lc = None
    for ax, panel in zip(axes[0], panels):
        draw_field(ax, panel["cfg"], panel["layout"], panel["wind"])
        for n, (label, flight, style) in enumerate(panel["paths"]):
            lc = draw_path(ax, panel["cfg"], flight.path, flight.battery_pct, label, style,
                           offset=4.0 * n)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0, -0.12), ncol=4)
        ax.set_title(panel.get("title", ""), fontsize=9, loc="left")
    if lc is not None:
        fig.colorbar(lc, ax=axes[0].tolist(), shrink=0.7, label="battery (%)")
    fig.suptitle(title, fontsize=11)
    return save(fig, path)


def policy_heatmaps(q_grid: np.ndarray, cfg: ScenarioConfig, path: Path, title: str,
                    wind_levels: Sequence[float] = PAPER_WIND_LEVELS) -> list[Path]:
    """max_a Q and the greedy action per altitude layer (rows) and wind level (columns).

    q_grid is [x, y, z, wind, action] (battery bins folded by max); `wind_levels` names its
    wind columns (w/Wmax)."""
    nx, ny, nz = cfg.world.shape
    n_w = q_grid.shape[3]
    fig, axes = plt.subplots(nz, n_w, figsize=(2.3 * n_w + 1, 2.3 * nz + 0.6),
                             constrained_layout=True, squeeze=False)
    value = q_grid.max(axis=4)
    vmin, vmax = np.percentile(value, 2), np.percentile(value, 98)
    im = None
    for k in range(nz):
        for w in range(n_w):
            ax = axes[k][w]
            im = ax.imshow(value[:, :, k, w].T, origin="lower", cmap="magma", vmin=vmin,
                           vmax=vmax)
            best = q_grid[:, :, k, w].argmax(axis=2)
            for i in range(nx):
                for j in range(ny):
                    a = int(best[i, j])
                    dx, dy, dz = ACTION_DELTAS[a]
                    if dz:
                        ax.text(i, j, "↑" if dz > 0 else "↓", ha="center", va="center",
                                color="c", fontsize=7)
                    else:
                        ax.arrow(i - 0.25 * dx, j - 0.25 * dy, 0.4 * dx, 0.4 * dy,
                                 head_width=0.18, color="c", length_includes_head=True)
            ax.set_xticks([])
            ax.set_yticks([])
            if k == nz - 1:
                ax.set_xlabel(f"w/Wmax {wind_levels[w]:+g}", fontsize=8)
            if w == 0:
                ax.set_ylabel(f"{cfg.world.altitudes_m[k]:.0f} m", fontsize=8)
    fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.6, label="max_a Q")
    fig.suptitle(title, fontsize=10)
    return save(fig, path)


def flight_gif(cfg: ScenarioConfig, flight: Rollout, path: Path, fps: float = 3.0) -> Path:
    """An animated GIF of a saved flight, a frame per move: the map (`draw_field`, balls
    found so far, `draw_path` so far) beside the camera's scene at that cell with the
    detector's boxes. Drawn from the rollout: nothing is flown again."""
    from windscout.vision import draw_detections
    from windscout.world.goals import goal_layout
    from windscout.world.model import SurveyModel

    model = SurveyModel(cfg)
    balls = goal_layout(cfg, flight.layout)
    found = np.concatenate([[0], np.cumsum(flight.detections)]).astype(int)
    fig, (ax, cam) = plt.subplots(1, 2, figsize=(9.6, 4.8), dpi=80)  # one figure, redrawn
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.92, wspace=0.1)
    frames = []
    for n in range(min(2, len(flight.path)), len(flight.path) + 1):
        ax.clear()
        cam.clear()
        draw_field(ax, cfg, flight.layout, flight.wind_level,
                   labels_m=np.asarray(flight.labels_m, float)[: found[n - 1]])
        draw_path(ax, cfg, flight.path[:n], flight.battery_pct[:n], flight.policy)
        pose = np.asarray(flight.path_m[n - 1], float)
        frame = model.renderer.render(pose, balls)
        cam.imshow(draw_detections(frame.scene, model.detector.detect(frame.segmentation, pose)))
        cam.set_axis_off()
        cam.set_title(f"move {n - 1}: battery {flight.battery_pct[n - 1]:.0f} %", fontsize=9)
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    plt.close(fig)
    frames += [frames[-1]] * int(2 * fps)  # hold the last frame
    return write_gif(path, frames, fps)
