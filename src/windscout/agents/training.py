"""The training driver: the paper's two-phase training, on either engine, with checkpoints.

`train(cfg, settings, out)` runs `settings.episodes` episodes of the plan of
`agents/schedules.py` (two-phase by default: constant ε per wind level, then all winds with
the episodic ε), relocating the goals as the scenario says, on the compiled engine (numba,
over the world's tables) or the reference engine (the agent drives `SurveyEnv` step by step).
Both give the same Q-table for the same seed, so a run may even resume on the other engine.

Into `out` it writes, atomically: `episodes.parquet` (one record per episode), `agent.npz`
(the agent and its checkpoint, after every `checkpoint_s` seconds of work — 30 by default —
or every `checkpoint_every` episodes where that is given, and at the end) and
`learning_curve.png`. A run stopped at any point (kill -9 included) resumes from its last
checkpoint with `resume=True` and ends with the same Q-table as a run never stopped.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)

from windscout.agents.compiled import check_compilable, run_compiled
from windscout.agents.io import load_agent, save_agent
from windscout.agents.rng import MASK64, SplitMix64, mix64, seed_state
from windscout.agents.schedules import TrainingPlan, make_plan, training_levels
from windscout.agents.settings import ENGINES, TrainSettings
from windscout.agents.tabular import (
    ALGORITHMS,
    TabularAgent,
    found_sets,
    reference_episode,
)
from windscout.config import ScenarioConfig, scenario_to_yaml
from windscout.errors import ConfigError, DataFileError
from windscout.files import atomic_write, write_text
from windscout.world import NAMES, SurveyModel, wind_index

AGENT_FILE = "agent.npz"
EPISODES_FILE = "episodes.parquet"
CURVE_FILE = "learning_curve.png"
MAX_CHUNK = {"compiled": 5000, "reference": 20}  # episodes between progress reports
ENV_SEED_STREAM = 2
RESTART_STREAM = 3  # restart k >= 1 draws its seed from stream RESTART_STREAM + k
RESTARTS_FILE = "restarts.json"
RECORD_COLUMNS = ("episode", "phase", "wind_level", "wind_index", "layout", "epsilon", "return",
                  "steps", "energy", "detected", "goals", "termination", "battery_end",
                  "recharges", "flight_time_s")


@dataclass
class TrainResult:
    agent: TabularAgent
    records: pd.DataFrame
    rng_state: int
    steps: int  # environment steps taken in this call
    learn_s: float  # seconds in the learner (both engines: episodes only)
    build_s: float  # seconds building the world's tables (perception per layout) and
    # loading the compiled kernel
    out: Path | None = None


Progress = Callable[[int, int, dict[str, Any]], None]


def training_plan(cfg: ScenarioConfig, settings: TrainSettings,
                  model: SurveyModel | None = None) -> TrainingPlan:
    model = model if model is not None else SurveyModel(cfg)
    fixed = settings.layout
    layout_of = model.layout_index if fixed is None else (lambda e: fixed)
    return make_plan(settings.episodes, training_levels(cfg, settings.wind), settings.seed,
                     layout_of, schedule=settings.schedule, epsilon=settings.epsilon,
                     epsilon_init=settings.epsilon_init, phase1_share=settings.phase1_share)


def env_seed(seed: int, episode: int) -> int:
    """The seed passed to `SurveyEnv.reset` for episode e of the reference engine."""
    return mix64((seed_state(seed, ENV_SEED_STREAM) + episode) & MASK64) >> 1


def _records(plan: TrainingPlan, e0: int, rows: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The columns of episodes e0… (RECORD_COLUMNS), from the plan and an engine's rows."""
    n = len(rows["return"])
    sl = slice(e0, e0 + n)
    return {
        "episode": np.arange(e0, e0 + n, dtype=np.int64),
        "phase": plan.phase[sl], "wind_level": plan.wind_level[sl],
        "wind_index": wind_index(plan.wind_level[sl]),
        "layout": plan.layout[sl], "epsilon": plan.epsilon[sl], **rows,
    }


def restart_seed(seed: int, k: int) -> int:
    """The seed of restart k of a run with `seed`: the run's own for k = 0 (so one restart
    is the plain run), a counter-based draw for the others."""
    return int(seed) if k == 0 else int(seed_state(seed, RESTART_STREAM + k) >> 33)


def _frame(records: pd.DataFrame, chunks: list[dict[str, np.ndarray]]) -> pd.DataFrame:
    """The records so far: those resumed from, then the chunks run since (one frame built
    once, not one per chunk)."""
    if not chunks:
        return records if len(records) else pd.DataFrame(columns=RECORD_COLUMNS)
    columns = {key: np.concatenate([c[key] for c in chunks]) for key in chunks[0]}
    # termination codes -> names, in arrow (a Python object per episode costs more than
    # the episode)
    names = pa.compute.take(pa.array(NAMES, pa.large_string()), pa.array(columns["termination"]))
    columns["termination"] = pd.array(names, dtype=pd.StringDtype("pyarrow", na_value=np.nan))
    new = pd.DataFrame(columns)
    return pd.concat([records, new], ignore_index=True) if len(records) else new


def check_resume(out: Path | None, resume: bool, *started: str) -> None:
    """Refuse to overwrite a run in `out` without `resume`, and to resume one that has not
    started (none of the files `started`, relative to `out`, exists)."""
    if out is not None and (out / AGENT_FILE).exists() and not resume:
        raise ConfigError(f"{out} already holds a run ({AGENT_FILE}); pass --resume to "
                          "continue it, or choose another --out")
    if resume and (out is None or not any((out / name).exists() for name in started)):
        raise ConfigError(f"nothing to resume: {out}/{AGENT_FILE} does not exist; start "
                          "the run without --resume")


def _write_outputs(out: Path, agent: TabularAgent, cfg: ScenarioConfig,
                   settings: TrainSettings, records: pd.DataFrame, rng_state: int) -> None:
    # The parquet goes first: the agent file is the commit point of a checkpoint.
    atomic_write(out / EPISODES_FILE, lambda tmp: records.to_parquet(tmp, index=False))
    save_agent(out / AGENT_FILE, agent, cfg, settings.model_dump(), len(records), rng_state)


def _resume(out: Path, cfg: ScenarioConfig, settings: TrainSettings
            ) -> tuple[TabularAgent, int, pd.DataFrame]:
    saved = load_agent(out / AGENT_FILE)
    if scenario_to_yaml(saved.cfg) != scenario_to_yaml(cfg):
        raise ConfigError(f"{out} holds a run of a different scenario config ({saved.cfg.name}); "
                          "resume with the same scenario and --set options, or use a new --out")
    theirs = TrainSettings.from_dict(saved.settings).result_keys()
    ours = settings.result_keys()
    diff = [f"{k} {theirs[k]!r} (given {ours[k]!r})" for k in ours if theirs.get(k) != ours[k]]
    if diff:
        raise ConfigError(f"{out} holds a run with other settings: {'; '.join(diff)}; resume "
                          "with the run's settings or use a new --out")
    path = out / EPISODES_FILE
    try:
        records = pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises many types for a damaged file
        raise DataFileError(f"{path} does not read ({type(exc).__name__}); the run in {out} "
                            "cannot resume; start it again in a new --out") from None
    if len(records) < saved.episodes_done:
        raise DataFileError(f"{path} has {len(records)} episodes but the checkpoint "
                            f"{saved.episodes_done}; the run in {out} cannot resume")
    return saved.agent, saved.rng_state, records.iloc[: saved.episodes_done].reset_index(
        drop=True)


def check_trainable(cfg: ScenarioConfig, settings: TrainSettings,
                    model: SurveyModel | None = None) -> None:
    """Refuse (ConfigError, one line) settings that cannot train on `cfg`, before any
    output or allocation: a state the scenario does not fit, a Q-table over the size limit,
    winds that change with time on the compiled engine. `train` calls it first; a command
    calls it before it takes its output folder."""
    found_sets(cfg, settings.state)
    settings.check_fits(cfg)
    if settings.engine == "compiled":
        check_compilable(model if model is not None else SurveyModel(cfg),
                         training_levels(cfg, settings.wind))


def train(cfg: ScenarioConfig, settings: TrainSettings, out: str | Path | None = None,
          resume: bool = False, progress: Progress | None = None,
          model: SurveyModel | None = None) -> TrainResult:
    """Train an agent; see the module docstring. `progress(done, total, last_record)` is
    called after every chunk of episodes (at most 5000 compiled or 20 reference). `model`
    may share a `SurveyModel` of `cfg` (and its perception memo) between runs."""
    out = Path(out) if out is not None else None
    model = model if model is not None else SurveyModel(cfg)
    check_trainable(cfg, settings, model)
    if settings.restarts > 1:
        return _train_restarts(cfg, settings, out, resume, progress, model)
    n_found = found_sets(cfg, settings.state)
    plan = training_plan(cfg, settings, model)
    total = settings.episodes
    check_resume(out, resume, AGENT_FILE)
    if resume:
        agent, rng_state, records = _resume(out, cfg, settings)
    else:
        agent = TabularAgent.create(model.grid.next_cell, settings.algo, alpha=settings.alpha,
                                    gamma=settings.gamma, battery_bins=settings.battery_bins,
                                    leaving_q_init=cfg.reward.leaving_q_init,
                                    q_init=settings.q_init, found_sets=n_found)
        rng_state = seed_state(settings.seed)
        records = pd.DataFrame()
    chunks: list[dict[str, np.ndarray]] = []
    e = len(records)
    steps = 0
    learn_s = build_s = 0.0
    env = None
    if settings.engine == "compiled" and e < total:
        t0 = time.perf_counter()
        _ = model.tables(float(plan.wind_level[e]), int(plan.layout[e])).detection_table
        build_s += time.perf_counter() - t0
        run_compiled(agent, model, int(plan.layout[e]), plan.epsilon[:0],  # compile / load
                     plan.wind_level[:0], rng_state)
    elif e < total:
        from windscout.env.survey import SurveyEnv

        env = SurveyEnv(config=cfg)
    every = settings.checkpoint_every
    checkpointed = time.monotonic()
    while e < total:
        layout = int(plan.layout[e])
        limit = min(total, e + MAX_CHUNK[settings.engine])
        if every is not None:
            limit = min(limit, (e // every + 1) * every)
        moved = np.flatnonzero(plan.layout[e + 1:limit] != layout)  # the goals relocate
        end = e + 1 + int(moved[0]) if len(moved) else limit
        if env is None:
            t0 = time.perf_counter()
            tables = model.tables(float(plan.wind_level[e]), layout)
            _ = tables.detection_table  # the perception table of a new layout: build time
            build_s += time.perf_counter() - t0
            t0 = time.perf_counter()
            rng_state, arrays = run_compiled(agent, model, layout, plan.epsilon[e:end],
                                             plan.wind_level[e:end], rng_state)
            learn_s += time.perf_counter() - t0
            rows = {
                "return": arrays.returns, "steps": arrays.steps, "energy": arrays.energy,
                "detected": arrays.detected,
                "goals": np.full(end - e, tables.n_goals, np.int64),
                "termination": arrays.termination,  # codes; names in _frame
                "battery_end": arrays.battery_end, "recharges": arrays.recharges,
                "flight_time_s": arrays.flight_time_s,
            }
        else:
            rng = SplitMix64(rng_state)
            t0 = time.perf_counter()
            recs = [reference_episode(env, agent, float(plan.epsilon[k]),
                                      float(plan.wind_level[k]), int(plan.layout[k]),
                                      env_seed(settings.seed, k), rng) for k in range(e, end)]
            learn_s += time.perf_counter() - t0
            rng_state = rng.state
            rows = {key: np.array([r[key] for r in recs]) for key in recs[0]}
            rows["termination"] = np.array([NAMES.index(t) for t in rows["termination"]],
                                           np.int64)
        chunk = _records(plan, e, rows)
        steps += int(chunk["steps"].sum())
        chunks.append(chunk)
        e = end
        if progress is not None:
            last = {key: column[-1:].tolist()[0] for key, column in chunk.items()}
            progress(e, total, {**last, "termination": NAMES[last["termination"]]})
        due = (e % every == 0 if every is not None
               else time.monotonic() - checkpointed >= settings.checkpoint_s)
        if out is not None and due and e < total:
            _write_outputs(out, agent, cfg, settings, _frame(records, chunks), rng_state)
            checkpointed = time.monotonic()
    records = _frame(records, chunks)
    if out is not None:
        _write_outputs(out, agent, cfg, settings, records, rng_state)
    return TrainResult(agent=agent, records=records, rng_state=rng_state, steps=steps,
                       learn_s=learn_s, build_s=build_s, out=out)


def _train_restarts(cfg: ScenarioConfig, settings: TrainSettings, out: Path | None,
                    resume: bool, progress: Progress | None, model: SurveyModel) -> TrainResult:
    """`settings.restarts` independent runs (each in out/restart-k, resumable on its own);
    the one whose greedy flight scores best (`greedy_score`) becomes the run: its agent and
    records are written to `out` like a single run's, and out/restarts.json says which."""
    check_resume(out, resume, AGENT_FILE, f"restart-0/{AGENT_FILE}")
    n, total = settings.restarts, settings.restarts * settings.episodes
    runs, scores = [], []
    for k in range(n):
        sub = settings.model_copy(update={"restarts": 1,
                                          "seed": restart_seed(settings.seed, k)})
        sub_out = None if out is None else out / f"restart-{k}"
        again = resume and sub_out is not None and (sub_out / AGENT_FILE).exists()

        def report(done: int, _: int, last: dict[str, Any], k: int = k) -> None:
            if progress is not None:
                progress(k * settings.episodes + done, total, last)

        runs.append(train(cfg, sub, sub_out, resume=again, progress=report, model=model))
        scores.append(greedy_score(runs[-1].agent, cfg, settings))
    best = int(np.argmax(scores))  # the first of equals
    chosen = runs[best]
    if out is not None:
        summary = {"chosen": best, "score": "mean greedy return at the training winds",
                   "restarts": [{"restart": k, "seed": restart_seed(settings.seed, k),
                                 "greedy_return": scores[k]} for k in range(n)]}
        write_text(out / RESTARTS_FILE, json.dumps(summary, indent=2) + "\n")
        _write_outputs(out, chosen.agent, cfg, settings, chosen.records, chosen.rng_state)
    return TrainResult(agent=chosen.agent, records=chosen.records, rng_state=chosen.rng_state,
                       steps=sum(r.steps for r in runs), learn_s=sum(r.learn_s for r in runs),
                       build_s=sum(r.build_s for r in runs), out=out)


def greedy_score(agent: TabularAgent, cfg: ScenarioConfig, settings: TrainSettings) -> float:
    """The mean return of the agent's greedy flights at the training winds, on the training
    layout (`settings.layout`, else layout 0): how restarts are ranked."""
    from windscout.agents.evaluate import evaluate

    layout = 0 if settings.layout is None else settings.layout
    levels = training_levels(cfg, settings.wind)
    return float(np.mean([evaluate(agent, cfg, level, layout, live=False).return_
                          for level in levels]))


__all__ = ["ALGORITHMS", "ENGINES", "TrainResult", "TrainSettings", "train", "training_plan"]
