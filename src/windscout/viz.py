"""Pictures people would rather look at than read: the map and the camera streams."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from windscout.config import ScenarioConfig
from windscout.files import write_figure, write_png
from windscout.vision import draw_detections


def draw_field(ax, cfg: ScenarioConfig, layout: int, wind_level: float,
               labels_m: np.ndarray | None = None):
    """The field on a matplotlib `ax` (metres, north up): cells, balls, charger and the wind
    arrow. With `labels_m` (the detector's labels), balls are drawn found or missed."""
    from windscout.world.goals import goal_layout
    from windscout.world.grid import Grid

    grid = Grid.from_config(cfg.world)
    width, height = grid.size_m
    for i in range(grid.shape[0] + 1):
        ax.axvline(i * grid.cell_m[0], color="0.85", lw=0.6, zorder=0)
    for j in range(grid.shape[1] + 1):
        ax.axhline(j * grid.cell_m[1], color="0.85", lw=0.6, zorder=0)
    balls = goal_layout(cfg, layout)
    size = 30 + 60 * balls.radii_m
    if labels_m is None:
        ax.scatter(*balls.positions_m.T, s=size, c="tab:orange", edgecolors="k", zorder=4,
                   label="balls")
    else:
        labels = np.asarray(labels_m, float).reshape(-1, 2)
        found = np.array([len(labels) > 0 and bool(np.min(np.hypot(*(labels - p).T))
                                                   <= cfg.detector.match_radius_m)
                          for p in balls.positions_m], bool).reshape(-1)
        for mask, style, label in ((found, {"c": "tab:orange", "edgecolors": "k"}, "ball, found"),
                                   (~found, {"facecolors": "white", "edgecolors": "tab:orange",
                                             "linewidths": 1.5}, "ball, missed")):
            if mask.any():
                ax.scatter(*balls.positions_m[mask].T, s=size[mask], zorder=4, label=label,
                           **style)
    if cfg.world.charger is not None:
        c = grid.centre_m(cfg.world.charger)
        ax.scatter([c[0]], [c[1]], marker="s", s=140, facecolors="none", edgecolors="tab:blue",
                   lw=2, zorder=4, label="charger")
    speed = wind_level * cfg.wind.max_mps
    if abs(speed) > 1e-9:  # the wind arrow, in the lower right corner
        a = np.radians(cfg.wind.direction_deg) + (np.pi if speed < 0 else 0.0)
        length = 0.12 * min(1.0, abs(wind_level)) + 0.04
        x0, y0 = 0.86 - 0.5 * length * np.cos(a), 0.08 - 0.5 * length * np.sin(a)
        ax.annotate("", xy=(x0 + length * np.cos(a), y0 + length * np.sin(a)),
                    xytext=(x0, y0), xycoords="axes fraction", textcoords="axes fraction",
                    arrowprops={"arrowstyle": "-|>", "lw": 2, "color": "k"}, zorder=7)
        ax.text(0.86, 0.13, f"wind {abs(speed):.0f} m/s", transform=ax.transAxes,
                ha="center", fontsize=7, zorder=7)
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    return grid


def camera_positions(env, n_goals: int = 3) -> list[tuple[int, int, int]]:
    """The start cell and the cells above the first goals (lowest layer)."""
    grid = env.model.grid
    cells = [tuple(env.cfg.world.start)]
    for x, y in env.perception.balls.positions_m[:n_goals]:
        i = min(int(x // grid.cell_m[0]), grid.shape[0] - 1)
        j = min(int(y // grid.cell_m[1]), grid.shape[1] - 1)
        if (i, j, 0) not in cells:
            cells.append((i, j, 0))
    if grid.shape[2] > 1:
        cells.append((cells[-1][0], cells[-1][1], grid.shape[2] - 1))
    return cells


def camera_figure(env, cell: tuple[int, int, int]):
    """A matplotlib figure of the segmentation, depth and scene streams at a cell centre,
    with the detector's boxes drawn on the scene."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = env.model
    pose = model.grid.centre_m(cell)
    balls = env.perception.balls
    frame = model.renderer.render(pose, balls)
    detections = model.detector.detect(frame.segmentation, pose)
    fig, axes = plt.subplots(1, 3, figsize=(13, 2.9), constrained_layout=True)
    axes[0].imshow(frame.segmentation)
    axes[0].set_title("segmentation")
    im = axes[1].imshow(frame.depth, cmap="viridis")
    axes[1].set_title("depth (m, along the ray)")
    fig.colorbar(im, ax=axes[1], shrink=0.85)
    axes[2].imshow(draw_detections(frame.scene, detections))
    axes[2].set_title(f"scene with {len(detections)} detection(s)")
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    errors = []
    for p in detections.positions_m:
        errors.append(float(np.min(np.linalg.norm(balls.positions_m - p, axis=1))))
    err = f", geolocation error ≤ {max(errors):.2f} m" if errors else ""
    fig.suptitle(f"camera at cell {cell}, {pose[2]:.0f} m{err}", fontsize=10)
    return fig


def render_scenario(cfg: ScenarioConfig, out: str | Path, wind: float = 0.0) -> list[Path]:
    """Write map.png and camera_<i>_<j>_<k>.png files into `out`; return their paths."""
    import matplotlib.pyplot as plt

    from windscout.env import SurveyEnv

    out = Path(out)
    env = SurveyEnv(config=cfg, render_mode="rgb_array")
    env.reset(seed=0, options={"wind": wind})
    written = [write_png(out / "map.png", env.render())]
    for cell in camera_positions(env):
        fig = camera_figure(env, cell)
        written.append(write_figure(out / f"camera_{cell[0]}_{cell[1]}_{cell[2]}.png", fig,
                                    dpi=110))
        plt.close(fig)
    return written


def greedy_flight_gif(cfg: ScenarioConfig, agent, out: str | Path, wind: float = 0.0,
                      layout: int = 0, fps: float = 3.0) -> Path:
    """An animated GIF of the agent's greedy flight: the map with the camera inset, a frame
    per move."""
    from windscout.agents.evaluate import greedy_policy
    from windscout.env import SurveyEnv
    from windscout.files import write_gif

    env = SurveyEnv(config=cfg, render_mode="rgb_array")
    obs, info = env.reset(seed=0, options={"wind": wind, "layout": layout})
    choose = greedy_policy(agent, env)
    frames = [env.render()]
    while True:
        action = choose(obs, info)
        if action is None:
            break
        obs, _, terminated, truncated, info = env.step(action)
        frames.append(env.render())
        if terminated or truncated:
            break
    frames += [frames[-1]] * int(2 * fps)  # hold the last frame
    return write_gif(Path(out), frames, fps)
