"""The rollout record: one flight, whoever flew it (docs/model.md §4; ARCHITECTURE "one
rollout record").

The environment, the compiled kernel, the coverage sweeps, and later the optimum and the live
pipeline all describe a flight with this one record; `evaluate --json`, `coverage --json` and
`compare --json` write `{"rollouts": [record, ...], ...metadata}` (see `rollouts_document`), and
an experiment cell saves its flights in the same shape, so analyses and figures read them back
with `Rollout.from_dict` and never fly again.

Units: energy and battery in battery percent (the unit of `evaluate`), time in seconds,
positions in metres. `path` lists cell indices with the start cell first; `battery_pct` the
battery at each of them (so `battery_pct[0]` is the full battery and `battery_pct[-1]` the
battery at the end); `detections` the new labels credited to each move (one entry per step);
`labels_m` the ground positions of the labels found, in the order they were found.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from windscout.config import FULL_BATTERY_PCT
from windscout.world.dynamics import EpisodeState, Termination, WorldTables, initial_state, step


@dataclass
class Rollout:
    """One flight (see the module docstring for units)."""

    policy: str
    wind_level: float
    layout: int
    return_: float = 0.0
    energy: float = 0.0
    steps: int = 0
    flight_time_s: float = 0.0
    detected: int = 0
    goals: int = 0
    detected_one_battery: int = 0
    energy_one_battery: float = 0.0
    recharges: int = 0
    battery_end: float = FULL_BATTERY_PCT
    geolocation_error_m: float | None = None
    geolocation_error_max_m: float | None = None
    termination: str = ""
    path: list[int] = field(default_factory=list)
    path_m: list[list[float]] = field(default_factory=list)
    battery_pct: list[float] = field(default_factory=list)
    detections: list[int] = field(default_factory=list)
    labels_m: list[list[float]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """The record as JSON-ready data (`return_` is written as "return"), its lists
        copied. Not `dataclasses.asdict`: its deep copy of every number cost an experiment's
        store about 50 µs per move (tens of seconds over a reproduction)."""
        d = {f.name: _copied(getattr(self, f.name)) for f in fields(self)}
        d["return"] = d.pop("return_")
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Rollout:
        """The record back from `as_dict` (unknown keys are an error: a newer file)."""
        d = dict(d)
        if "return" in d:
            d["return_"] = d.pop("return")
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ValueError(f"rollout record has unknown keys {unknown}")
        return cls(**d)


def _copied(value: Any) -> Any:
    """A copy of a record field: lists (and lists of lists, as `path_m`) are new lists."""
    if isinstance(value, list):
        return [list(v) if isinstance(v, list) else v for v in value]
    return value


def rollouts_document(rollouts: list[Rollout], **meta: Any) -> dict[str, Any]:
    """What every command writes as flight JSON: `{"rollouts": [...], **meta}`."""
    if "rollouts" in meta:
        raise ValueError("'rollouts' is the list of records; name the metadata otherwise")
    return {"rollouts": [r.as_dict() for r in rollouts], **meta}


class FlightLog:
    """Builds a `Rollout` from the steps of one flight, whoever steps it (`fly` below, or a
    driver of the Gymnasium env): `add` after every step, `finish` at the end."""

    def __init__(self, policy: str, wind_level: float, layout: int, goals: int) -> None:
        self.out = Rollout(policy=policy, wind_level=float(wind_level), layout=int(layout),
                           goals=int(goals))

    def add(self, reward: float, cost: float, recharged: bool, detected: int) -> None:
        out = self.out
        out.return_ += reward
        out.energy += cost
        out.steps += 1
        if out.recharges == 0:  # this move still flew on the first battery
            out.detected_one_battery = int(detected)
            out.energy_one_battery = out.energy
        if recharged:
            out.recharges += 1

    def finish(self, tables: WorldTables, state: EpisodeState, termination: str) -> Rollout:
        """The record, with the path, battery, detections and labels of `state`."""
        out = self.out
        out.termination = termination
        out.detected = len(state.labels)
        out.flight_time_s = float(state.flight_time_s)
        out.battery_end = float(state.battery)
        errors = geolocation_errors_m(state.labels.as_array(), tables.perception.balls.positions_m)
        if len(errors):
            out.geolocation_error_m = float(np.mean(errors))
            out.geolocation_error_max_m = float(np.max(errors))
        out.path = [int(c) for c in state.path]
        out.path_m = tables.grid.centres_m[out.path].tolist()
        out.battery_pct = [float(b) for b in state.battery_trace]
        out.detections = [int(n) for n in state.detections]
        out.labels_m = state.labels.as_array().tolist()
        return out


def geolocation_errors_m(labels_m: np.ndarray, balls_m: np.ndarray) -> np.ndarray:
    """Distance from each label to the nearest true ball (m): the geolocation error."""
    if not len(labels_m) or not len(balls_m):
        return np.zeros(0)
    d = np.linalg.norm(labels_m[:, None, :] - balls_m[None, :, :], axis=2)
    return d.min(axis=1)


def fly(tables: WorldTables, plan: Sequence[int] | Callable[[EpisodeState], int | None],
        policy: str = "plan") -> Rollout:
    """Fly a plan through `world.dynamics.step` from the start of an episode: a list of
    actions, or `choose(state) -> action` (None: no more moves). The flight ends where the
    rules end it, or `plan_done` when the plan has no more moves."""
    if callable(plan):
        choose = plan
    else:
        moves = iter(plan)
        choose = lambda state: next(moves, None)  # noqa: E731
    state = initial_state(tables)
    log = FlightLog(policy, tables.wind_level, tables.layout, tables.n_goals)
    termination = Termination.plan_done
    while True:
        action = choose(state)
        if action is None:
            break
        t = step(tables, state, action)
        log.add(t.reward, t.cost, t.recharged, len(state.labels))
        if t.termination is not Termination.running:
            termination = t.termination
            break
    return log.finish(tables, state, termination.name)
