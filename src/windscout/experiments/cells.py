"""One experiment cell: train an agent (compiled engine), then fly its greedy plan and the
coverage sweep through the real environment (live perception), as rows of one tidy table.

Rows have `record` = "episode" (one per training episode), "eval" (the greedy RL flight) or
"coverage" (the sweep), with the same metric columns where they apply. Paths are JSON lists
of cell indices.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pandas as pd

from windscout.agents.coverage import fly_coverage
from windscout.agents.evaluate import evaluate
from windscout.agents.training import TrainSettings, train
from windscout.experiments.spec import cell_scenario, train_settings
from windscout.world.rollout import Rollout

FLIGHT_COLUMNS = ("return", "energy", "steps", "flight_time_s", "detected", "goals",
                  "detected_one_battery", "energy_one_battery", "recharges", "battery_end",
                  "geolocation_error_m", "termination", "layout")


def _flight_row(kind: str, flight: Rollout, charger: int, episodes: int) -> dict[str, Any]:
    row = {k: getattr(flight, "return_" if k == "return" else k) for k in FLIGHT_COLUMNS}
    row.update(record=kind, episode=episodes, wind_level=flight.wind_level,
               path=json.dumps(flight.path), visited_charger=charger in flight.path[1:])
    return row


def run_cell(spec: dict[str, Any]) -> pd.DataFrame:
    """Run the cell described by `Cell.as_dict()`; see the module docstring."""
    cfg = cell_scenario(spec)
    options = spec["options"]
    settings = TrainSettings(**train_settings(options, spec["algo"], spec["episodes"],
                                              spec["wind"], spec["seed"]))
    result = train(cfg, settings)
    episodes = result.records.copy()
    episodes["record"] = "episode"
    layout = int(episodes["layout"].iloc[-1]) if len(episodes) else 0
    levels = [spec["wind"]] if spec["wind"] is not None else list(
        options.get("eval_winds", cfg.wind.levels))
    charger = -1
    if cfg.world.charger is not None:
        from windscout.world.grid import Grid

        charger = Grid.from_config(cfg.world).index(cfg.world.charger)
    rows = []
    for level in levels:
        flight = evaluate(result.agent, cfg, float(level), layout, live=True)
        rows.append(_flight_row("eval", flight, charger, settings.episodes))
        if options.get("coverage", True):
            sweep = fly_coverage(cfg, float(level), layout, axis=options.get("coverage_axis", "x"))
            rows.append(_flight_row("coverage", sweep, charger, settings.episodes))
    flights = pd.DataFrame(rows)
    table = pd.concat([episodes, flights], ignore_index=True)
    table["termination"] = table["termination"].astype(str)
    for col in ("path",):
        if col in table:
            table[col] = table[col].astype(object).where(table[col].notna(), None)
    if "visited_charger" in table:
        table["visited_charger"] = table["visited_charger"].astype(float)
    table["geolocation_error_m"] = pd.to_numeric(table.get("geolocation_error_m"),
                                                 errors="coerce").astype(np.float64)
    return table
