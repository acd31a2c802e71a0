"""Every baseline by name, flown on one set of tables, with the choices it made.

    baseline = fly_baseline(SurveyModel(cfg).tables(wind, layout, live=True), "sweep")
    baseline.rollout        the flight (world.rollout.Rollout)
    baseline.label          'axis y (x would cost 106.0 %, y 54.9 %), layer 0 (30 m), every line'
    baseline.choices        the same as JSON-ready data, for the flight file's metadata

`PLANNERS`: "sweep" (boustrophedon through every cell centre of a layer), "lawnmower" (every
n-th line from the camera footprint and a side overlap) and "greedy" (the cheapest unseen
cell next); see `planners.coverage` and `planners.greedy`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from windscout.errors import ConfigError
from windscout.planners.coverage import coverage_plan
from windscout.planners.greedy import GreedyPlanner
from windscout.planners.names import PLANNERS
from windscout.world import Rollout, WorldTables, fly

DEFAULT_OVERLAP = 0.6  # the lawnmower's side overlap unless given: mid of the paper's 40–80 %


@dataclass
class Baseline:
    """One baseline flight and the choices behind it."""

    rollout: Rollout
    choices: dict[str, Any]
    label: str


def check_planner(planner: str) -> None:
    if planner not in PLANNERS:
        raise ConfigError(f"baseline planner {planner!r}: allowed are "
                          f"{', '.join(repr(p) for p in PLANNERS)}")


def fly_baseline(tables: WorldTables, planner: str = "sweep", axis: str = "best",
                 layer: int = 0, overlap: float | None = None) -> Baseline:
    """Fly baseline `planner` on `tables` through `world.dynamics.step`. `axis`, `layer`
    and `overlap` are the sweep's and the lawnmower's (the lawnmower's overlap defaults to
    `DEFAULT_OVERLAP`; the sweep takes none); the greedy planner takes none of them."""
    check_planner(planner)
    if planner == "greedy":
        greedy = GreedyPlanner(tables)
        rollout = fly(tables, greedy, "greedy")
        return Baseline(rollout, {"policy": "greedy", "seen": "cell centre inside a frame",
                                  "targets": len(greedy.targets)},
                        f"cheapest unseen cell next ({len(greedy.targets)} targets)")
    if planner == "sweep" and overlap is not None:
        raise ConfigError(f"overlap {overlap:g}: the sweep flies every line; the overlap is "
                          "the lawnmower's (--planner lawnmower)")
    if planner == "lawnmower" and overlap is None:
        overlap = DEFAULT_OVERLAP
    plan = coverage_plan(tables, axis, layer, overlap)
    return Baseline(fly(tables, plan.actions, plan.policy), plan.choices(), plan.label())
