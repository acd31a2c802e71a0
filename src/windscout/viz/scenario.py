"""A scenario as pictures: the camera streams at chosen cells, the rendered map, and an
animated flight drawn from its rollout."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from windscout.config import ScenarioConfig
from windscout.files import write_figure, write_gif, write_png
from windscout.vision import draw_detections
from windscout.viz._pyplot import pyplot
from windscout.viz.maps import draw_map
from windscout.world import Rollout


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
    plt = pyplot()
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
    from windscout.env import SurveyEnv

    out = Path(out)
    env = SurveyEnv(config=cfg, render_mode="rgb_array")
    env.reset(seed=0, options={"wind": wind})
    written = [write_png(out / "map.png", env.render())]
    for cell in camera_positions(env):
        fig = camera_figure(env, cell)
        written.append(write_figure(out / f"camera_{cell[0]}_{cell[1]}_{cell[2]}.png", fig,
                                    dpi=110))
        pyplot().close(fig)
    return written


def flight_gif(cfg: ScenarioConfig, flight: Rollout, path: str | Path,
               fps: float = 3.0) -> Path:
    """An animated GIF of a flight, a frame per move: the map (`draw_map`: the path so far,
    the balls found so far) beside the camera's scene at that cell with the detector's
    boxes. Drawn from the rollout: nothing is flown again."""
    from windscout.world import SurveyModel, goal_layout

    plt = pyplot()
    model = SurveyModel(cfg)
    balls = goal_layout(cfg, flight.layout)
    # labels found on arrival at each path cell (a final step off the grid finds nothing)
    found = np.concatenate([[0], np.cumsum(flight.detections)]).astype(int)
    fig, (ax, cam) = plt.subplots(1, 2, figsize=(9.6, 4.8), dpi=80)  # one figure, redrawn
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.92, wspace=0.1)
    cam.set_axis_off()
    image = None
    frames = []
    for n in range(1, len(flight.path) + 1):
        # The map's artists go, its axes (ticks, labels) stay: ax.clear() would rebuild every
        # tick of every frame, half the time of a frame.
        for artist in [*ax.lines, *ax.collections, *ax.patches, *ax.texts, *ax.images]:
            artist.remove()
        so_far = replace(flight, path=flight.path[:n], path_m=flight.path_m[:n],
                         battery_pct=flight.battery_pct[:n],
                         labels_m=flight.labels_m[: found[n - 1]])
        draw_map(ax, cfg, flight.layout, flight.wind_level,
                 [(flight.policy, so_far, "-")], legend=False)
        pose = np.asarray(flight.path_m[n - 1], float)
        frame = model.renderer.render(pose, balls)
        scene = draw_detections(frame.scene, model.detector.detect(frame.segmentation, pose))
        if image is None:
            image = cam.imshow(scene)
        else:
            image.set_data(scene)
        cam.set_title(f"move {n - 1}: battery {flight.battery_pct[n - 1]:.0f} %, "
                      f"{found[n - 1]}/{flight.goals} found", fontsize=9)
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    plt.close(fig)
    frames += [frames[-1]] * int(2 * fps)  # hold the last frame
    return write_gif(Path(path), frames, fps)
