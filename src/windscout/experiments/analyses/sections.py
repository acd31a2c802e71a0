"""An experiment's report section from its results: `analyse` runs the analysis its file names
(`ExperimentConfig.analysis`, resolved in the registry `analyses.ANALYSES`) over the results
table and what the cells saved; `unread_dropped` lets go of the columns no analysis reads
before it runs (`reproduce` hands the analyses the table through it).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from windscout.experiments.analyses import resolve
from windscout.experiments.report import Section
from windscout.experiments.store import ResultStore

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig

# Columns of the results table that no analysis reads (a KeyError, never a silent change, if
# one comes to): `unread_dropped` lets them go before the analyses run, 150 MB of §4.2's
# two million rows.
UNREAD_COLUMNS = ("phase", "epsilon", "recharges", "energy_one_battery",
                  "geolocation_error_m", "path", "experiment")
# and those one analysis does not read either (§4.2's: 80 MB more of its table)
UNREAD_BY = {"sparse": ("termination", "wind_index", "flight_time_s",
                        "detected_one_battery")}


def unread_dropped(table: pd.DataFrame, analysis: str | None = None) -> pd.DataFrame:
    """`table` without `UNREAD_COLUMNS` (and those of `UNREAD_BY[analysis]`); the other
    columns are not copied (pandas' copy on write), and the dropped ones are freed once the
    caller lets `table` go."""
    unread = (*UNREAD_COLUMNS, *UNREAD_BY.get(analysis, ()))
    return table.drop(columns=[c for c in unread if c in table.columns])


def analyse(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
            out: Path) -> Section:
    """The section of `exp`: its analysis over the results `table` and what the cells saved
    in `store`."""
    fn = resolve(exp.analysis)
    if fn is None or not len(table):
        return Section(exp.title, exp.claim)
    out.mkdir(parents=True, exist_ok=True)
    return fn(exp, table, store, out)
