"""Experiment files: what to run, as data (YAML), validated before any work starts.

An experiment trains and evaluates one scenario over a grid of *cells*:
algorithms × wind levels × seeds × variants. A variant is a named set of dotted overrides
(``planar: {world.altitudes_m: [30]}``); `sweep` adds one variant per value of a key. Each
cell is independent, deterministic and keyed by a hash of everything that defines it, so
finished cells are never recomputed and a changed spec never reuses a stale result.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

from pydantic import (
    Field,
    ValidationError,
    field_validator,
)

from windscout.agents.fields import TIES
from windscout.agents.tabular import ALGORITHMS
from windscout.config import (
    ConfigModel,
    EpisodesOrNull,
    check_level,
    check_wind_level,
    format_validation_error,
    load_scenario,
    preset_names,
    read_text_file,
    read_yaml,
    rule,
    scenario_to_yaml,
)
from windscout.errors import ConfigError

NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")  # a folder name: no path, no dot-dot


class _Spec(ConfigModel):
    """Every part of an experiment file: as every config section, unknown keys, NaN/inf and
    true/false for numbers are refused."""


class QuickConfig(_Spec):
    """What `--quick` scales the experiment down to."""
    seeds: Annotated[int, rule(lambda v: v >= 1, "must be at least 1 seed")] = 2
    episodes: EpisodesOrNull = None
    variants: list[str] | None = None


class Variant(_Spec):
    """A named arm of an experiment: scenario overrides, and optionally its own episode
    count and cell options."""
    overrides: dict[str, Any] = {}
    episodes: EpisodesOrNull = None
    options: dict[str, Any] = {}
    winds: list[float | None] | None = None  # its own wind levels (default: the experiment's)
    # its episodes under --quick (default: the experiment's quick cap): a learner whose run
    # is cheap but long (the found-set state: 10^5 episodes in a fraction of a second)
    quick_episodes: EpisodesOrNull = None

    @field_validator("winds")
    @classmethod
    def _winds(cls, v: list[float | None] | None) -> list[float | None] | None:
        for level in v or ():
            if level is not None:
                check_level(level)
        if v is not None and not v:
            raise ValueError("needs at least one wind level (or leave winds out)")
        return v


class ExperimentConfig(_Spec):
    """One experiment of the paper's section 4 (or your own)."""

    name: str = Field(description="short id, also the results folder name")
    title: str = ""
    claim: str = Field("", description="the paper's statement this experiment checks")
    analysis: str = Field("none", description="a name of `analyses.ANALYSES`, the registry")
    scenario: str
    algorithms: list[str] = ["q"]
    winds: list[float | None] = Field([None], description="levels; null = all winds, two-phase")
    seeds: int | list[int] = Field(5, description="a count (0..n-1) or an explicit list")
    episodes: Annotated[int, rule(lambda v: v >= 1, "must be at least 1 episode")] = 200
    overrides: dict[str, Any] = {}
    variants: dict[str, Variant] = Field({"default": Variant()})
    sweep: dict[str, list[Any]] = {}
    options: dict[str, Any] = Field({}, description="passed to the analysis and cell runner")
    quick: QuickConfig = QuickConfig()

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not NAME.fullmatch(v) or ".." in v:
            raise ValueError(f"{v!r} is not a folder name: letters, digits, '_', '-' and '.', "
                             "at most 64, no '/' or '..' (it names the results folder)")
        return v

    @field_validator("algorithms")
    @classmethod
    def _algorithms(cls, v: list[str]) -> list[str]:
        bad = [a for a in v if a not in ALGORITHMS]
        if bad or not v:
            raise ValueError(f"unknown algorithm(s) {bad}; allowed: {', '.join(ALGORITHMS)}")
        return v

    @field_validator("analysis")
    @classmethod
    def _analysis(cls, v: str) -> str:
        # The registry names the analyses as strings and imports none of them (nor
        # anything that imports this module): reading it here makes no import cycle.
        from windscout.experiments.analyses import ANALYSES

        if v not in ANALYSES:
            raise ValueError(f"unknown analysis {v!r}; allowed: {', '.join(ANALYSES)}")
        return v

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: int | list[int]) -> int | list[int]:
        if isinstance(v, int) and v < 1:
            raise ValueError(f"the seeds count must be at least 1, got {v}")
        if isinstance(v, list) and (not v or min(v) < 0 or max(v) >= 2**64):
            raise ValueError(f"seeds must be a non-empty list of integers in 0 ... 2^64 - 1, "
                             f"got {v}")
        if isinstance(v, list) and len(set(v)) != len(v):
            raise ValueError(f"seeds lists a seed twice, got {v}")
        return v

    @field_validator("winds")
    @classmethod
    def _winds(cls, v: list[float | None]) -> list[float | None]:
        if not v:
            raise ValueError("needs at least one wind level (or null for all winds)")
        for level in v:
            if level is not None:
                check_level(level)
        return v

    def seed_list(self, quick: bool = False) -> list[int]:
        seeds = list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)
        return seeds[: self.quick.seeds] if quick else seeds

    def resolved_variants(self) -> dict[str, Variant]:
        """Every variant with the experiment's overrides under its own, and the sweep applied
        (one variant per value of each swept key)."""
        variants = {name: v.model_copy(update={"overrides": {**self.overrides, **v.overrides}})
                    for name, v in self.variants.items()}
        for key, values in self.sweep.items():
            base = dict(variants)
            variants = {}
            for vname, v in base.items():
                for value in values:
                    label = f"{key}={json.dumps(value)}"
                    name = label if vname == "default" else f"{vname},{label}"
                    variants[name] = v.model_copy(
                        update={"overrides": {**v.overrides, key: value}})
        return variants

    def cells(self, quick: bool = False) -> list[Cell]:
        variants = self.resolved_variants()
        if quick and self.quick.variants is not None:
            variants = {k: v for k, v in variants.items() if k in self.quick.variants}
        out = []
        resolved: dict[tuple[str, int | None], str] = {}  # one scenario YAML per layout
        for name, v in variants.items():
            episodes = v.episodes or self.episodes
            if quick and v.quick_episodes:
                episodes = v.quick_episodes
            elif quick and self.quick.episodes:
                episodes = min(episodes, self.quick.episodes)
            options = {**self.options, **v.options}
            for algo in self.algorithms:
                for wind in v.winds or self.winds:
                    for seed in self.seed_list(quick):
                        c = Cell(self.name, self.scenario, name, v.overrides, algo, wind, seed,
                                 episodes, options)
                        key = (name, seed if options.get("layout_seed_from_seed") else None)
                        if key not in resolved:
                            resolved[key] = scenario_to_yaml(cell_scenario(c.as_dict()))
                        c.__dict__["scenario_yaml"] = resolved[key]  # cached_property
                        out.append(c)
        return out

    def check(self) -> None:
        """Resolve every variant's scenario and training settings now, so a bad key or
        option fails before any work."""
        from windscout.agents.training import TrainSettings

        for variant, v in self.resolved_variants().items():
            try:
                cfg = load_scenario(self.scenario, v.overrides)
                options = {**self.options, **v.options}
                unknown = set(options) - CELL_OPTIONS
                if unknown:
                    raise ConfigError(f"options {sorted(unknown)}: known are "
                                      f"{', '.join(sorted(CELL_OPTIONS))}")
                check_cell_options(options)
                for algo in self.algorithms:
                    settings = TrainSettings(**train_settings(options, algo, 1, None, 0))
                    settings.check_fits(cfg)
            except (ConfigError, TypeError, ValueError) as exc:
                raise ConfigError(f"experiment {self.name}, variant {variant}: {exc}") from None


TRAIN_OPTIONS = ("schedule", "epsilon", "epsilon_init", "alpha", "gamma", "battery_bins", "state",
                 "restarts", "q_init")
CELL_OPTIONS = {*TRAIN_OPTIONS, "layout_seed_from_seed", "coverage", "optimum", "coverage_axis",
                "coverage_axes", "eval_winds", "episode_rows", "eval_ties", "battery_sweep"}
# "long-side": the stated sweep, `cells.STATED_SWEEP` (lines along the field's long side)
COVERAGE_AXES = ("x", "y", "best", "long-side")


def check_cell_options(options: dict[str, Any]) -> None:
    """The values of the cell options that are not training settings (those are checked
    by `TrainSettings`): one-line `ConfigError` naming the option and what is allowed."""
    for key in ("layout_seed_from_seed", "coverage", "optimum", "episode_rows",
                "battery_sweep"):
        if key in options and not isinstance(options[key], bool):
            raise ConfigError(f"options.{key} {options[key]!r}: give true or false")
    axis = options.get("coverage_axis", "x")
    if axis not in COVERAGE_AXES:
        raise ConfigError(f"options.coverage_axis {axis!r}: allowed {', '.join(COVERAGE_AXES)}")
    axes = options.get("coverage_axes", [])
    if not isinstance(axes, list) or any(a not in COVERAGE_AXES for a in axes):
        raise ConfigError(f"options.coverage_axes {axes!r}: give a list of sweep axes, each "
                          f"one of {', '.join(COVERAGE_AXES)}")
    ties = options.get("eval_ties", "first")
    if ties not in TIES:
        raise ConfigError(f"options.eval_ties {ties!r}: allowed {', '.join(TIES)} (how "
                          "the greedy flights break ties between equal action values)")
    winds = options.get("eval_winds", [0.0])
    if not isinstance(winds, list) or not winds or any(isinstance(w, bool) for w in winds):
        raise ConfigError(f"options.eval_winds {winds!r}: give a non-empty list of wind levels "
                          "w/Wmax, e.g. [-1, 0, 1]")
    for w in winds:
        check_wind_level(w, "options.eval_winds")


def train_settings(options: dict[str, Any], algo: str, episodes: int, wind: float | None,
                   seed: int) -> dict[str, Any]:
    """The `TrainSettings` fields a cell sets: its own, and the training options it gives
    (`TRAIN_OPTIONS`); `TrainSettings` supplies the defaults of the rest."""
    return {"algo": algo, "episodes": int(episodes), "wind": wind, "seed": int(seed),
            **{k: options[k] for k in TRAIN_OPTIONS if k in options}}


def cell_scenario(spec: dict[str, Any]):
    """The resolved scenario of a cell (`Cell.as_dict()`): its overrides, and with the option
    `layout_seed_from_seed` the goal layout seed taken from the cell's seed."""
    overrides = dict(spec["overrides"])
    if spec["options"].get("layout_seed_from_seed"):
        overrides["goals.seed"] = int(spec["seed"])
    return load_scenario(spec["scenario"], overrides)


@dataclass(frozen=True)
class Cell:
    """One independent unit of work: train one agent, evaluate it, and the sweep."""

    experiment: str
    scenario: str
    variant: str
    overrides: dict[str, Any]
    algo: str
    wind: float | None
    seed: int
    episodes: int
    options: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        return {"experiment": self.experiment, "scenario": self.scenario,
                "variant": self.variant, "overrides": self.overrides, "algo": self.algo,
                "wind": self.wind, "seed": self.seed, "episodes": self.episodes,
                "options": self.options}

    @cached_property
    def scenario_yaml(self) -> str:
        """The fully resolved scenario of the cell (`cell_scenario`), as YAML; cells of one
        variant and layout share it (`ExperimentConfig.cells` resolves it once for them)."""
        return scenario_to_yaml(cell_scenario(self.as_dict()))

    @cached_property
    def id(self) -> str:
        """A hash of everything that decides the result: the cell, the fully resolved
        scenario (so an edited scenario file or a retuned preset is a new cell) and the
        windscout version."""
        from windscout import __version__

        text = json.dumps({"cell": self.as_dict(), "scenario": self.scenario_yaml,
                           "version": __version__}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def label(self) -> str:
        wind = "all" if self.wind is None else f"{self.wind:+g}"
        return f"{self.experiment}/{self.variant}/{self.algo}/w{wind}/s{self.seed}"


def shipped_experiments() -> list[str]:
    folder = resources.files("windscout") / "experiments"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_experiment(name_or_path: str | Path) -> ExperimentConfig:
    """A shipped experiment by name (see `shipped_experiments()`) or a YAML file; validated,
    including every variant's scenario and overrides."""
    text_name = str(name_or_path)
    if text_name in shipped_experiments():
        path = resources.files("windscout") / "experiments" / f"{text_name}.yaml"
        data, source = read_yaml(path.read_text(), f"experiment {text_name}"), text_name
    else:
        path = Path(text_name)
        if not path.is_file():
            raise ConfigError(
                f"unknown experiment '{text_name}'; shipped: {', '.join(shipped_experiments())} "
                f"(or give a path to a .yaml file)")
        data = read_yaml(read_text_file(path, "experiment file"), text_name)
        source = text_name
        data = _scenario_beside(data, path)
    try:
        exp = ExperimentConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source)) from None
    exp.check()
    return exp


def _scenario_beside(data: dict[str, Any], path: Path) -> dict[str, Any]:
    """An experiment file's `scenario` path is relative to the file (not to the current
    folder); it becomes absolute, so the cells (other processes) find it too. Presets stay
    names."""
    scenario = data.get("scenario")
    if not isinstance(scenario, str) or scenario in preset_names():
        return data
    target = Path(scenario)
    if not target.is_absolute():
        target = path.resolve().parent / target
    if target.suffix not in (".yaml", ".yml") and not target.exists():
        return data  # not a path: load_scenario names the presets
    return {**data, "scenario": str(target)}
