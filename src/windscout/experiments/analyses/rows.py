"""Choosing rows of a results table, stated once for every analysis. A table holds millions
of rows of several record kinds ("episode": a training episode; "eval": a greedy flight;
"coverage", "coverage:x", ...: a sweep; `AXIS_NAMES`); an analysis selects from it dozens of
times.

- `Rows`: masks over the table, shared by the selections made from it; nothing is copied
  until `flights_of` or `episodes_of` returns the rows chosen.
- `flights_of(table, record, **where)`, `episodes_of(table, **where)`: the rows of one record
  kind whose columns match `where` (a float within `np.isclose`).
- `values_of`, `winds_of`, `episodes_trained`, `found_all`, `sweeps_flown`: what a selection
  holds; `scenario_of`: the resolved scenario of its first cell.
- `ALGO_NAMES`, `AXIS_NAMES`: the words the rows and tables print for an algorithm and a
  sweep.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from windscout.config import ScenarioConfig
from windscout.experiments.store import ResultStore

ALGO_NAMES = {"q": "Q-learning", "sarsa": "SARSA", "expected-sarsa": "Expected SARSA",
              "double-q": "Double Q-learning"}
# record kind of a sweep: its axis; "coverage" is the stated sweep (`shared.STATED_SWEEP`)
AXIS_NAMES = {"coverage": "stated", "coverage:x": "x", "coverage:y": "y",
              "coverage:best": "best"}


def episodes_of(table: pd.DataFrame | Rows, **where) -> pd.DataFrame:
    """The training episodes' rows matching `where` (`flights_of` of record "episode")."""
    return flights_of(table, "episode", **where)


def flights_of(table: pd.DataFrame | Rows, record: str, **where) -> pd.DataFrame:
    """The rows of one record kind ("episode", "eval", "coverage") matching `where`."""
    rows = table if isinstance(table, Rows) else Rows(table)
    return rows.where(record=record, **where).frame()


def values_of(table: pd.DataFrame | Rows, column: str) -> set:
    """The distinct values of a column (`set(table[column])`, without walking a million
    Arrow-backed strings one Python object at a time)."""
    return set(table[column].unique())


def winds_of(table: pd.DataFrame | Rows) -> list[float]:
    """The cells' training winds (w/Wmax; cells trained on all winds have none), ascending."""
    return sorted({float(w) for w in table["wind"].dropna().unique()})


def episodes_trained(table: pd.DataFrame | Rows, **where) -> int:
    """Training episodes of the longest run among the rows matching `where` (its last
    episode's number + 1), without copying its rows."""
    rows = table if isinstance(table, Rows) else Rows(table)
    return int(rows.where(record="episode", **where)["episode"].max()) + 1


def _mask(table: pd.DataFrame, column: str, value) -> np.ndarray:
    """Which rows of `table` have `column` equal to `value` (a float: within np.isclose)."""
    return (np.isclose(table[column].to_numpy(float), value) if isinstance(value, float)
            else (table[column] == value).to_numpy())


class Rows:
    """Rows of a results table chosen by column tests, not copied. An analysis selects from
    a table of millions of episode rows dozens of times; copying every column of a large
    selection (`table[table["variant"] == v]`) and testing the copy again cost seconds.
    Here each test (`_mask`) runs once over the whole table and is shared by the selections
    made from it (`where`); `flights_of` and `episodes_of` copy only the rows they return.
    `rows[column]`, `len(rows)` as a DataFrame's."""

    def __init__(self, table: pd.DataFrame, chosen: np.ndarray | None = None,
                 masks: dict | None = None) -> None:
        self.table = table
        self.chosen = np.ones(len(table), bool) if chosen is None else chosen
        self._masks = {} if masks is None else masks

    def where(self, **where) -> Rows:
        """These rows, those matching every (column, value) of `where`."""
        chosen = self.chosen
        for column, value in where.items():  # the type too: 1 and 1.0 test differently
            key = (column, type(value), value)
            if key not in self._masks:
                self._masks[key] = _mask(self.table, column, value)
            chosen = chosen & self._masks[key]
        return Rows(self.table, chosen, self._masks)

    def frame(self) -> pd.DataFrame:
        return self.table[self.chosen]

    def __getitem__(self, column: str) -> pd.Series:
        return self.table[column][self.chosen]

    def __len__(self) -> int:
        return int(self.chosen.sum())


def found_all(rows: pd.DataFrame) -> pd.Series:
    """Per row: 1.0 where it found every goal, else 0.0."""
    return (rows["detected"] >= rows["goals"]).astype(float)


def scenario_of(store: ResultStore, rows: pd.DataFrame) -> ScenarioConfig:
    """The resolved scenario of the first cell among `rows` (`ResultStore.scenario`)."""
    return store.scenario(str(rows["cell_id"].iloc[0]))


def sweeps_flown(table: pd.DataFrame) -> list[tuple[str, str]]:
    """(record kind, axis name) of the sweeps the cells flew, the stated sweep first, then
    the context sweeps: along x, across it (y), and the axis of lower planned energy
    (best)."""
    kinds = values_of(table, "record")
    return [(k, a) for k, a in AXIS_NAMES.items() if k in kinds]
