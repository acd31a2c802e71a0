"""One optimum instance: what every solver of `planners.optimum` reads (the tables of a
scenario, wind and layout, their goal sets, admissible bounds on the energy still needed)
and what each returns (`Optimum`). The exact search (`planners.optimum`) and CP-SAT
(`planners.cpsat`) both build on this module and on nothing of each other's."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from windscout.errors import ConfigError, WindscoutError
from windscout.planners.goal_sets import GoalSets, goal_sets
from windscout.world import Rollout, SurveyModel, Termination, WorldTables

POLICY = "optimum"
# The record keys `Optimum.record` adds to `Rollout.as_dict()`; pop them before
# `Rollout.from_dict`.
EXTRA_KEYS = ("proven", "lower_bound", "solver", "seconds")


@dataclass
class Optimum:
    """The optimum of one scenario, wind and layout.

    `rollout` the replayed flight (policy "optimum"); `proven` whether its energy is the
    least possible under the environment's rules; `lower_bound` the least energy any flight
    that finds every goal can use (= rollout.energy where proven); `solver` the method that
    found it; `seconds` its wall time; `actions` the plan; `relaxed_energy` the optimum
    without the pruning rule (None where the same plan respects it); `labels_exact` and
    `note` whether, and why not, goal sets summarise the environment's labels."""

    rollout: Rollout
    proven: bool
    lower_bound: float
    solver: str
    seconds: float
    actions: list[int] = field(default_factory=list)
    relaxed_energy: float | None = None
    labels_exact: bool = True
    note: str = ""

    @property
    def energy(self) -> float:
        return self.rollout.energy

    def record(self) -> dict[str, Any]:
        """The rollout record with `EXTRA_KEYS` added (what `optimum --json` writes)."""
        return {**self.rollout.as_dict(), "proven": self.proven,
                "lower_bound": self.lower_bound, "solver": self.solver,
                "seconds": self.seconds}


def gap_pct(rollout: Rollout, optimum: Optimum | None) -> float | None:
    """How much more energy `rollout` used than the optimum, in % of the optimum's: None
    where there is no optimum or the flight did not end `all_found` (it solved a different
    problem, or found the last goal on the move that emptied its battery; its goals found
    say how far it got)."""
    if (optimum is None or rollout.termination != Termination.all_found.name
            or optimum.energy <= 0):
        return None
    return 100.0 * (rollout.energy / optimum.energy - 1.0)


def prepare(model: SurveyModel, wind_level: float, layout: int, what: str
            ) -> tuple[WorldTables, GoalSets]:
    """The tables and goal sets of an instance, refusing what no solver can take: a layout
    index < 0, a wind that changes with time, a goal no camera move detects."""
    if layout < 0:
        raise ConfigError(f"layout {layout}: must be >= 0")
    tables = model.tables(wind_level, layout)
    if tables.costs is None:
        raise ConfigError(f"wind.kind {model.cfg.wind.kind!r} changes with time: {what} "
                          "needs fixed move costs (a steady wind)")
    gs = goal_sets(tables)
    _check_seen(tables, gs)
    return tables, gs


def sighting_bounds(tables: WorldTables, gs: GoalSets) -> np.ndarray:
    """(n_goals, n_cells): the least energy from each cell to the end of a move that sees
    each goal (inf where none can be reached). A flight still missing goal g from cell c
    spends at least h[g, c], so the max over missing goals bounds what is left (A*)."""
    n = tables.grid.n_cells
    valid = tables.base_mask.astype(bool) & (tables.next_cell >= 0)
    src, act = np.nonzero(valid)
    dst = tables.next_cell[src, act]
    w = tables.costs[src, act]
    out = np.empty((gs.n_goals, n))
    for g in range(gs.n_goals):
        sees = gs.seen_by(g) & valid
        last = np.where(sees, tables.costs, np.inf).min(axis=1)  # cheapest sighting move
        ends = np.flatnonzero(np.isfinite(last))
        # reversed cell graph plus one virtual node n reached from each sighting cell
        rows = np.concatenate([dst, np.full(len(ends), n)])
        cols = np.concatenate([src, ends])
        weights = np.concatenate([w, last[ends]])
        graph = csr_matrix((np.maximum(weights, 1e-300), (rows, cols)), shape=(n + 1, n + 1))
        out[g] = dijkstra(graph, indices=n)[:n]
    return out


def _check_seen(tables: WorldTables, gs: GoalSets) -> None:
    if gs.n_goals == 0:
        raise ConfigError("the scenario has no goals: nothing for the optimum to find")
    valid = tables.base_mask.astype(bool) & (tables.next_cell >= 0)
    balls = tables.perception.balls
    for g in range(gs.n_goals):
        if not (gs.seen_by(g) & valid).any():
            x, y = balls.positions_m[g]
            raise WindscoutError(
                f"goal {g} at ({x:.1f}, {y:.1f}) m (radius {balls.radii_m[g]:.2f} m) is never "
                "detected by the camera from any move at any altitude: no flight finds it")
