"""Figures people would rather look at than read: learning curves with confidence bands,
Q-value and greedy-policy heatmaps per altitude layer and wind level. Maps and flight GIFs
are `windscout.viz`'s (`paths_figure`, `flight_gif`).

Every figure is drawn from data a run saved — rows, rollouts (`windscout.world.rollout`),
agents — never by flying or training again."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from windscout.config import PAPER_WIND_LEVELS, ScenarioConfig
from windscout.experiments.stats import MIN_UNITS
from windscout.files import write_png_and_svg
from windscout.world.grid import ACTION_DELTAS


def pyplot():
    """`viz`'s pyplot (Agg), imported when a figure is drawn: `reproduce` reads `REUSE`,
    `EXTRAS` and the stamp here, and queues its cells, before matplotlib loads."""
    from windscout.viz import pyplot as agg_pyplot

    return agg_pyplot()

# Reuse of figures already drawn: `reproduce` turns it on when the figures folder was drawn
# from exactly these cells by exactly this code (its stamp, `figures_stamp`), so a re-run
# over finished cells does not spend its time drawing the same pixels again.
REUSE = {"on": False}
# The full report's figure files: a PNG each, an SVG beside it (for print and zooming) and
# the flight GIF; `reproduce --quick` draws the PNGs only (a quick run is indicative; its
# time goes to the claims: an SVG costs a second rendering of its figure, the GIF one
# rendering per move).
EXTRAS = {"on": True}


def figure_files(path: Path) -> list[Path]:
    """The files `save` writes for the figure `path` (suffix replaced): see `EXTRAS`."""
    return [path.with_suffix(".png")] + ([path.with_suffix(".svg")] if EXTRAS["on"] else [])


def reusable(*paths: Path) -> bool:
    """Whether the figure files `paths` may be reused as they are (see `REUSE`)."""
    return REUSE["on"] and all(Path(p).is_file() for p in paths)


def figures_stamp(cell_ids: list[str]) -> str:
    """A hash of what the figures are drawn from: the cells (their ids hash their specs,
    scenarios and the windscout version) and the source of the analyses and of the maps."""
    import hashlib
    from importlib import resources

    h = hashlib.sha256("\n".join(sorted(cell_ids)).encode())
    for package in ("windscout.experiments", "windscout.experiments.analyses", "windscout.viz"):
        for f in sorted(resources.files(package).iterdir(), key=lambda f: f.name):
            if f.name.endswith(".py"):
                h.update(f.read_bytes())
    return h.hexdigest()


def paths(panels, path: Path, title: str) -> list[Path]:
    """`viz.paths_figure`, reusing the files where allowed (`REUSE`)."""
    from windscout.viz import paths_figure

    files = figure_files(path)
    if reusable(*files):
        return files
    return paths_figure(panels, path, title, svg=EXTRAS["on"])


def save(fig, path: Path) -> list[Path]:
    """Save as PNG and SVG (`figure_files`); return the paths (reused where allowed,
    `REUSE`)."""
    files = figure_files(path)
    if reusable(*files):
        pyplot().close(fig)
        return files
    out = write_png_and_svg(path, fig, svg=EXTRAS["on"])
    pyplot().close(fig)
    return out


def mean_band(values: np.ndarray, bounds: tuple[float, float] | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over axis 0 with a 95 % t-interval band (rows = seeds), clipped to the possible
    range `bounds`; no band (low = high = mean) below `stats.MIN_UNITS` seeds."""
    values = np.asarray(values, float)
    mean = np.nanmean(values, axis=0)
    n = np.sum(np.isfinite(values), axis=0)
    if values.shape[0] < MIN_UNITS:
        return mean, mean, mean
    from scipy.special import stdtrit  # the t quantile (scipy.stats.t.ppf), lighter import

    sem = np.nanstd(values, axis=0, ddof=1) / np.sqrt(np.maximum(n, 1))
    half = stdtrit(np.maximum(n - 1, 1), 0.975) * sem
    low, high = mean - half, mean + half
    if bounds is not None:
        low, high = np.clip(low, *bounds), np.clip(high, *bounds)
    return mean, low, high


def curve(ax, episodes: pd.DataFrame, value: str, label: str, window: int = 1,
          colour=None, bounds: tuple[float, float] | None = None) -> None:
    """Plot `value` per episode (or per `window`-episode block), mean over seeds ± 95 % CI
    (clipped to `bounds`, none below 3 seeds)."""
    pivot = episodes.pivot_table(index="seed", columns="episode", values=value)
    data = pivot.to_numpy()
    x = pivot.columns.to_numpy()
    if window > 1:
        n = data.shape[1] // window
        data = data[:, : n * window].reshape(len(data), n, window).sum(axis=2)
        x = x[: n * window].reshape(n, window)[:, 0] + window / 2
    mean, low, high = mean_band(data, bounds)
    line, = ax.plot(x, mean, label=f"{label} (n={len(data)})", color=colour)
    ax.fill_between(x, low, high, alpha=0.25, color=line.get_color())


def policy_heatmaps(q_grid: np.ndarray, cfg: ScenarioConfig, path: Path, title: str,
                    wind_levels: Sequence[float] = PAPER_WIND_LEVELS) -> list[Path]:
    """max_a Q and the greedy action per altitude layer (rows) and wind level (columns).

    q_grid is [x, y, z, wind, action] (battery bins folded by max); `wind_levels` names its
    wind columns (w/Wmax)."""
    files = figure_files(path)
    if reusable(*files):  # not even laid out: hundreds of arrows
        return files
    nx, ny, nz = cfg.world.shape
    n_w = q_grid.shape[3]
    fig, axes = pyplot().subplots(nz, n_w, figsize=(2.3 * n_w + 1, 2.3 * nz + 0.6),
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
            d = np.asarray(ACTION_DELTAS)[best]  # (nx, ny, 3): the greedy move per cell
            i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
            lateral = d[..., 2] == 0
            # one arrow artist for every lateral move (0.4 cell long, centred on the cell)
            ax.quiver(i[lateral], j[lateral], d[..., 0][lateral], d[..., 1][lateral],
                      color="c", angles="xy", scale_units="xy", scale=2.5, pivot="middle",
                      width=0.012, headwidth=4, headlength=4, headaxislength=3.5)
            for x, y, dz in zip(i[~lateral], j[~lateral], d[..., 2][~lateral]):
                ax.text(x, y, "↑" if dz > 0 else "↓", ha="center", va="center", color="c",
                        fontsize=7)
            ax.set_xticks([])
            ax.set_yticks([])
            if k == nz - 1:
                ax.set_xlabel(f"w/Wmax {wind_levels[w]:+g}", fontsize=8)
            if w == 0:
                ax.set_ylabel(f"{cfg.world.altitudes_m[k]:.0f} m", fontsize=8)
    fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.6, label="max_a Q")
    # wrapped to the figure's width (about 12 characters an inch at 10 pt): a title wider
    # than a one-column figure would be cut
    fig.suptitle(textwrap.fill(title, int(12 * fig.get_size_inches()[0])), fontsize=10)
    return save(fig, path)
