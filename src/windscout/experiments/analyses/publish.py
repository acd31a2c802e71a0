"""Putting figures and tables into a report section, stated once for every analysis:
`publish` and `publish_paths` save a figure (a map of flights for the latter) into the
section with its caption (what the paper shows, what ours shows); `agent_heatmaps` draws a
saved agent's max Q and greedy action; `md_table` writes a Markdown table; `error_bar` gives
a bar's error lengths from an interval. Figures are drawn from what the cells saved, never by
flying or training again (`figures`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from windscout.config import PAPER_WIND_LEVELS
from windscout.experiments.analyses.rows import episodes_of
from windscout.experiments.figures import paths as paths_figure
from windscout.experiments.figures import policy_heatmaps, save
from windscout.experiments.report import Section
from windscout.experiments.stats import Interval
from windscout.experiments.store import ResultStore

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig


def publish(sec: Section, fig, out: Path, name: str, caption: str) -> None:
    """Save `fig` as out/name (.png and .svg) into the section, with its caption: what the
    paper shows, what ours shows."""
    sec.figures += save(fig, out / name)
    sec.captions[name] = caption


def publish_paths(sec: Section, panels: list[dict], out: Path, name: str, title: str,
                  caption: str) -> None:
    """The map figure of `panels` (`viz.paths_figure`) saved as out/name into the section,
    with its caption."""
    sec.figures += paths_figure(panels, out / name, title)
    sec.captions[name] = caption


def md_table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table of `header` and `rows` (cells as text)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def agent_heatmaps(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore, out: Path,
                   name: str) -> list[Path]:
    """Max Q and greedy action of the saved agents of the first variant, algorithm and seed:
    per wind level, the agent of the cell trained at that level (a cell trained on all winds
    fills every level it trained on)."""
    from windscout.agents.tabular import as_grid

    episodes = episodes_of(table, algo=exp.algorithms[0])
    episodes = episodes[(episodes["variant"] == episodes["variant"].iloc[0])
                        & (episodes["seed"] == episodes["seed"].min())]
    columns: dict[int, np.ndarray] = {}
    for cell_id, rows in episodes.groupby("cell_id", sort=False):
        saved = store.agent(str(cell_id))
        q = as_grid(saved.agent.q, saved.cfg.world.shape)
        if q.ndim == 6:  # battery bins: take the best bin
            q = q.max(axis=4)
        for w in sorted(set(rows["wind_index"])):
            columns.setdefault(int(w), q[:, :, :, int(w)])
    levels = sorted(columns)
    seed = int(episodes["seed"].iloc[0])
    return policy_heatmaps(np.stack([columns[w] for w in levels], axis=3), saved.cfg,
                           out / f"{name}_policy",
                           f"{saved.cfg.name}: max Q and greedy action per layer and wind "
                           f"(the saved agents of seed {seed}, one per wind it trained at)",
                           [PAPER_WIND_LEVELS[w] for w in levels])


def error_bar(iv: Interval) -> tuple[float, float]:
    """Error-bar lengths below and above the mean (0 where no interval is shown)."""
    if not iv.shown:
        return (0.0, 0.0)
    return (max(iv.value - iv.low, 0.0), max(iv.high - iv.value, 0.0))
