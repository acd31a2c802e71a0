"""The results store of one experiment: everything its finished cells produced, on disk.

    <out>/<experiment>/
        experiment.json          the cells of the last run (each cell's spec and id)
        results.parquet          the tidy table of all finished cells, in cell order
        cells/<id>.parquet       the rows of one cell (`cells.run_cell`); written last
        cells/<id>/agent.npz     the agent the cell trained (`windscout.agents.io` format)
        cells/<id>/flights.json  every greedy and coverage flight the cell flew, as rollout
                                 records: {"rollouts": [...], "cell_id": id,
                                 "records": ["eval", "coverage", ...]} (`rollouts_document`)
        cells/<id>/seal.json     the size and SHA-256 of the three files above, once they
                                 have been checked (written after the Parquet file)
        results.seal.json        what results.parquet holds: the ids of its cells, in order,
                                 with the fingerprint of each one's Parquet file, and its own

Every file is written atomically, the Parquet file last: it is the commit point, so a cell
killed half-way leaves no Parquet file and counts as not done. A cell counts as finished only
when all three files exist and load, and its flights are the flights its rows describe (same
kinds, same paths); a damaged cell is run again, never silently used. That check parses every
file (about 20 ms a cell, 15 s over the 820 cells of a full reproduction), so a checked cell
is sealed: a re-run that finds the three files byte for byte as sealed (sizes and SHA-256)
knows the check's answer without parsing them, and one that finds them changed runs the cell
again (a flipped byte inside a compressed array can load without an error). Analyses read agents and
flights through `agent()` and `flight()`, which raise a one-line `DataFileError` naming the
file and what to do, and a cell's resolved scenario through `scenario()` (from the cell's
spec when the store was handed the cell, without loading its agent).

results.parquet is sealed the same way: a re-run whose finished cells are the ones it was
built from (same ids in the same order, each cell's sealed Parquet file unchanged) and that
finds it byte for byte as sealed reads that one file instead of every cell's (820 files,
seconds); any other run builds it again from the cells and seals it.

This module knows cells only by their id and their rows (`cell_id`, `record`, `wind_level`,
`path`), so the analyses can read it without importing the experiment specs.
"""

from __future__ import annotations

import hashlib
import io
import json
from concurrent.futures import Future, ThreadPoolExecutor
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from windscout.agents.io import SavedAgent, agent_bytes, load_agent
from windscout.config import ScenarioConfig, parse_yaml, validate_scenario
from windscout.errors import DataFileError, WindscoutError
from windscout.files import atomic_write, json_safe, write_text
from windscout.world.rollout import Rollout, rollouts_document

if TYPE_CHECKING:
    from windscout.experiments.cells import CellResult
    from windscout.experiments.spec import Cell, ExperimentConfig

AGENT_FILE = "agent.npz"
FLIGHTS_FILE = "flights.json"
SEAL_FILE = "seal.json"
RESULTS_FILE = "results.parquet"
RESULTS_SEAL = "results.seal.json"
NO_SEAL = "no seal"  # _seal_problem: the cell has no seal, check its files in full
NOT_CHECKED = object()  # problem: no answer of `check_seals` for the cell
RECOMPUTE = ("run the experiment again with the same --out (`windscout experiment` or "
             "`windscout reproduce`) to recompute that cell")


def json_text(doc: Any) -> str:
    """`json.dumps(json_safe(doc))`, the same text, without walking every number in Python
    when there is no NaN or infinity to replace (the usual case: a flight of thousands of
    moves took json_safe tens of milliseconds)."""
    try:
        return json.dumps(doc, allow_nan=False, default=_numpy_item)
    except ValueError:  # a NaN or infinity somewhere: null, as json_safe writes it
        return json.dumps(json_safe(doc))


def _numpy_item(value: Any) -> Any:
    if isinstance(value, np.generic):
        return json_safe(value.item())
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _fingerprint(path: Path) -> list | None:
    """[size, SHA-256] of a file's bytes, as a seal holds them (None if it cannot be read)."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    return _fingerprint_of(data)


def _fingerprint_of(data: bytes) -> list:
    return [len(data), hashlib.sha256(data).hexdigest()]


def read_parquet(source: Path | bytes) -> pd.DataFrame:
    """`pd.read_parquet(source)` (a file, or its bytes), the same frame, read faster and
    faster to select from: the string columns (a cell's id, variant, record kind... repeated
    on each of a million episode rows) are read dictionary-encoded, each distinct string
    decoded once, and cast back to the file's type in one chunk (pandas takes rows from a
    column of many chunks about ten times slower: an analysis selects rows dozens of
    times)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    def opened():
        return pa.BufferReader(source) if isinstance(source, bytes) else source

    schema = pq.read_schema(opened())
    strings = _strings(schema)
    if not strings:
        return pd.read_parquet(io.BytesIO(source) if isinstance(source, bytes) else source)
    table = pq.read_table(opened(), read_dictionary=strings)
    columns = [pa.chunked_array([col.unify_dictionaries().combine_chunks().cast(f.type)])
               if f.name in strings else col for f, col in zip(schema, table.columns)]
    del table
    return _frame(pa.Table.from_arrays(columns, schema=schema))


def _strings(schema) -> list[str]:
    """The names of a schema's string columns."""
    import pyarrow as pa

    return [f.name for f in schema
            if pa.types.is_string(f.type) or pa.types.is_large_string(f.type)]


def _frame(table) -> pd.DataFrame:
    """The pandas frame of an Arrow table, a block per column, each Arrow buffer freed once
    converted: not every number copied twice into one block (the §4.2 table is 2 million
    rows, half a gigabyte)."""
    return table.to_pandas(split_blocks=True, self_destruct=True)


def _read_sealed(path: Path, seal_path: Path, holds: list) -> pd.DataFrame | None:
    """The table in `path` if its seal (`seal_path`) says it holds `holds` (the cells' ids
    and their Parquet fingerprints, in order) and the file is byte for byte as sealed;
    None otherwise (no seal, a stale one, a changed or damaged file). The bytes checked
    are the bytes parsed."""
    seal = _read_json(seal_path)
    if not isinstance(seal, dict) or seal.get("cells") != holds:
        return None
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if seal.get("file") != _fingerprint_of(data):
        return None
    try:
        return read_parquet(data)
    except Exception:  # pyarrow raises many types for a damaged file: built again
        return None


_READER: list[ThreadPoolExecutor] = []  # one background thread reads the sealed tables


def _reader() -> ThreadPoolExecutor:
    if not _READER:
        _READER.append(ThreadPoolExecutor(1, thread_name_prefix="windscout-results"))
    return _READER[0]


@lru_cache(maxsize=256)
def _scenario_of(text: str) -> ScenarioConfig:
    """The scenario of a cell's resolved scenario YAML (`Cell.scenario_yaml`), parsed as its
    saved agent's (`agents.io.load_agent`); one object per text, shared by the cells of a
    layout (the models are frozen)."""
    return validate_scenario(parse_yaml(text, "a cell's scenario"), "a cell's scenario")


def _read_json(path: Path) -> Any:
    """The JSON value of a file, or None if it is missing or damaged."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


CELL_FILES = ("agent", "flights", "rows")  # a cell's files, in the order written


def encode(cell: Cell, result: CellResult) -> dict[str, bytes]:
    """A cell's three files as bytes (`CELL_FILES`: the agent file, the flights document,
    the Parquet rows with the cell's columns), for `ResultStore.write`. A pure function of
    the cell and its result: the runner calls it where the cell ran (`runner.run_encoded`),
    so the process that writes the store only writes bytes."""
    episodes = int((result.rows["record"] == "episode").sum())
    agent = agent_bytes(result.agent, result.cfg, result.settings, episodes, result.rng_state,
                        config_yaml=cell.scenario_yaml)
    doc = rollouts_document([r for _, r in result.flights], cell_id=cell.id,
                            records=[kind for kind, _ in result.flights])
    frame = result.rows.assign(
        cell_id=cell.id, experiment=cell.experiment, variant=cell.variant, algo=cell.algo,
        wind=float("nan") if cell.wind is None else cell.wind, seed=cell.seed)
    rows = io.BytesIO()
    frame.to_parquet(rows, index=False)
    return {"agent": agent, "flights": json_text(doc).encode(), "rows": rows.getvalue()}


class ResultStore:
    """Finished cells of one experiment, on disk (see the module docstring)."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.cells_dir = self.folder / "cells"
        # what the analyses read, read once; not the rows: the table is their one copy, and
        # `problem` keeps nothing it parsed (a store checks hundreds of cells)
        self._agents: dict[str, SavedAgent] = {}
        self._flights: dict[str, list[tuple[str, Rollout]]] = {}
        self._cells: dict[str, Cell] = {}  # the cells handed to `problem` or `write`, by id
        self._seals: dict[str, dict] = {}  # the seals found matching their cell's files
        self._pending: tuple[list, Future] | None = None  # `prefetch`: (holds, its read)
        self._checked: dict[str, str | None] = {}  # `check_seals`' answers, until `problem`

    @classmethod
    def of(cls, exp: ExperimentConfig, out: str | Path) -> ResultStore:
        """The store of experiment `exp` under the results folder `out`."""
        return cls(Path(out) / exp.name)

    def path(self, cell: Cell) -> Path:
        return self.cells_dir / f"{cell.id}.parquet"

    def agent_path(self, cell_id: str) -> Path:
        return self.cells_dir / cell_id / AGENT_FILE

    def flights_path(self, cell_id: str) -> Path:
        return self.cells_dir / cell_id / FLIGHTS_FILE

    def _files(self, cell: Cell) -> dict[str, Path]:
        """A cell's files by kind (`CELL_FILES`), in the order written; its seal holds them."""
        return {"agent": self.agent_path(cell.id), "flights": self.flights_path(cell.id),
                "rows": self.path(cell)}

    def _seal_path(self, cell: Cell) -> Path:
        return self.cells_dir / cell.id / SEAL_FILE

    def _seal(self, cell: Cell) -> None:
        """Record the fingerprints of a cell just checked as finished."""
        prints = {path.name: _fingerprint(path) for path in self._files(cell).values()}
        if None not in prints.values():
            self._write_seal(cell, prints)

    def _write_seal(self, cell: Cell, prints: dict[str, list]) -> None:
        write_text(self._seal_path(cell), json.dumps({"files": prints}, sort_keys=True),
                   durable=False)  # checked on reading, as the files are (`write`)
        self._seals[cell.id] = prints

    def _seal_problem(self, cell: Cell) -> str | None:
        """Why the cell's files are not byte for byte those of its seal (None if they are);
        NO_SEAL if it has none (a cell written before seals, or one whose seal was lost)."""
        self._seals.pop(cell.id, None)
        try:
            seal = json.loads(self._seal_path(cell).read_text())["files"]
        except (OSError, ValueError, KeyError, TypeError):
            return NO_SEAL
        for path in self._files(cell).values():
            now = _fingerprint(path)
            if now is None:
                return f"{path} is missing; {RECOMPUTE}"
            if seal.get(path.name) != now:
                return (f"{path} changed since the cell was written (it no longer matches "
                        f"{self._seal_path(cell)}); {RECOMPUTE}")
        self._seals[cell.id] = seal
        return None

    # -- writing ------------------------------------------------------------------------------

    def write(self, cell: Cell, files: dict[str, bytes]) -> None:
        """Save the cell's agent and flights, then its rows (the commit point), then its
        seal; `files` as `encode` made them (where the cell ran: this process only writes
        bytes). Atomic, not synced (`files.atomic_write`'s `durable`): a killed run leaves
        no partial file, and a file a power loss damaged fails its seal (size and SHA-256)
        or the full check, and the cell runs again. (fsync was a third of the time a quick
        reproduction spent saving its 168 cells, 4 files each.)"""
        for cache in (self._agents, self._flights, self._seals, self._checked):
            cache.pop(cell.id, None)
        self._cells[cell.id] = cell
        paths = self._files(cell)
        for kind in CELL_FILES:  # in this order: the Parquet rows last
            data = files[kind]
            atomic_write(paths[kind], lambda tmp, data=data: tmp.write_bytes(data),
                         durable=False)
        prints = {paths[kind].name: _fingerprint_of(files[kind]) for kind in CELL_FILES}
        self._write_seal(cell, prints)

    # -- reading ------------------------------------------------------------------------------

    def check_seals(self, cells: list[Cell]) -> None:
        """Compare the files of `cells` with their seals now, two cells at a time (reading
        and hashing release the GIL; a full reproduction hashes 230 MB), for `problem` to
        take each answer instead of hashing the cell's files itself."""
        with ThreadPoolExecutor(2, thread_name_prefix="windscout-seals") as pool:
            self._checked.update(zip((c.id for c in cells), pool.map(self._seal_problem, cells)))

    def problem(self, cell: Cell) -> str | None:
        """Why `cell` is not a finished cell of this store (None if it is)."""
        self._cells[cell.id] = cell
        checked = self._checked.pop(cell.id, NOT_CHECKED)
        if not self.path(cell).is_file():
            self._seals.pop(cell.id, None)
            return "not run yet"
        sealed = self._seal_problem(cell) if checked is NOT_CHECKED else checked
        if sealed is not NO_SEAL:
            return sealed  # None: the files are as written and checked
        try:
            rows = self.read(cell)
            self._load_agent(cell.id)
            flights = self._read_flights(self.flights_path(cell.id), cell.id)
        except WindscoutError as exc:
            return str(exc)
        described = rows[rows["record"] != "episode"]
        saved = [(kind, r.path) for kind, r in flights]
        if saved != [(k, json.loads(p)) for k, p in zip(described["record"], described["path"])]:
            return (f"{self.flights_path(cell.id)} does not hold the flights of "
                    f"{self.path(cell).name}; {RECOMPUTE}")
        self._seal(cell)  # checked: the next run need not parse it again
        return None

    def done(self, cell: Cell) -> bool:
        return self.problem(cell) is None

    def read(self, cell: Cell) -> pd.DataFrame:
        """The rows of `cell`, read from its file (not kept)."""
        path = self.path(cell)
        try:
            return read_parquet(path)
        except Exception as exc:  # pyarrow raises many types for a damaged file
            raise DataFileError(f"{path} does not read ({type(exc).__name__}); "
                                f"{RECOMPUTE}") from None

    def rows(self, cells: list[Cell]) -> int:
        """How many rows the table of `cells` (finished) has, from their files' footers."""
        import pyarrow.parquet as pq

        return sum(pq.read_metadata(self.path(c)).num_rows for c in cells)

    def _concatenated(self, cells: list[Cell]) -> pd.DataFrame | None:
        """The rows of `cells` in one frame, as `pd.concat` of `read` gives it (a test says
        so), holding the rows once: each number column filled cell by cell into one array,
        each string column kept dictionary-encoded until it is decoded whole (a frame per
        cell and then their concatenation held the §4.2 table, half a gigabyte, twice).
        None when the cells' columns differ, a column is of another kind (whole numbers with
        gaps become floats in pandas) or a file does not read: `table` uses `pd.concat`."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        paths = [self.path(c) for c in cells]
        try:
            metas = [pq.read_metadata(path) for path in paths]
            schema = metas[0].schema.to_arrow_schema()
            if any(not m.schema.to_arrow_schema().equals(schema) for m in metas[1:]):
                return None
            strings = _strings(schema)
            numbers = [f for f in schema if f.name not in strings]
            if not all(pa.types.is_integer(f.type) or pa.types.is_floating(f.type)
                       for f in numbers):
                return None
            arrays = {f.name: np.empty(sum(m.num_rows for m in metas), f.type.to_pandas_dtype())
                      for f in numbers}
            chunks: dict[str, list] = {name: [] for name in strings}
            at = 0
            for path in paths:
                part = pq.read_table(path, read_dictionary=strings)
                for f in numbers:
                    column = part.column(f.name)
                    if column.null_count and not pa.types.is_floating(f.type):
                        return None
                    arrays[f.name][at:at + len(part)] = column.to_numpy()  # a gap: NaN
                for name in strings:
                    chunks[name].extend(part.column(name).chunks)
                at += len(part)
        except Exception:  # a file that does not read: `read` names it
            return None
        del part
        pool = pa.default_memory_pool()
        pool.release_unused()  # the files' read buffers: its allocator keeps freed pages
        columns = []
        for f in schema:  # the numbers not copied: Arrow wraps the arrays
            columns.append(pa.chunked_array(chunks.pop(f.name)).unify_dictionaries()
                           .combine_chunks().cast(f.type) if f.name in strings
                           else pa.array(arrays.pop(f.name)))
            pool.release_unused()  # a string column's dictionary chunks, once decoded
        return _frame(pa.Table.from_arrays(columns, schema=schema))

    def _holds(self, cells: list[Cell]) -> list | None:
        """What results.parquet must hold to be the table of `cells` (finished, checked by
        `problem` or written): each one's id and the fingerprint its Parquet file's seal was
        just found with, in order; None if one has no seal."""
        holds = [[c.id, self._seals.get(c.id, {}).get(self.path(c).name)] for c in cells]
        return holds if all(p is not None for _, p in holds) else None

    def prefetch(self, cells: list[Cell]) -> None:
        """Start reading results.parquet in a background thread, for `table(cells)` to take
        when its seal holds these very cells (all finished: a re-run); Parquet decoding
        releases the GIL, so the table loads while earlier experiments are analysed."""
        holds = self._holds(cells) if cells else None
        if holds is not None:
            self._pending = (holds, _reader().submit(
                _read_sealed, self.folder / RESULTS_FILE, self.folder / RESULTS_SEAL, holds))

    def table(self, cells: list[Cell], finished: set[str] | None = None) -> pd.DataFrame:
        """The tidy table of the finished cells, in cell order (so it is reproducible),
        also written to results.parquet. `finished`: the ids of the cells the caller has
        just checked (`problem`) or written, which are not checked again. Read from
        results.parquet alone where its seal says it holds these very cells (module
        docstring; `prefetch` may have read it already)."""
        done = [c for c in cells if (c.id in finished if finished is not None else self.done(c))]
        if not done:
            return pd.DataFrame()
        path, seal_path = self.folder / RESULTS_FILE, self.folder / RESULTS_SEAL
        holds = self._holds(done)
        pending, self._pending = self._pending, None
        if holds is not None:
            try:
                table = (pending[1].result() if pending is not None and pending[0] == holds
                         else _read_sealed(path, seal_path, holds))
            except Exception:  # the background read failed (memory?): built again below
                table = None
            if table is not None:
                return table
        table = self._concatenated(done)
        if table is None:
            table = pd.concat([self.read(c) for c in done], ignore_index=True)
        seal_path.unlink(missing_ok=True)  # first: a crash before the new seal leaves none
        buffer = io.BytesIO()
        table.to_parquet(buffer, index=False)
        data = buffer.getvalue()
        atomic_write(path, lambda tmp: tmp.write_bytes(data))
        if holds is not None:  # sealed from the bytes written, not read back
            write_text(seal_path, json.dumps({"cells": holds, "file": _fingerprint_of(data)}))
        return table

    def scenario(self, cell_id: str) -> ScenarioConfig:
        """The resolved scenario cell `cell_id` trained on: parsed from its spec's scenario
        YAML (the one saved in its agent, `write`) if the store was handed the cell, else
        from its saved agent."""
        cell = self._cells.get(cell_id)
        if cell is None:
            return self.agent(cell_id).cfg
        return _scenario_of(cell.scenario_yaml)

    def agent(self, cell_id: str) -> SavedAgent:
        """The agent cell `cell_id` trained (with the resolved scenario it trained on)."""
        if cell_id not in self._agents:
            self._agents[cell_id] = self._load_agent(cell_id)
        return self._agents[cell_id]

    def _load_agent(self, cell_id: str) -> SavedAgent:
        path = self.agent_path(cell_id)
        if not path.is_file():
            raise DataFileError(f"the saved agent {path} is missing; {RECOMPUTE}")
        try:
            return load_agent(path)
        except DataFileError as exc:
            why = str(exc).split("; ")[0]
            raise DataFileError(f"{why}; {RECOMPUTE}") from None

    def flights(self, cell_id: str) -> list[tuple[str, Rollout]]:
        """The (record kind, rollout) pairs of cell `cell_id`, in the order of its rows."""
        if cell_id not in self._flights:
            self._flights[cell_id] = self._read_flights(self.flights_path(cell_id), cell_id)
        return self._flights[cell_id]

    @staticmethod
    def _read_flights(path: Path, cell_id: str) -> list[tuple[str, Rollout]]:
        if not path.is_file():
            raise DataFileError(f"the saved flights {path} are missing; {RECOMPUTE}")
        try:
            doc: dict[str, Any] = json.loads(path.read_text())
            rollouts = [Rollout.from_dict(d) for d in doc["rollouts"]]
            kinds = [str(k) for k in doc["records"]]
            if doc["cell_id"] != cell_id or len(kinds) != len(rollouts):
                raise ValueError("cell id or record list does not match")
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as exc:
            raise DataFileError(f"the saved flights {path} are damaged ({type(exc).__name__}: "
                                f"{exc}); {RECOMPUTE}") from None
        return list(zip(kinds, rollouts))

    def flight(self, row: pd.Series) -> Rollout:
        """The saved rollout of one "eval" or "coverage" row of the results table."""
        for kind, r in self.flights(str(row["cell_id"])):
            if kind == row["record"] and np.isclose(r.wind_level, float(row["wind_level"])):
                return r
        raise DataFileError(f"{self.flights_path(str(row['cell_id']))} holds no {row['record']} "
                            f"flight at w/Wmax {float(row['wind_level']):+g}; {RECOMPUTE}")
