"""One experiment cell: train an agent (compiled engine), then fly its greedy plan and the
coverage sweep through the real environment (live perception).

`run_cell` returns a `CellResult`: the rows of one tidy table, and what produced them — the
trained agent and every flight as a full rollout record — which the runner saves beside the
rows (`store.ResultStore`) so that analyses and figures never train or fly again.

Rows have `record` = "episode" (one per training episode), "eval" (the greedy RL flight,
ties broken as the option `eval_ties` says; with the option `episode_rows: false` the
episode rows are left out), "coverage" (the sweep along `coverage_axis`, by default the
stated sweep `shared.STATED_SWEEP`; with the option `coverage_axes` also "coverage:<axis>" per
further axis, "x", "y" or "best") or "battery-sweep" (option `battery_sweep`, calm cells
only: the calm complete sweep flown through the Gymnasium env's own `step` with nothing
to detect, so only the plan or the battery ends it), with the same metric columns where
they apply. Paths are JSON lists of cell indices. `CellResult.flights` lists the flights in
the order of their rows.

A sweep does not depend on the learner: the cells of one layout share it (`sweep_flights`,
through the results folder's `_shared` cache the runner names in the cell's dict), so the
Q-learning and SARSA cells of an experiment fly each sweep once between them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from windscout.agents.evaluate import evaluate
from windscout.agents.tabular import TabularAgent
from windscout.agents.training import TrainSettings, train
from windscout.config import ScenarioConfig
from windscout.experiments.shared import stated_axis
from windscout.experiments.spec import cell_scenario, train_settings
from windscout.planners.coverage import coverage_plan
from windscout.world.model import SurveyModel
from windscout.world.rollout import Rollout, fly

FLIGHT_COLUMNS = ("return", "energy", "steps", "flight_time_s", "detected", "goals",
                  "detected_one_battery", "energy_one_battery", "recharges", "battery_end",
                  "geolocation_error_m", "termination", "layout")


@dataclass
class CellResult:
    """What one cell produced: its rows, its agent (with the scenario and settings it trained
    on, and the generator state), and its flights as (record kind, rollout), in row order."""

    rows: pd.DataFrame
    agent: TabularAgent
    cfg: ScenarioConfig
    settings: dict[str, Any]
    rng_state: int
    flights: list[tuple[str, Rollout]]


def _flight_row(kind: str, flight: Rollout, charger: int, episodes: int) -> dict[str, Any]:
    row = {k: getattr(flight, "return_" if k == "return" else k) for k in FLIGHT_COLUMNS}
    row.update(record=kind, episode=episodes, wind_level=flight.wind_level,
               path=json.dumps(flight.path), visited_charger=charger in flight.path[1:])
    return row


SHARED_KEY = "shared_folder"  # in the dict a runner hands a cell, beside `Cell.as_dict()`

def sweep_axis(cfg: ScenarioConfig, axis: str) -> str:
    """A cell option's sweep axis ("x", "y", "best" or "long-side") as `coverage_plan`
    takes it."""
    return stated_axis(cfg) if axis == "long-side" else axis


def battery_sweep_flight(cfg: ScenarioConfig, shared: str | None = None) -> Rollout:
    """The calm complete sweep of the lowest layer along the stated axis, flown through
    the Gymnasium env's own `step` (`agents.evaluate.rollout`) with the detector unable to
    see anything (`detector.min_area_px` above the frame's pixels), so only the plan's end
    (`plan_done`) or the battery ends it: the share of the battery one complete sweep uses.
    The goals do not matter when nothing is seen: one flight per scenario apart from them
    (cached in `shared`)."""
    from windscout.agents.evaluate import rollout
    from windscout.env import SurveyEnv
    from windscout.experiments.shared import cached

    blind = cfg.model_copy(update={"detector": cfg.detector.model_copy(update={
        "min_area_px": cfg.camera.width_px * cfg.camera.height_px + 1})})
    axis = stated_axis(cfg)

    def compute() -> dict[str, Any]:
        env = SurveyEnv(config=blind, perception_cache=False)
        plan = coverage_plan(env.model.tables(0.0, 0, live=True), axis)
        moves = iter(plan.actions)
        return rollout(env, lambda obs, info: next(moves, None), 0.0, 0,
                       policy="coverage").as_dict()

    if shared is None:
        return Rollout.from_dict(compute())
    key = blind.model_copy(update={"goals": blind.goals.model_copy(update={"seed": 0})})
    return Rollout.from_dict(cached(Path(shared), "battery-sweep", key, compute, axis=axis))


def sweep_flights(cfg: ScenarioConfig, level: float, layout: int, axes: list[str],
                  shared: str | None = None, model: SurveyModel | None = None
                  ) -> dict[str, Rollout]:
    """The coverage sweep along each axis of `axes` ("x", "y", "best"), flown with live
    perception as `planners.coverage.fly_coverage` flies it. A sweep depends on the
    scenario, wind and layout only, not on the learner, so each distinct sweep is flown
    once: "best" is the x or the y sweep, and with `shared` (a folder every cell of the run
    can read: `shared.SHARED`) the cells of other algorithms on the same layout reuse it
    (the Q-learning and SARSA cells of an experiment fly the same sweeps). `model`: a
    `SurveyModel` of `cfg` to share (its memoised tables)."""
    from windscout.experiments.shared import cached

    model = SurveyModel(cfg) if model is None else model
    tables = model.tables(level, layout, live=True)
    flown: dict[str, Rollout] = {}
    out = {}
    for axis in axes:
        plan = coverage_plan(tables, sweep_axis(cfg, axis))
        if plan.axis not in flown:  # "best" resolves to x or y

            def compute(plan=plan) -> dict[str, Any]:
                return fly(tables, plan.actions, plan.policy).as_dict()

            record = compute() if shared is None else cached(
                Path(shared), "sweep-flight", cfg, compute, wind=level, layout=layout,
                axis=plan.axis)
            flown[plan.axis] = Rollout.from_dict(record)
        out[axis] = flown[plan.axis]
    return out


def run_cell(spec: dict[str, Any]) -> CellResult:
    """Run the cell described by `Cell.as_dict()`; see the module docstring."""
    cfg = cell_scenario(spec)
    options = spec["options"]
    kwargs = train_settings(options, spec["algo"], spec["episodes"], spec["wind"], spec["seed"])
    settings = TrainSettings(**kwargs)
    model = SurveyModel(cfg)  # one world model for the training, the greedy flights, sweeps
    result = train(cfg, settings, model=model)
    episodes = result.records.copy()
    episodes["record"] = "episode"
    layout = int(episodes["layout"].iloc[-1]) if len(episodes) else 0
    if not options.get("episode_rows", True):  # a long, cheap run read by its flights only
        episodes = episodes.iloc[:0]
    levels = [spec["wind"]] if spec["wind"] is not None else list(
        options.get("eval_winds", cfg.wind.levels))
    charger = -1
    if cfg.world.charger is not None:
        from windscout.world.grid import Grid

        charger = Grid.from_config(cfg.world).index(cfg.world.charger)
    flights = []
    shared = spec.get(SHARED_KEY)
    ties = options.get("eval_ties", "first")
    for level in levels:
        flights.append(("eval", evaluate(result.agent, cfg, float(level), layout, live=True,
                                         model=model, ties=ties, tie_seed=int(spec["seed"]))))
        if options.get("coverage", True):
            axis = sweep_axis(cfg, options.get("coverage_axis", "x"))
            kinds = [("coverage", axis)] + [  # more sweeps: "coverage:<axis>"
                (f"coverage:{extra}", extra) for extra in options.get("coverage_axes", ())
                if extra != axis]
            sweeps = sweep_flights(cfg, float(level), layout, [a for _, a in kinds], shared,
                                   model)
            flights += [(kind, sweeps[a]) for kind, a in kinds]
    if options.get("battery_sweep") and spec["wind"] == 0.0:
        flights.append(("battery-sweep", battery_sweep_flight(cfg, shared)))
    if options.get("optimum") and shared is not None:
        # the clairvoyant optimum of this layout at each level, solved now by the cell (in
        # parallel with the other cells) into the cache the analyses read (`shared.optimum`)
        from windscout.experiments.shared import optimum_in

        for level in levels:
            optimum_in(shared, cfg, float(level), layout)
    rows = pd.DataFrame([_flight_row(kind, f, charger, settings.episodes) for kind, f in flights])
    table = pd.concat([episodes, rows], ignore_index=True)
    table["termination"] = table["termination"].astype(str)
    for col in ("path",):
        if col in table:
            table[col] = table[col].astype(object).where(table[col].notna(), None)
    if "visited_charger" in table:
        table["visited_charger"] = table["visited_charger"].astype(float)
    table["geolocation_error_m"] = pd.to_numeric(table.get("geolocation_error_m"),
                                                 errors="coerce").astype(np.float64)
    return CellResult(rows=table, agent=result.agent, cfg=cfg, settings=kwargs,
                      rng_state=result.rng_state, flights=flights)
