"""Run an experiment's cells in parallel — a local process pool or Ray — into a results store.

The store (`store.ResultStore`) is a folder: per finished cell its rows
(`cells/<id>.parquet`), its trained agent and its flights (`cells/<id>/agent.npz`,
`cells/<id>/flights.json`), and `results.parquet`, the tidy table of all finished cells in
cell order. Rerunning an experiment skips the cells already there, so an interrupted sweep
resumes and finishes with the same table; a cell whose files are missing or damaged is run
again; a failing cell is reported and retried once and never loses the others.

Who writes the store: the parent. A worker (pool process or Ray task) runs the cell and
encodes its files (`run_encoded`, `store.encode`: the agent file, the flights document, the
Parquet rows — a few hundred kilobytes of bytes) and the parent writes them.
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
import signal
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, fields
from multiprocessing import resource_tracker
from multiprocessing.context import SpawnContext, SpawnProcess
from pathlib import Path
from typing import Any

import pandas as pd

from windscout.errors import WindscoutError
from windscout.experiments.cells import SHARED_KEY, CellResult, run_cell
from windscout.experiments.shared import shared_folder
from windscout.experiments.spec import Cell, ExperimentConfig
from windscout.experiments.store import ResultStore
from windscout.files import write_text

CellFunction = Callable[[dict[str, Any]], CellResult]
CellFiles = dict[str, bytes]  # a cell's files as `store.encode` makes them
Finished = Iterator[tuple[Cell, CellFiles | None, str | None]]  # (cell, files, error)
ATTEMPTS = 2  # a failing cell is tried twice, then reported


@dataclass
class RunReport:
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    rerun: dict[str, str] = field(default_factory=dict)  # damaged cells run again: why


@dataclass
class Planned:
    """An experiment's cells checked against its store: what is still to run."""

    exp: ExperimentConfig
    store: ResultStore
    cells: list[Cell]
    todo: list[Cell]
    report: RunReport
    extra: dict[str, Any]  # added to each cell's dict: where the cells share what they fly


def plan_experiment(exp: ExperimentConfig, out: str | Path, *, quick: bool = False,
                    cells: list[Cell] | None = None, address: str | None = None,
                    prefetch: bool = True) -> Planned:
    """Which of the experiment's cells (`cells`, default `exp.cells(quick)`) the store holds
    finished, which are to run (and why a damaged one runs again); writes the store's
    experiment.json. With `prefetch`, a finished experiment's table is read in the
    background from now (the caller that will not read it says so)."""
    store = ResultStore.of(exp, out)
    cells = exp.cells(quick) if cells is None else cells
    report = RunReport()
    todo = []
    store.check_seals(cells)
    for c in cells:
        problem = store.problem(c)
        if problem is None:
            report.skipped.append(c.label)
            continue
        if store.path(c).exists():
            report.rerun[c.label] = problem
        todo.append(c)
    listing = json.dumps(
        {"name": exp.name, "quick": quick, "cells": [c.as_dict() | {"id": c.id} for c in cells]},
        indent=1, default=str)
    listed = store.folder / "experiment.json"
    try:
        same = listed.read_text() == listing
    except OSError:
        same = False
    if not same:
        write_text(listed, listing)
    if not todo and prefetch:  # a re-run: its table is read while the caller does other work
        store.prefetch(cells)
    # what the cells share (sweeps flown once per layout), where every worker sees this disk
    extra = {} if address else {SHARED_KEY: str(shared_folder(store))}
    return Planned(exp, store, cells, todo, report, extra)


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
    cells: list[Cell] | None = None,
) -> tuple[pd.DataFrame, RunReport]:
    """Run the cells not yet in the store; return the results table and what happened.

    `pool` lends an open process pool to the local backend (so several experiments share
    its warm workers); retries always get a fresh one. `cells`: `exp.cells(quick)`, if the
    caller has them."""
    if backend not in ("local", "ray"):
        raise WindscoutError(f"--backend {backend!r}: allowed are 'local' and 'ray'")
    planned = plan_experiment(exp, out, quick=quick, cells=cells, address=address)
    return run_planned(planned, backend=backend, workers=workers, address=address,
                       progress=progress, cell=cell, pool=pool)


def run_planned(planned: Planned, *, backend: str = "local", workers: int | None = None,
                address: str | None = None,
                progress: Callable[[str, int, int], None] | None = None,
                cell: CellFunction = run_cell, pool: ProcessPoolExecutor | None = None,
                ) -> tuple[pd.DataFrame, RunReport]:
    """`run_experiment` for cells `plan_experiment` checked."""
    workers = workers or default_workers()
    if backend == "ray":
        finished = _run_ray(planned.todo, workers, address, cell, planned.extra)
    else:
        finished = _run_local(planned.todo, workers, cell, pool, planned.extra)
    return collect(planned, finished, progress)


def submit(planned: Planned, pool: ProcessPoolExecutor,
           cell: CellFunction = run_cell) -> dict[Future, Cell]:
    """Queue the planned cells in `pool` now (the first attempt; `run_submitted` collects
    them), so that the pool works on them while the caller does something else."""
    return {pool.submit(run_encoded, cell, c.as_dict() | planned.extra): c
            for c in planned.todo}


def run_submitted(planned: Planned, futures: dict[Future, Cell], workers: int,
                  progress: Callable[[str, int, int], None] | None = None,
                  cell: CellFunction = run_cell) -> tuple[pd.DataFrame, RunReport]:
    """`run_experiment` for cells `submit` queued: wait for them (a failed cell is retried
    once in a fresh pool) and save them; the results table and what happened. Each future
    is taken out of `futures` as it is saved."""
    done, report = save_submitted(planned, futures, workers, progress, cell)
    return planned.store.table(planned.cells, done), report


def save_submitted(planned: Planned, futures: dict[Future, Cell], workers: int,
                   progress: Callable[[str, int, int], None] | None = None,
                   cell: CellFunction = run_cell) -> tuple[set[str], RunReport]:
    """`run_submitted` without the results table: the ids of the finished cells (for
    `ResultStore.table` to build it when the caller wants it) and what happened."""
    finished = _run_local(planned.todo, workers, cell, None, planned.extra, futures)
    return save(planned, finished, progress)


def collect(planned: Planned, finished: Finished,
            progress: Callable[[str, int, int], None] | None = None
            ) -> tuple[pd.DataFrame, RunReport]:
    """Save the cells as they finish (`save`); the results table of all finished cells and
    what happened."""
    done, report = save(planned, finished, progress)
    return planned.store.table(planned.cells, done), report


def save(planned: Planned, finished: Finished,
         progress: Callable[[str, int, int], None] | None = None
         ) -> tuple[set[str], RunReport]:
    """Save the cells as they finish (the parent is the one writer: module docstring); the
    ids of all finished cells and what happened."""
    store, report, name = planned.store, planned.report, planned.exp.name
    done = len(report.skipped)
    if progress:
        progress(name, done, len(planned.cells))
    for c, result, error in finished:
        if error is not None:
            report.failed[c.label] = error
        else:
            store.write(c, result)
            report.ran.append(c.label)
        done += 1
        if progress:
            progress(name, done, len(planned.cells))
    ids = {c.label: c.id for c in planned.cells}
    return {ids[label] for label in report.skipped + report.ran}, report


def run_encoded(cell: CellFunction, spec: dict[str, Any]) -> CellFiles:
    """Run the cell `spec` (`Cell.as_dict()` and the runner's extra keys) with `cell` and
    encode its files where it ran (`store.encode`): the worker, not the parent, spends the
    time compressing the agent and writing the Parquet bytes, and hands back a few hundred
    kilobytes of bytes instead of a pickled table, agent and flights."""
    from windscout.experiments.store import encode

    own = Cell(**{f.name: spec[f.name] for f in fields(Cell)})
    return encode(own, cell(spec))


def default_workers() -> int:
    return min(2, os.cpu_count() or 1)


def _ignore_ctrl_c() -> None:
    """Pool workers ignore SIGINT. Ctrl-C at a terminal reaches the whole process group, and
    a worker interrupted while it reads the pool's call queue dies holding the queue's lock,
    so the other workers and the parent's shutdown wait for ever (seen under load). The
    parent alone stops the run: it cancels the queued cells and waits for the running ones.
    A worker starts with SIGINT blocked (`_QuietProcess`); ignoring it here discards one
    that arrived while the worker was importing, then the block is lifted."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


class _QuietProcess(SpawnProcess):
    """A spawned worker that cannot be interrupted before `_ignore_ctrl_c` runs: the
    thread that starts it blocks SIGINT for the fork, and the mask is inherited through
    exec and the interpreter's start-up, so a Ctrl-C during the worker's imports (which
    printed a KeyboardInterrupt traceback beside the one-line error) waits and is dropped.
    The parent's own Ctrl-C waits only for the fork and is delivered to it afterwards.
    multiprocessing's resource tracker is started first: starting it lifts a SIGINT block
    in the thread that starts it."""

    def start(self) -> None:
        resource_tracker.ensure_running()
        before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            super().start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, before)


class _QuietSpawn(SpawnContext):
    Process = _QuietProcess


def new_pool(workers: int) -> ProcessPoolExecutor:
    """A process pool of fresh interpreters (spawn: no state inherited from the parent)
    that never see Ctrl-C (`_ignore_ctrl_c`)."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=_QuietSpawn(),
                               initializer=_ignore_ctrl_c)


def _run_local(cells: list[Cell], workers: int, cell: CellFunction,
               lent: ProcessPoolExecutor | None = None,
               extra: dict[str, Any] | None = None,
               submitted: dict[Future, Cell] | None = None) -> Finished:
    """Yield (cell, result, error) as cells finish: every cell (in the lent pool, if any;
    or the first attempts already `submitted`), then the ones that failed (a crashed
    worker fails the cells it held) in a fresh pool."""
    todo = list(cells)
    for attempt in range(ATTEMPTS):
        failed: list[tuple[Cell, str]] = []
        pool = lent if attempt == 0 else None
        rounds = (_drain(submitted) if attempt == 0 and submitted is not None else
                  _round(todo, workers, cell, pool, extra or {}))
        for c, result, error in rounds:
            if error is None:
                yield c, result, None
            else:
                failed.append((c, error))
        if not failed or attempt == ATTEMPTS - 1:
            yield from ((c, None, error) for c, error in failed)
            return
        todo = [c for c, _ in failed]


def _round(cells: list[Cell], workers: int, cell: CellFunction,
           lent: ProcessPoolExecutor | None, extra: dict[str, Any]) -> Finished:
    """One attempt at every cell (`extra` added to each cell's dict): in this process (one
    worker, no pool lent), else in the lent pool or a fresh one."""
    if not cells:
        return
    if workers <= 1 and lent is None:
        for c in cells:
            yield _outcome(c, lambda: run_encoded(cell, c.as_dict() | extra))  # noqa: B023
        return
    pool = lent if lent is not None else new_pool(workers)
    try:
        try:
            futures = {pool.submit(run_encoded, cell, c.as_dict() | extra): c for c in cells}
        except BrokenProcessPool as exc:
            futures = {}
            for c in cells:
                yield c, None, f"BrokenProcessPool: {exc}"
        yield from _drain(futures)
    finally:
        if pool is not lent:
            pool.shutdown(cancel_futures=True)  # on Ctrl-C: the queued cells never start


def _drain(futures: dict[Future, Cell]) -> Finished:
    """(cell, result, error) of each future as it finishes, each taken out of `futures`:
    a finished future holds its cell's bytes until nothing refers to it (the 640 cells of
    §4.4 encode 235 MB)."""
    while futures:
        finished, _ = wait(futures, return_when=FIRST_COMPLETED)
        while finished:  # nor kept in this set once saved
            fut = finished.pop()
            yield _outcome(futures.pop(fut), fut.result)


def _outcome(c: Cell, get: Callable[[], CellFiles]) -> tuple[Cell, CellFiles | None,
                                                               str | None]:
    """(cell, files, None), or (cell, None, error) if `get()` raises."""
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
             cell: CellFunction, extra: dict[str, Any] | None = None) -> Finished:
    """Yield (cell, result, error) as Ray tasks finish; Ray retries a failing task once."""
    if not cells:
        return
    started = start_ray(workers, address)
    import ray

    try:
        remote = ray.remote(max_retries=ATTEMPTS - 1, retry_exceptions=True)(run_encoded)
        pending = {remote.remote(cell, c.as_dict() | (extra or {})): c for c in cells}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            yield _outcome(pending.pop(ready[0]), lambda: ray.get(ready[0]))  # noqa: B023
    finally:
        if started:
            ray.shutdown()
