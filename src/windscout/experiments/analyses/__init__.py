"""The paper's analyses, one module per experiment: from an experiment's tidy results table
and what its cells saved (agents, flights: `store.ResultStore`) to its report section — its
figures with their captions, its tables of numbers and its claim rows. Each row fills a claim
of the paper's design (`claims.CLAIMS`, made by `claims.row`) with the paper's number, ours
with a 95 % CI, the verdict, and the same statistic beside it under the other sweeps and the
departures from the paper's setup (its context columns). Analyses never train or fly: a path
is drawn from a cell's saved rollout, a policy from its saved agent.

| experiment (its file) | module           | section                                      |
|-----------------------|------------------|----------------------------------------------|
| planar                | `planar`         | §4.1 RL against the sweep, and the optimum   |
| sparse                | `sparse`         | §4.2 Q-learning, SARSA and the charger       |
| altitude              | `altitude`       | §4.3 3-D against planar: reward, convergence |
| altitude-paths        | `altitude_paths` | §4.3 the moves with and without altitude     |
| exploration           | `exploration`    | §4.4 the 630 m field, one battery            |
| (none: the table)     | `drag`           | §2 the drag data                             |

Each module's docstring lists the claims it fills, its figures and its tables. Beside them,
what several need, stated once: `rows` (choosing rows of a results table without copying it),
`estimates` (the numbers in a row's cells: means with intervals, the optimum beside a flight,
the context columns), `publish` (figures and tables into a section), `convergence` (when a run
has converged); and `sections` (`analyse`: an experiment's section; `unread_dropped`).

`ANALYSES` is the one registry of analyses by name; an experiment file names one
(`ExperimentConfig.analysis`, validated against it). It holds "module:function" strings,
resolved by `resolve` when an analysis runs: this module imports nothing of the package, so
the spec reads the registry without importing the analyses (nor matplotlib, pandas or the
store), and no import runs in a circle. A new analysis is a module here with a function
`(exp, table, store, out) -> report.Section` and one line in `ANALYSES`.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module

ANALYSES: dict[str, str | None] = {
    "planar": "planar:planar",
    "sparse": "sparse:sparse",
    "altitude": "altitude:altitude",
    "altitude-paths": "altitude_paths:altitude_paths",
    "exploration": "exploration:exploration",
    "none": None,  # the cells only: no figures, no claims
}


def resolve(name: str) -> Callable | None:
    """The analysis function `ANALYSES[name]` names (None for "none"), its module imported
    now. A `KeyError` for a name the registry does not hold (the spec refuses those)."""
    target = ANALYSES[name]
    if target is None:
        return None
    module, function = target.split(":")
    return getattr(import_module(f"{__name__}.{module}"), function)
