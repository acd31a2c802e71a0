"""The agent file: one `.npz` that loads without pickle (Stable-Baselines3's habit of a stable
save format, without its pickles).

It holds the Q-tables, the resolved scenario as YAML, the training settings (algorithm,
seed, schedule), how many episodes are done, and the state of the SplitMix64 generator, so a
checkpoint is also a finished agent and a stopped run resumes where the file says. Files are
written to a temporary name and moved into place (`windscout.files.atomic_write`), so a kill
at any moment leaves the previous file or the new one, never half of one.
"""

from __future__ import annotations

import io
import json
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from windscout.agents.fields import ALGORITHMS, STATES
from windscout.agents.tabular import N_WIND_LEVELS, TabularAgent
from windscout.config import ScenarioConfig, parse_yaml, scenario_to_yaml, validate_scenario
from windscout.errors import ConfigError, DataFileError
from windscout.files import atomic_write
from windscout.world import Grid

FORMAT = "windscout-agent"
VERSION = 2  # 2 adds the state kind ("found": a found-set axis); files without it: "paper"
KEYS = ("format", "meta", "config_yaml", "tables", "rng_state")


@dataclass
class SavedAgent:
    """What an agent file holds."""

    agent: TabularAgent
    cfg: ScenarioConfig
    settings: dict[str, Any]
    episodes_done: int
    rng_state: int

    @property
    def complete(self) -> bool:
        return self.episodes_done >= int(self.settings.get("episodes", 0))


def save_agent(path: str | Path, agent: TabularAgent, cfg: ScenarioConfig,
               settings: dict[str, Any], episodes_done: int, rng_state: int) -> Path:
    """Write the agent file atomically."""
    data = agent_bytes(agent, cfg, settings, episodes_done, rng_state)
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))


def agent_bytes(agent: TabularAgent, cfg: ScenarioConfig, settings: dict[str, Any],
                episodes_done: int, rng_state: int, *, config_yaml: str | None = None
                ) -> bytes:
    """The bytes of the agent file `save_agent` writes (a process that trains an agent can
    encode it, another write it: `experiments.store.encode`). `config_yaml`:
    `scenario_to_yaml(cfg)` where the caller has it already (an experiment cell)."""
    found = agent.state_kind == "found"
    meta = {"version": VERSION if found else 1, "algo": agent.algo, "state": agent.state_kind,
            "alpha": agent.alpha, "gamma": agent.gamma, "episodes_done": int(episodes_done),
            "settings": settings}
    arrays = {
        "format": np.array(FORMAT),
        "meta": np.array(json.dumps(meta, sort_keys=True)),
        "config_yaml": np.array(scenario_to_yaml(cfg) if config_yaml is None else config_yaml),
        "tables": np.ascontiguousarray(agent.tables, dtype=np.float64),
        "rng_state": np.array([rng_state], dtype=np.uint64),
    }
    buffer = io.BytesIO()
    # np.savez_compressed's archive (an .npy per array, deflated) at zlib level 1: 2x faster
    # than its level 6 for 10 % more bytes (a Q-table is mostly its initial value)
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
        for name, array in arrays.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, array, allow_pickle=False)
    return buffer.getvalue()


def _bad(path: Path, why: str) -> DataFileError:
    return DataFileError(
        f"agent file {path} is corrupted or truncated ({why}); retrain it with "
        "`windscout train`, or resume the run with --resume if its checkpoint is intact")


def _check_meta(path: Path, settings: dict[str, Any], done: int, version: int, alpha: float,
                gamma: float) -> None:
    """The metadata's numbers are what a run can have written: valid training settings,
    0 <= episodes_done <= episodes, a known version, alpha and gamma in range."""
    from windscout.agents.settings import TrainSettings

    try:
        episodes = TrainSettings.from_dict(settings).episodes
    except ConfigError as exc:
        raise _bad(path, f"its training settings do not load: {exc}") from None
    if not 0 <= done <= episodes:
        raise _bad(path, f"episodes_done {done} is outside 0 ... {episodes} (its settings' "
                         "episodes)")
    if version < 1:
        raise _bad(path, f"format version {version} is not a version (1 ... {VERSION})")
    if not (0 < alpha <= 1 and 0 <= gamma <= 1):
        raise _bad(path, f"alpha {alpha} or gamma {gamma} is outside (0, 1] / [0, 1]")


def load_agent(path: str | Path) -> SavedAgent:
    """Read an agent file; any damage raises `DataFileError` saying so."""
    path = Path(path)
    if path.is_dir():
        path = path / "agent.npz"
    if not path.is_file():
        raise DataFileError(f"agent file {path} does not exist; train one with "
                            "`windscout train SCENARIO --out DIR`")
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in KEYS if k not in data.files]
            if missing:
                raise _bad(path, f"missing {', '.join(missing)}")
            arrays = {k: data[k] for k in KEYS}
    except DataFileError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError) as exc:
        raise _bad(path, f"{type(exc).__name__}: {exc}") from None
    if str(arrays["format"]) != FORMAT:
        raise _bad(path, f"format {str(arrays['format'])!r} is not {FORMAT!r}")
    try:
        meta = json.loads(str(arrays["meta"]))
        settings = dict(meta["settings"])
        algo = str(meta["algo"])
        alpha, gamma = float(meta["alpha"]), float(meta["gamma"])
        done = int(meta["episodes_done"])
        version = int(meta["version"])
        state = str(meta.get("state", "paper"))
    except (ValueError, KeyError, TypeError) as exc:
        raise _bad(path, f"unreadable metadata: {exc}") from None
    _check_meta(path, settings, done, version, alpha, gamma)
    if version > VERSION:
        raise DataFileError(f"agent file {path} has format version {version}; this windscout "
                            f"reads up to {VERSION}; upgrade windscout")
    if algo not in ALGORITHMS:
        raise _bad(path, f"unknown algorithm {algo!r}")
    try:
        data = parse_yaml(str(arrays["config_yaml"]), f"{path} (config)")
        if not isinstance(data, dict):
            raise ConfigError(f"not a mapping but {type(data).__name__}")
        cfg = validate_scenario(data, f"{path} (config)")
    except ConfigError as exc:
        raise _bad(path, f"its scenario config does not load: {exc}") from None
    grid = Grid.from_config(cfg.world)
    tables = np.ascontiguousarray(arrays["tables"], dtype=np.float64)
    n_tables = 2 if algo == "double-q" else 1
    expected = (n_tables, grid.n_cells, N_WIND_LEVELS)
    if state not in STATES:
        raise _bad(path, f"unknown state kind {state!r}")
    found = () if state == "paper" else (2 ** cfg.goals.n_goals,)
    ndim = 5 + len(found)
    if (tables.ndim != ndim or tables.shape[:3] != expected
            or tables.shape[4:] != (*found, grid.n_actions)):
        raise _bad(path, f"Q-table shape {tables.shape} does not fit the scenario and state "
                         f"{state} ({expected} x bins x {(*found, grid.n_actions)} expected)")
    if not np.isfinite(tables).all():
        raise _bad(path, "the Q-table holds non-finite values")
    rng = arrays["rng_state"]
    if rng.shape != (1,) or rng.dtype != np.uint64:
        raise _bad(path, "bad generator state")
    agent = TabularAgent(algo=algo, tables=tables, alpha=alpha, gamma=gamma)
    return SavedAgent(agent=agent, cfg=cfg, settings=settings, episodes_done=done,
                      rng_state=int(rng[0]))
