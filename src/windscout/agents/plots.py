"""Pictures of training and flights: the learning curve, and planned paths over the map."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from windscout.config import ScenarioConfig
from windscout.files import write_figure
from windscout.viz import draw_field
from windscout.world.grid import Grid
from windscout.world.rollout import Rollout


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_learning_curve(path: str | Path, records: pd.DataFrame, title: str = "") -> Path:
    """Return per episode (and its moving average), objects found and ε; the start of
    phase 2 marked."""
    plt = _pyplot()
    fig, (ax_r, ax_d) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True,
                                     constrained_layout=True)
    n = len(records)
    if n:
        ep = records["episode"].to_numpy()
        ret = records["return"].to_numpy(float)
        window = max(1, n // 50)
        smooth = pd.Series(ret).rolling(window, min_periods=1).mean().to_numpy()
        ax_r.plot(ep, ret, color="0.75", lw=0.6, label="return")
        ax_r.plot(ep, smooth, color="C0", lw=1.6, label=f"mean of {window}")
        det = pd.Series(records["detected"].to_numpy(float)).rolling(
            window, min_periods=1).mean()
        ax_d.plot(ep, det, color="C2", lw=1.4, label="objects found")
        if "goals" in records:
            ax_d.axhline(float(records["goals"].max()), color="C2", ls=":", lw=1,
                         label="goals")
        ax_e = ax_d.twinx()
        ax_e.plot(ep, records["epsilon"].to_numpy(float), color="C3", lw=1, label="ε")
        ax_e.set_ylabel("ε", color="C3")
        ax_e.set_ylim(0, 1.05)
        if "phase" in records and (records["phase"] == 2).any() and (records["phase"] == 1).any():
            first2 = int(records.loc[records["phase"] == 2, "episode"].iloc[0])
            for ax in (ax_r, ax_d):
                ax.axvline(first2, color="0.4", ls="--", lw=1)
            ax_r.text(first2, ax_r.get_ylim()[1], " phase 2", va="top", fontsize=8)
        ax_r.legend(loc="lower right", fontsize=8)
        ax_d.legend(loc="upper left", fontsize=8)
    ax_r.set_ylabel("return")
    ax_d.set_ylabel("objects found")
    ax_d.set_xlabel("episode")
    ax_r.set_title(title or "learning curve")
    path = write_figure(path, fig, dpi=110)
    plt.close(fig)
    return path




def write_paths_figure(path: str | Path, cfg: ScenarioConfig, rollouts: list[Rollout],
                       title: str = "") -> Path:
    """One panel per flight: the grid, the balls, the charger, the path flown (start and end
    marked) and the wind arrow, with the flight's figures in the panel title."""
    plt = _pyplot()
    grid = Grid.from_config(cfg.world)
    width_m, height_m = grid.size_m
    n = max(1, len(rollouts))
    aspect = 1.15 * height_m / width_m  # the panel's height over width, wind band included
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5.2 * aspect + 1.6), constrained_layout=True,
                             squeeze=False)
    colours = {"rl": "C0", "coverage": "C1", "lawnmower": "C1"}
    for ax, ro in zip(axes[0], rollouts):
        draw_field(ax, cfg, ro.layout, ro.wind_level, labels_m=ro.labels_m)
        xy = np.asarray(ro.path_m, float).reshape(-1, 3)
        colour = colours.get(ro.policy, "C0")
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.8, alpha=0.85, zorder=2,
                    label=f"{ro.policy} path")
            ax.scatter(xy[:1, 0], xy[:1, 1], marker="o", s=50, color="k", zorder=4,
                       label="start")
            ax.scatter(xy[-1:, 0], xy[-1:, 1], marker="X", s=70, color=colour,
                       edgecolor="k", zorder=4, label="end")
        ax.set_title(f"{ro.policy}: {ro.detected_one_battery}/{ro.goals} found on one battery, "
                     f"{ro.energy:.1f} % energy,\n{ro.steps} steps, {ro.flight_time_s:.0f} s, "
                     f"{ro.termination}", fontsize=9)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.11), fontsize=7, ncol=3)
    if title:
        fig.suptitle(title, fontsize=10)
    path = write_figure(path, fig, dpi=110)
    plt.close(fig)
    return path
