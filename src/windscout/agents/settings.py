"""The training settings: one validated model, the one place each default is documented.

`TrainSettings` is everything that decides a training run's result (plus `engine`,
`checkpoint_every` and `checkpoint_s`, which change how it is computed, not what). Each
field's default and description are stated once, as plain data, in `agents/fields.py`, which
the CLI reads for `train --help` without loading pydantic or numba; the experiment cells and
the benchmarks read the defaults from here. It lives apart from `agents/training.py` (which
re-exports it) so a run's settings are checked without loading the compiled engine.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import (
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    create_model,
    field_validator,
)

from windscout.agents.fields import CHOICES, ENGINES, FOUND_DEFAULTS, SETTINGS, option_help
from windscout.agents.tabular import ALGORITHMS, check_algorithm
from windscout.config import SEED_LIMIT, format_validation_error, refuse_bools
from windscout.errors import ConfigError

# how a run is computed, not what it computes
NOT_RESULT_KEYS = ("engine", "checkpoint_every", "checkpoint_s")

# Allowed intervals of the bounded numbers: (low, high, low allowed, high allowed).
_INTERVALS = {"alpha": (0.0, 1.0, False, True), "gamma": (0.0, 1.0, True, True),
              "epsilon": (0.0, 1.0, True, True), "epsilon_init": (0.0, 1.0, False, False),
              "phase1_share": (0.0, 1.0, True, True)}
_MINIMA = {"episodes": 1, "layout": 0, "battery_bins": 1, "checkpoint_every": 1, "restarts": 1}
MIN_CHECKPOINT_S = 0.1  # a shorter interval would spend the run writing checkpoints
# The most episodes one run may ask for: a run's records stay in memory (about 80 bytes an
# episode), so 10^9 is already ~80 GB; a larger number is a typo, refused before any work.
MAX_EPISODES = 1_000_000_000
_MAXIMA = {"episodes": MAX_EPISODES, "battery_bins": 1000, "restarts": 1000}
_UNITS = {"episodes": " episodes", "battery_bins": " bins", "restarts": " restarts"}
# The most Q-table entries (float64) a run may allocate: 2^27 entries are 1 GiB.
MAX_TABLE_ENTRIES = 2**27


# One field per setting, from the one table of them (`agents.fields.SETTINGS`: type, default,
# description); `TrainSettings` adds the rules.
_Fields = create_model("_Fields", __module__=__name__, **{
    name: (s.type, Field(s.default, description=s.description)) for name, s in SETTINGS.items()})


class TrainSettings(_Fields):
    """Everything that decides a run's result (except `engine`, `checkpoint_every` and
    `checkpoint_s`, which change how it is computed, not what): the fields of
    `agents.fields.SETTINGS`. Invalid values raise `ConfigError` with one line naming the
    field and what is allowed."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    def __init__(self, **data: Any) -> None:
        if data.get("state") == "found":
            data = {**FOUND_DEFAULTS, **data}
        try:
            super().__init__(**data)
        except ValidationError as exc:
            known = ", ".join(type(self).model_fields)
            raise ConfigError(format_validation_error(
                exc, "training settings", unknown=f"unknown setting; known: {known}")) from None
        if self.checkpoint_every is not None and self.checkpoint_s != self.default_of(
                "checkpoint_s"):
            raise ConfigError("training settings: checkpoint_every and checkpoint_s both "
                              "given: checkpoints go by episodes or by time; give one")

    @field_validator("*", mode="before")
    @classmethod
    def _no_bools_for_numbers(cls, value: Any, info: ValidationInfo) -> Any:
        return refuse_bools(cls, value, info)

    @field_validator("algo")
    @classmethod
    def _algo(cls, v: str) -> str:
        return check_algorithm(v)

    @field_validator(*CHOICES)
    @classmethod
    def _one_of(cls, v: str, info: ValidationInfo) -> str:
        allowed = CHOICES[info.field_name]
        if v not in allowed:
            raise ValueError(f"unknown {info.field_name} {v!r}; allowed: {', '.join(allowed)}")
        return v

    @field_validator("wind")
    @classmethod
    def _wind(cls, v: float | None) -> float | None:
        if v is not None and not math.isfinite(v):
            raise ValueError(f"must be a finite normalised level w/Wmax, got {v}")
        return v

    @field_validator(*_INTERVALS)
    @classmethod
    def _in_interval(cls, v: float, info: ValidationInfo) -> float:
        low, high, low_ok, high_ok = _INTERVALS[info.field_name]
        if not ((low <= v if low_ok else low < v) and (v <= high if high_ok else v < high)):
            raise ValueError(f"must be in {'[' if low_ok else '('}{low:g}, {high:g}"
                             f"{']' if high_ok else ')'}, got {v:g}")
        return v

    @field_validator(*_MINIMA)
    @classmethod
    def _at_least(cls, v: int | None, info: ValidationInfo) -> int | None:
        if v is not None and v < _MINIMA[info.field_name]:
            raise ValueError(f"must be >= {_MINIMA[info.field_name]}, got {v}")
        most = _MAXIMA.get(info.field_name)
        if v is not None and most is not None and v > most:
            raise ValueError(f"must be at most {most:,}{_UNITS[info.field_name]}, got {v:,}")
        return v

    @field_validator("checkpoint_s")
    @classmethod
    def _checkpoint_s(cls, v: float) -> float:
        if not v >= MIN_CHECKPOINT_S:
            raise ValueError(f"must be at least {MIN_CHECKPOINT_S:g} s, got {v:g}")
        return v

    @field_validator("seed")
    @classmethod
    def _seed_range(cls, v: int) -> int:
        if not 0 <= v < SEED_LIMIT:
            raise ValueError(f"must be in 0 ... 2^64 - 1 (a SplitMix64 state), got {v}")
        return v

    def check_fits(self, cfg: Any) -> None:
        """Refuse, before anything is allocated, a Q-table of more than MAX_TABLE_ENTRIES
        entries for the scenario `cfg` (a `ScenarioConfig`)."""
        from windscout.agents.tabular import found_sets, table_shape
        from windscout.world import Grid

        grid = Grid.from_config(cfg.world)
        shape = table_shape(grid.n_cells, grid.n_actions, self.algo, self.battery_bins,
                            found_sets(cfg, self.state))
        entries = math.prod(shape)
        if entries > MAX_TABLE_ENTRIES:
            raise ConfigError(
                f"training settings: a Q-table of {entries:,} entries (shape "
                f"{' x '.join(map(str, shape))}: tables, cells, winds, battery bins, "
                f"{'found sets, ' if len(shape) == 6 else ''}actions) is more than the "
                f"{MAX_TABLE_ENTRIES:,} allowed; use fewer battery_bins or a smaller grid")

    def result_keys(self) -> dict[str, Any]:
        """The settings that decide the result (a resumed run must match them)."""
        return self.model_dump(exclude=set(NOT_RESULT_KEYS))

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainSettings:
        """The settings saved in an agent file's meta (`model_dump()`, or `asdict` of the
        older dataclass: the same keys); keys this version does not know are ignored, and
        keys an older file lacks take their defaults."""
        return cls(**{k: v for k, v in d.items() if k in cls.model_fields})

    @classmethod
    def default_of(cls, name: str) -> Any:
        """The default of the field `name`."""
        return cls.model_fields[name].default

    @classmethod
    def option_help(cls, name: str) -> str:
        """The field's description and default, as a CLI option's help."""
        return option_help(name)

__all__ = ["ALGORITHMS", "ENGINES", "TrainSettings"]
