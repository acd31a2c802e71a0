"""Run an experiment's cells in parallel — a local process pool or Ray — into a results store.

The store is a folder: one Parquet file per finished cell (`cells/<id>.parquet`, written
atomically), and `results.parquet`, the tidy table of all finished cells in cell order.
Rerunning an experiment skips the cells already there, so an interrupted sweep resumes and
finishes with the same table; a failing cell is reported and retried once and never loses
the others.
"""

from __future__ import annotations

import importlib
import json
import os
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import pandas as pd

from windscout.errors import WindscoutError
from windscout.experiments.spec import Cell, ExperimentConfig
from windscout.files import atomic_write, write_text

CELL_FUNCTION = "windscout.experiments.cells:run_cell"


def _resolve(path: str) -> Callable[[dict[str, Any]], pd.DataFrame]:
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


def execute_cell(spec: dict[str, Any], function: str = CELL_FUNCTION) -> pd.DataFrame:
    """Run one cell in whatever process (pool worker, Ray worker, or this one)."""
    return _resolve(function)(spec)


class ResultStore:
    """Finished cells of one experiment, on disk."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.cells_dir = self.folder / "cells"

    def path(self, cell: Cell) -> Path:
        return self.cells_dir / f"{cell.id}.parquet"

    def done(self, cell: Cell) -> bool:
        return self.path(cell).is_file()

    def write(self, cell: Cell, frame: pd.DataFrame) -> None:
        frame = frame.copy()
        for key, value in (("cell_id", cell.id), ("experiment", cell.experiment),
                           ("variant", cell.variant), ("algo", cell.algo),
                           ("wind", float("nan") if cell.wind is None else cell.wind),
                           ("seed", cell.seed)):
            frame[key] = value
        atomic_write(self.path(cell), lambda tmp: frame.to_parquet(tmp, index=False))

    def read(self, cell: Cell) -> pd.DataFrame:
        return pd.read_parquet(self.path(cell))

    def table(self, cells: list[Cell]) -> pd.DataFrame:
        """The tidy table of the finished cells, in cell order (so it is reproducible)."""
        frames = [self.read(c) for c in cells if self.done(c)]
        table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
        if frames:
            atomic_write(self.folder / "results.parquet",
                         lambda tmp: table.to_parquet(tmp, index=False))
        return table


@dataclass
class RunReport:
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)


def run_experiment(
    exp: ExperimentConfig,
    out: str | Path,
    *,
    quick: bool = False,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    function: str = CELL_FUNCTION,
    pool: ProcessPoolExecutor | None = None,
) -> tuple[pd.DataFrame, RunReport]:
    """Run the cells not yet in the store; return the results table and what happened.

    `pool` lends an open process pool to the local backend (so several experiments share
    its warm workers); retries always get a fresh one."""
    if backend not in ("local", "ray"):
        raise WindscoutError(f"--backend {backend!r}: allowed are 'local' and 'ray'")
    store = ResultStore(Path(out) / exp.name)
    cells = exp.cells(quick)
    report = RunReport()
    todo = []
    for c in cells:
        if store.done(c):
            report.skipped.append(c.label)
        else:
            todo.append(c)
    write_text(store.folder / "experiment.json", json.dumps(
        {"name": exp.name, "quick": quick, "cells": [c.as_dict() | {"id": c.id} for c in cells]},
        indent=1, default=str))
    done = len(report.skipped)
    if progress:
        progress(exp.name, done, len(cells))
    workers = workers or default_workers()
    if backend == "ray":
        finished = _run_ray(todo, workers, address, function)
    else:
        finished = _run_local(todo, workers, function, pool)
    for cell, result, error in finished:
        if error is not None:
            report.failed[cell.label] = error
        else:
            store.write(cell, result)
            report.ran.append(cell.label)
        done += 1
        if progress:
            progress(exp.name, done, len(cells))
    return store.table(cells), report


def default_workers() -> int:
    return min(2, os.cpu_count() or 1)


def new_pool(workers: int) -> ProcessPoolExecutor:
    """A process pool of fresh interpreters (spawn: no state inherited from the parent)."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"))


def _run_local(cells: list[Cell], workers: int, function: str,
               lent: ProcessPoolExecutor | None = None):
    """Yield (cell, frame, error) as cells finish. Two rounds: every cell (in the lent pool,
    if any), then the ones that failed (a crashed worker fails the cells it held) in a fresh
    pool, so a broken pool cannot take the retries with it."""
    if not cells:
        return
    if workers <= 1 and lent is None:
        for cell in cells:
            yield _attempt_inline(cell, function)
        return
    todo = list(cells)
    for attempt in range(2):
        failed: list[tuple[Cell, str]] = []
        pool = lent if attempt == 0 and lent is not None else new_pool(workers)
        try:
            futures = {pool.submit(execute_cell, c.as_dict(), function): c for c in todo}
        except BrokenProcessPool as exc:
            futures = {}
            failed = [(c, f"BrokenProcessPool: {exc}") for c in todo]
        try:
            while futures:
                finished, _ = wait(futures, return_when=FIRST_COMPLETED)
                for fut in finished:
                    cell = futures.pop(fut)
                    try:
                        result = fut.result()
                    except Exception as exc:  # a cell's failure must not lose the others
                        failed.append((cell, f"{type(exc).__name__}: {exc}"))
                        continue
                    yield cell, result, None
        finally:
            if pool is not lent:
                pool.shutdown()
        if attempt == 1 or not failed:
            for cell, error in failed:
                yield cell, None, error
            return
        todo = [cell for cell, _ in failed]


def _attempt_inline(cell: Cell, function: str):
    error = None
    for _ in range(2):
        try:
            return cell, execute_cell(cell.as_dict(), function), None
        except Exception as exc:  # retried once, then reported
            error = f"{type(exc).__name__}: {exc}"
    return cell, None, error


def start_ray(workers: int, address: str | None) -> bool:
    """Connect to Ray (a local instance, or the cluster at `address`) unless already
    connected; True if this call started the session (the caller shuts it down)."""
    try:
        import ray
    except ImportError:
        raise WindscoutError("--backend ray needs Ray: pip install 'windscout[ray]'") from None
    if ray.is_initialized():
        return False
    kwargs = {"address": address} if address else {"num_cpus": workers}
    ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
    return True


def _run_ray(cells: list[Cell], workers: int, address: str | None, function: str):
    if not cells:
        return
    started = start_ray(workers, address)
    import ray

    try:
        remote = ray.remote(max_retries=0)(execute_cell)
        pending = {remote.remote(c.as_dict(), function): (c, 0) for c in cells}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            cell, tries = pending.pop(ready[0])
            try:
                result = ray.get(ready[0])
            except Exception as exc:  # retried once, then reported
                if tries == 0:
                    pending[remote.remote(cell.as_dict(), function)] = (cell, 1)
                else:
                    yield cell, None, f"{type(exc).__name__}: {exc}"
                continue
            yield cell, result, None
    finally:
        if started:
            ray.shutdown()
