"""Run an experiment's cells in parallel — a local process pool or Ray — into a results store.

The store (`store.ResultStore`) is a folder: per finished cell its rows
(`cells/<id>.parquet`), its trained agent and its flights (`cells/<id>/agent.npz`,
`cells/<id>/flights.json`), and `results.parquet`, the tidy table of all finished cells in
cell order. Rerunning an experiment skips the cells already there, so an interrupted sweep
resumes and finishes with the same table; a cell whose files are missing or damaged is run
again; a failing cell is reported and retried once and never loses the others.

Who writes the store: the parent. A worker (pool process or Ray task) returns its
`CellResult` — rows, agent, flights; at most about a megabyte — and the parent saves it.
Ray workers on a cluster (`--address`) need not see the driver's disk, so a worker cannot
be trusted to write into the store; with one writer the order that makes a cell count as
done (agent and flights first, the Parquet rows last) is kept in one place, and a worker
killed half-way leaves nothing behind.

The cell function is passed as a callable (default `cells.run_cell`); it must be a
module-level function, which pickles by reference for the process pool and for Ray.
Retries: on Ray, Ray's own task retry (`max_retries=1, retry_exceptions=True`); locally one
loop of two rounds, the second in a fresh pool so that a crashed worker cannot take the
retries with it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import pandas as pd

from windscout.errors import WindscoutError
from windscout.experiments.cells import CellResult, run_cell
from windscout.experiments.spec import Cell, ExperimentConfig
from windscout.experiments.store import ResultStore
from windscout.files import write_text

CellFunction = Callable[[dict[str, Any]], CellResult]
Finished = Iterator[tuple[Cell, CellResult | None, str | None]]  # (cell, result, error)
ATTEMPTS = 2  # a failing cell is tried twice, then reported


@dataclass
class RunReport:
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    rerun: dict[str, str] = field(default_factory=dict)  # damaged cells run again: why


def run_experiment(
    exp: ExperimentConfig,
    out: str | Path,
    *,
    quick: bool = False,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    cell: CellFunction = run_cell,
    pool: ProcessPoolExecutor | None = None,
) -> tuple[pd.DataFrame, RunReport]:
    """Run the cells not yet in the store; return the results table and what happened.

    `pool` lends an open process pool to the local backend (so several experiments share
    its warm workers); retries always get a fresh one."""
    if backend not in ("local", "ray"):
        raise WindscoutError(f"--backend {backend!r}: allowed are 'local' and 'ray'")
    store = ResultStore.of(exp, out)
    cells = exp.cells(quick)
    report = RunReport()
    todo = []
    for c in cells:
        problem = store.problem(c)
        if problem is None:
            report.skipped.append(c.label)
            continue
        if store.path(c).exists():
            report.rerun[c.label] = problem
        todo.append(c)
    write_text(store.folder / "experiment.json", json.dumps(
        {"name": exp.name, "quick": quick, "cells": [c.as_dict() | {"id": c.id} for c in cells]},
        indent=1, default=str))
    done = len(report.skipped)
    if progress:
        progress(exp.name, done, len(cells))
    workers = workers or default_workers()
    if backend == "ray":
        finished = _run_ray(todo, workers, address, cell)
    else:
        finished = _run_local(todo, workers, cell, pool)
    for c, result, error in finished:
        if error is not None:
            report.failed[c.label] = error
        else:
            store.write(c, result)
            report.ran.append(c.label)
        done += 1
        if progress:
            progress(exp.name, done, len(cells))
    return store.table(cells), report


def default_workers() -> int:
    return min(2, os.cpu_count() or 1)


def new_pool(workers: int) -> ProcessPoolExecutor:
    """A process pool of fresh interpreters (spawn: no state inherited from the parent)."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"))


def _run_local(cells: list[Cell], workers: int, cell: CellFunction,
               lent: ProcessPoolExecutor | None = None) -> Finished:
    """Yield (cell, result, error) as cells finish: every cell (in the lent pool, if any),
    then the ones that failed (a crashed worker fails the cells it held) in a fresh pool."""
    todo = list(cells)
    for attempt in range(ATTEMPTS):
        failed: list[tuple[Cell, str]] = []
        pool = lent if attempt == 0 else None
        for c, result, error in _round(todo, workers, cell, pool):
            if error is None:
                yield c, result, None
            else:
                failed.append((c, error))
        if not failed or attempt == ATTEMPTS - 1:
            yield from ((c, None, error) for c, error in failed)
            return
        todo = [c for c, _ in failed]


def _round(cells: list[Cell], workers: int, cell: CellFunction,
           lent: ProcessPoolExecutor | None) -> Finished:
    """One attempt at every cell: in this process (one worker, no pool lent), else in the
    lent pool or a fresh one."""
    if not cells:
        return
    if workers <= 1 and lent is None:
        for c in cells:
            yield _outcome(c, lambda: cell(c.as_dict()))  # noqa: B023 (called at once)
        return
    pool = lent if lent is not None else new_pool(workers)
    try:
        try:
            futures = {pool.submit(cell, c.as_dict()): c for c in cells}
        except BrokenProcessPool as exc:
            futures = {}
            for c in cells:
                yield c, None, f"BrokenProcessPool: {exc}"
        while futures:
            finished, _ = wait(futures, return_when=FIRST_COMPLETED)
            for fut in finished:
                yield _outcome(futures.pop(fut), fut.result)
    finally:
        if pool is not lent:
            pool.shutdown(cancel_futures=True)  # on Ctrl-C: the queued cells never start


def _outcome(c: Cell, get: Callable[[], CellResult]) -> tuple[Cell, CellResult | None,
                                                                 str | None]:
    """(cell, result, None), or (cell, None, error) if `get()` raises."""
    try:
        return c, get(), None
    except Exception as exc:  # a cell's failure must not lose the others
        return c, None, f"{type(exc).__name__}: {exc}"


def start_ray(workers: int, address: str | None) -> bool:
    """Connect to Ray (a local instance, or the cluster at `address`) unless already
    connected; True if this call started the session (the caller shuts it down)."""
    try:
        import ray
    except ImportError:
        raise WindscoutError("--backend ray needs Ray: pip install 'windscout[ray]'") from None
    if ray.is_initialized():
        return False
    # never attach to a cluster found by chance (RAY_ADDRESS, /tmp/ray): "local" starts one
    kwargs = {"address": address} if address else {"address": "local", "num_cpus": workers}
    ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
    return True


def _run_ray(cells: list[Cell], workers: int, address: str | None,
             cell: CellFunction) -> Finished:
    """Yield (cell, result, error) as Ray tasks finish; Ray retries a failing task once."""
    if not cells:
        return
    started = start_ray(workers, address)
    import ray

    try:
        remote = ray.remote(max_retries=ATTEMPTS - 1, retry_exceptions=True)(cell)
        pending = {remote.remote(c.as_dict()): c for c in cells}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            yield _outcome(pending.pop(ready[0]), lambda: ray.get(ready[0]))  # noqa: B023
    finally:
        if started:
            ray.shutdown()
