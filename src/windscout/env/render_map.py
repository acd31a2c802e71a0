"""The top-down map of `render_mode="rgb_array"`: cells, goals found and not, charger, the path
so far, the wind arrow, the battery, and an inset of the current camera frame with boxes."""

from __future__ import annotations

import cv2
import numpy as np

from windscout.vision import draw_detections

MAP_PX = 480
PANEL_PX = 280
BG = (245, 245, 240)
GRID = (200, 200, 195)
FOUND = (40, 170, 60)
MISSED = (220, 60, 40)
PATH = (40, 90, 200)
CHARGER = (30, 140, 230)
TEXT = (30, 30, 30)


def _to_px(env, xy: np.ndarray, scale: float, height_px: int) -> np.ndarray:
    xy = np.asarray(xy, float).reshape(-1, 2)
    return np.stack([xy[:, 0] * scale + 10, height_px - 10 - xy[:, 1] * scale], 1).astype(np.int32)


def draw_map(env) -> np.ndarray:
    """(H, W, 3) uint8 RGB picture of the episode so far."""
    grid = env.model.grid
    width_m, height_m = grid.size_m
    scale = (MAP_PX - 20) / max(width_m, height_m)
    h = int(height_m * scale) + 20
    w = int(width_m * scale) + 20
    canvas = np.full((max(h, 330), w + PANEL_PX, 3), BG, np.uint8)
    hh = canvas.shape[0]
    nx, ny, _ = grid.shape
    cx, cy = grid.cell_m
    for i in range(nx + 1):
        p = _to_px(env, [[i * cx, 0], [i * cx, height_m]], scale, hh)
        cv2.line(canvas, tuple(p[0]), tuple(p[1]), GRID, 1)
    for j in range(ny + 1):
        p = _to_px(env, [[0, j * cy], [width_m, j * cy]], scale, hh)
        cv2.line(canvas, tuple(p[0]), tuple(p[1]), GRID, 1)
    tables, state = env.tables, env.state
    if tables.charger >= 0:
        c = _to_px(env, grid.centres_m[tables.charger, :2], scale, hh)[0]
        s = max(4, int(0.3 * cx * scale))
        cv2.rectangle(canvas, tuple(c - s), tuple(c + s), CHARGER, 2)
        cv2.putText(canvas, "C", tuple(c + [-4, 4]), cv2.FONT_HERSHEY_SIMPLEX, 0.4, CHARGER, 1)
    labels = state.labels.as_array()
    balls = tables.perception.balls
    for (x, y), r in zip(balls.positions_m, balls.radii_m):
        found = len(labels) and np.min(np.hypot(*(labels - [x, y]).T)) <= state.labels.radius_m
        p = tuple(_to_px(env, [x, y], scale, hh)[0])
        radius = max(3, int(4 + 4 * r))
        if found:
            cv2.circle(canvas, p, radius, FOUND, -1, cv2.LINE_AA)
        else:
            cv2.circle(canvas, p, radius, MISSED, 2, cv2.LINE_AA)
    path = _to_px(env, grid.centres_m[state.path, :2], scale, hh)
    if len(path) > 1:
        cv2.polylines(canvas, [path], False, PATH, 2, cv2.LINE_AA)
    drone = tuple(path[-1])
    cv2.circle(canvas, drone, 6, PATH, -1, cv2.LINE_AA)
    _wind_arrow(canvas, env, (w + 40, 40))
    _panel(canvas, env, w)
    return canvas


def _wind_arrow(canvas: np.ndarray, env, origin: tuple[int, int]) -> None:
    wx, wy = env.wind_here()
    speed = float(np.hypot(wx, wy))
    end = origin
    if speed > 1e-9:
        length = 30 * min(1.0, speed / env.cfg.wind.max_mps) + 5
        end = (int(origin[0] + length * wx / speed), int(origin[1] - length * wy / speed))
        cv2.arrowedLine(canvas, origin, end, TEXT, 2, cv2.LINE_AA, tipLength=0.35)
    cv2.putText(canvas, f"wind {speed:.1f} m/s", (origin[0] + 45, origin[1] + 4),
                cv2.FONT_HERSHEY_SIMPLEX, 0.45, TEXT, 1, cv2.LINE_AA)


def _panel(canvas: np.ndarray, env, x0: int) -> None:
    state = env.state
    pose = env.model.grid.centres_m[state.cell]
    balls = env.tables.perception.balls
    scene = env.model.renderer.scene(pose, balls)
    seg = env.model.renderer.segmentation(pose, balls)
    boxed = draw_detections(scene, env.model.detector.detect(seg, pose))
    cam = boxed.shape
    y0 = 70
    canvas[y0:y0 + cam[0], x0 + 12:x0 + 12 + cam[1]] = boxed
    cv2.rectangle(canvas, (x0 + 11, y0 - 1), (x0 + 12 + cam[1], y0 + cam[0]), TEXT, 1)
    y = y0 + cam[0] + 22
    bar_w = cam[1]
    cv2.rectangle(canvas, (x0 + 12, y - 10), (x0 + 12 + bar_w, y + 2), GRID, -1)
    fill = int(bar_w * max(0.0, min(1.0, state.battery / env.tables.full_battery_pct)))
    colour = FOUND if state.battery > 30 else MISSED
    cv2.rectangle(canvas, (x0 + 12, y - 10), (x0 + 12 + fill, y + 2), colour, -1)
    lines = [
        f"battery {state.battery:5.1f} %",
        f"found {len(state.labels)}/{env.tables.n_goals}   step {state.steps}",
        f"cell {env.model.grid.cell(state.cell)}  alt {pose[2]:.0f} m",
    ]
    for n, text in enumerate(lines):
        cv2.putText(canvas, text, (x0 + 12, y + 22 + 18 * n), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    TEXT, 1, cv2.LINE_AA)
