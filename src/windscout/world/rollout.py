"""The rollout record: one flight, whoever flew it (SPEC §4; ARCHITECTURE "one rollout record").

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

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from windscout.config import FULL_BATTERY_PCT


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
        """The record as JSON-ready data (`return_` is written as "return")."""
        d = asdict(self)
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


def rollouts_document(rollouts: list[Rollout], **meta: Any) -> dict[str, Any]:
    """What every command writes as flight JSON: `{"rollouts": [...], **meta}`."""
    if "rollouts" in meta:
        raise ValueError("'rollouts' is the list of records; name the metadata otherwise")
    return {"rollouts": [r.as_dict() for r in rollouts], **meta}
