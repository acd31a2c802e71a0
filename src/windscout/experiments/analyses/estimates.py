"""The numbers in a claim row's cells, stated once for every analysis.

- `estimate`: a mean with its 95 % bootstrap interval (`stats.bootstrap_mean`, none below 3
  units), over the `per_unit` means (per seed, which is also its layout, unless told
  otherwise); `paired`: two statistics' per-unit means over the units both have, for the
  paired statistics of `stats`.
- `ctx`: a row's context columns, the same statistic under each alternative (the other
  sweeps, the departures from the paper's setup) with the verdict the row's test would give.
- `with_gap`: each flight's optimality gap to the clairvoyant optimum of its own wind and goal
  layout (`LAYOUT`), which the cells solved (`shared.optima`); `optima_per_layout`.

Nothing here trains or flies: every number is read from the table and what the cells saved.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from windscout.experiments.analyses.rows import scenario_of
from windscout.experiments.stats import Interval, Test, bootstrap_mean
from windscout.experiments.store import ResultStore
from windscout.world.dynamics import Termination

LAYOUT = ["wind_level", "goals_seed", "layout"]  # a goal layout: goals.seed and its index


def estimate(values, bounds: tuple[float, float] | None = None,
             cluster=None) -> Interval:
    """The table cells' statistic: `stats.bootstrap_mean` (a mean with its 95 % bootstrap
    interval, none below 3 units)."""
    return bootstrap_mean(list(values), bounds=bounds,
                          cluster=None if cluster is None else list(cluster))


def per_unit(rows: pd.DataFrame, values: pd.Series, unit=("seed",)) -> pd.Series:
    """`values` (aligned with `rows`) averaged per unit (default the seed, which is also
    its layout): the independent units the bootstrap resamples."""
    return values.groupby([rows[u] for u in unit]).mean()


def paired(a_rows: pd.DataFrame, a: pd.Series, b_rows: pd.DataFrame, b: pd.Series,
           unit=("seed",)) -> tuple[np.ndarray, np.ndarray]:
    """Per-unit means of a and b over the units both have, aligned (for paired statistics)."""
    ma, mb = per_unit(a_rows, a, unit), per_unit(b_rows, b, unit)
    common = ma.index.intersection(mb.index)
    return ma.loc[common].to_numpy(float), mb.loc[common].to_numpy(float)


def ctx(test: Test, digits: int = 1, unit: str = "", **values: Interval | None
        ) -> dict[str, str]:
    """A row's context columns: the same statistic under each alternative (keyword: its
    name, underscores as spaces), with the verdict the row's test would give it."""
    return {name.replace("_", " "): f"{iv.text(digits, unit)} → {test.verdict(iv)}"
            for name, iv in values.items() if iv is not None and iv.n}


def _goals_seed(store: ResultStore, flights: pd.DataFrame) -> pd.Series:
    """The `goals.seed` of each row's cell: with `layout_seed_from_seed` every seed has its
    own layouts, so the layout index alone (0 when the goals never move) names none."""
    seeds = {cid: store.scenario(str(cid)).goals.seed for cid in flights["cell_id"].unique()}
    return flights["cell_id"].map(seeds)


def optima_per_layout(store: ResultStore, flights: pd.DataFrame,
                      unlimited: bool = False) -> pd.DataFrame:
    """`shared.optima` of each (wind, goal layout) of `flights` (columns `LAYOUT` and the
    optimum's), on the scenario of each group's first cell (`scenario_of`)."""
    from windscout.experiments.shared import optima

    groups = list(flights.assign(goals_seed=_goals_seed(store, flights)).groupby(LAYOUT))
    jobs = [(scenario_of(store, g), float(w), int(n)) for (w, _, n), g in groups]
    found = optima(store, jobs, unlimited=unlimited)
    return pd.DataFrame([{"wind_level": float(w), "goals_seed": gs, "layout": int(n), **opt}
                         for ((w, gs, n), _), opt in zip(groups, found)],
                        columns=[*LAYOUT, "opt_energy", "opt_steps", "opt_one_battery",
                                 "opt_proven", "opt_why"])


def with_gap(store: ResultStore, flights: pd.DataFrame) -> pd.DataFrame:
    """`flights` with the clairvoyant optimum (known goals, `planners.optimum`) of each
    (wind, layout), from the store's per-layout cache (`optima_per_layout`): its energy,
    moves, objects found on one battery, proven (NaN where there is none, with the reason);
    and the optimality gap (% more energy than the optimum, `planners.instance.gap_pct`'s
    rule: only flights that found every goal)."""
    opt = optima_per_layout(store, flights)
    merged = flights.assign(goals_seed=_goals_seed(store, flights)).merge(
        opt, on=LAYOUT, how="left").drop(columns="goals_seed")
    ok = (merged["termination"] == Termination.all_found.name) & (merged["opt_energy"] > 0)
    merged["gap_pct"] = np.where(ok, 100.0 * (merged["energy"] / merged["opt_energy"] - 1.0),
                                 np.nan)
    return merged
