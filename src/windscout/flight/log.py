"""The flight log of `windscout fly`: one row per step, kept up to the last step flown even
when a flight stops on a fault, as Parquet; and its figure (the path over the field, and the
energy of every leg as the world model predicted it beside what the backend measured).

Columns (`COLUMNS`): `flight` (index in the run), `wind_level`, `layout`, `step` (1, 2, ...),
`seq` (the pipeline's sequence number of the move, 0 when nothing was flown), `cell`,
`action`, `action_name`, `x_m`, `y_m`, `z_m` (the cell reached, its centre), `flown_x_m`,
`flown_y_m`, `flown_z_m` (the vehicle's true position at the last frame point of the leg, NaN
when nothing was flown), `flown_time_s` (the backend's clock there, s since take-off),
`attitude_qx`...`attitude_qw` (the vehicle's attitude there, body to world), `wind_x_mps`,
`wind_y_mps`, `wind_z_mps` (the wind the backend measured there), `battery_pct` (the world
model's battery after the step),
`predicted_pct` (the move's energy, battery percent, `world.dynamics.step`'s),
`measured_pct` (what the backend measured for the leg, battery percent),
`predicted_total_pct`, `measured_total_pct`, `measured_wh` (since take-off), `reward`,
`new_labels` (new labels credited by the step), `detections` (detections of the move),
`detections_x_m`, `detections_y_m` (their ground positions, lists), `vision_new` (the labels
the vision process counted new: the same as new_labels), `frames`, `flight_s` (the backend's
leg), `vision_s` (the detector on the leg's frames), `step_s` (the planner's whole step, with
every wait), `termination` (how the flight ended, on its last step; "" before).

The journal. A recorder given a `journal` file appends every step to it as it is recorded,
one JSON line per step (and a line per finished flight: its rollout and measured energy),
each line written to the file with one `write` system call: a planner killed outright
(SIGKILL, a crash) leaves every finished step on disk (the kernel holds what was written;
a power cut is another matter: the lines are not fsynced one by one, only when a flight
ends). `FlightRecorder.from_journal` reads it back (a last line cut short by the crash is
dropped), the same rows, flights and measured energy, so the Parquet log can be written from
it: `windscout fly recover --out DIR` does (`flight.run.recover_run`). Format: a first line
`{"windscout_flight_journal": 1, "columns": [...], "meta": {...}}`, then `{"step": {row}}`
and `{"flight": rollout, "measured": {...}}` lines (NaN written as JSON's NaN).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError
from windscout.files import atomic_write, write_figure
from windscout.flight.backend import Telemetry
from windscout.world.dynamics import JOULES_PER_WH, WorldTables
from windscout.world.grid import ACTION_NAMES
from windscout.world.rollout import Rollout

COLUMNS = ("flight", "wind_level", "layout", "step", "seq", "cell", "action", "action_name",
           "x_m", "y_m", "z_m", "flown_x_m", "flown_y_m", "flown_z_m", "flown_time_s",
           "attitude_qx", "attitude_qy", "attitude_qz", "attitude_qw", "wind_x_mps",
           "wind_y_mps", "wind_z_mps", "battery_pct", "predicted_pct", "measured_pct",
           "predicted_total_pct", "measured_total_pct", "measured_wh", "reward", "new_labels",
           "detections", "detections_x_m", "detections_y_m", "vision_new", "frames",
           "flight_s", "vision_s", "step_s", "termination")


JOURNAL_VERSION = 1


_TEXT_COLUMNS = ("action_name", "termination")
_LIST_COLUMNS = ("detections_x_m", "detections_y_m")


def _journal_line(raw: bytes, where: str) -> dict:
    """One whole line of a journal as its JSON object (ConfigError naming it otherwise)."""
    try:
        record = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        raise ConfigError(f"{where} is not a flight journal line (JSON); the file is "
                          "damaged") from None
    if not isinstance(record, dict):
        raise ConfigError(f"{where} is {type(record).__name__} JSON, not a flight journal "
                          "line (an object); the file is damaged")
    return record


def _journal_step(row: Any, where: str) -> dict:
    """A journal's step row, checked: an object of exactly `COLUMNS`, texts, lists of
    numbers and numbers where the log has them."""
    if not isinstance(row, dict) or set(row) != set(COLUMNS):
        raise ConfigError(f"{where}: a step that is not a row of the flight log's columns; "
                          "the file is damaged")
    for name, value in row.items():
        if name in _TEXT_COLUMNS:
            ok = isinstance(value, str)
        elif name in _LIST_COLUMNS:
            ok = isinstance(value, list) and all(_is_number(v) for v in value)
        else:
            ok = _is_number(value)
        if not ok:
            raise ConfigError(f"{where}: step column {name} holds {value!r}; the file is "
                              "damaged")
    if not isinstance(row["flight"], int) or row["flight"] < 0:
        raise ConfigError(f"{where}: step column flight holds {row['flight']!r}; the file is "
                          "damaged")
    return row


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _plain(value: Any) -> Any:
    """numpy scalars as the Python numbers JSON writes."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} to the flight journal")


class FlightRecorder:
    """Collects the steps of the flights of one `fly` run (`begin` per flight, `add` per
    step, `finish` with the flight's rollout) and writes them (`write`).

    `journal`: a file to append every step to as it is recorded (see the module docstring;
    it must not exist yet); `meta`: what to say about the run in its first line (JSON
    data: the scenario, the agent, the backend...). `close` closes it; `discard` closes and
    deletes it (once the Parquet log is written)."""

    def __init__(self, journal: str | Path | None = None,
                 meta: dict[str, Any] | None = None) -> None:
        self.rows: list[dict] = []
        self.flights: list[Rollout] = []
        self.measured: list[dict] = []  # per finished flight: the backend's energy
        self._flight = -1
        self._predicted = 0.0
        self._measured_pct = 0.0
        self._measured_j = 0.0
        self._battery_j = 0.0
        self._tables: WorldTables | None = None
        self.meta = dict(meta or {})
        self.cut_short = 0  # bytes of a last journal line cut short (`from_journal`)
        self.journal = None if journal is None else Path(journal)
        self._fd: int | None = None
        if self.journal is not None:
            try:
                self._fd = os.open(self.journal, os.O_WRONLY | os.O_CREAT | os.O_EXCL
                                   | os.O_APPEND, 0o666)
            except FileExistsError:
                raise ConfigError(f"the flight journal {self.journal} exists already (a run "
                                  "that did not finish?); recover it or delete it") from None
            self._append({"windscout_flight_journal": JOURNAL_VERSION,
                          "columns": list(COLUMNS), "meta": self.meta})

    def _append(self, record: dict) -> None:
        """One line of the journal, in one write (nothing when there is no journal)."""
        if self._fd is None:
            return
        line = (json.dumps(record, default=_plain) + "\n").encode()
        while line:  # a regular file takes it whole; a short write would go on
            line = line[os.write(self._fd, line):]

    def close(self) -> None:
        """Flush the journal to disk and close it (the recorder keeps its rows)."""
        if self._fd is not None:
            os.fsync(self._fd)
            os.close(self._fd)
            self._fd = None

    def discard(self) -> None:
        """Close and delete the journal (its steps are in the Parquet log now)."""
        self.close()
        if self.journal is not None:
            self.journal.unlink(missing_ok=True)

    @classmethod
    def from_journal(cls, path: str | Path) -> FlightRecorder:
        """The recorder of a journal: its rows, finished flights and their measured energy
        (`meta` as written; no journal of its own). Only whole lines are read: the bytes
        after the last newline are a line the writer was killed in the middle of, left out
        (`cut_short` holds how many bytes; nothing of a line is ever guessed). Any other bad
        line (not UTF-8, not JSON, not an object of the journal's form) is an error naming it.
        """
        from windscout.world.rollout import Rollout

        path = Path(path)
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise ConfigError(f"no flight journal at {path}; give the --out folder of a "
                              "`windscout fly` run that did not finish") from None
        if not data:
            raise ConfigError(f"{path} is empty: the run stopped before its first line")
        whole, newline, rest = data.rpartition(b"\n")
        lines = whole.split(b"\n") if newline else []
        if not lines:
            raise ConfigError(f"{path} holds no whole line (no newline in its {len(data)} "
                              "bytes): the run stopped while writing its first")
        recorder = cls()
        recorder.cut_short = len(rest)
        for n, raw in enumerate(lines):
            where = f"{path} line {n + 1}"
            record = _journal_line(raw, where)
            if n == 0:
                if record.get("windscout_flight_journal") != JOURNAL_VERSION:
                    raise ConfigError(f"{path} is not a windscout flight journal (version "
                                      f"{JOURNAL_VERSION})")
                if record.get("columns") != list(COLUMNS):
                    raise ConfigError(f"{path} has other columns than this windscout's "
                                      "flight log; read it with the version that wrote it")
                meta = record.get("meta", {})
                if not isinstance(meta, dict):
                    raise ConfigError(f"{where}: its meta is not an object; the file is damaged")
                recorder.meta = meta
            elif "step" in record:
                recorder.rows.append(_journal_step(record["step"], where))
            elif "flight" in record:
                flight, measured = record.get("flight"), record.get("measured")
                termination = record.get("termination", "")
                if not (isinstance(flight, dict) and isinstance(measured, dict)
                        and isinstance(termination, str)):
                    raise ConfigError(f"{where}: a flight line needs its flight and measured "
                                      "objects; the file is damaged")
                try:
                    rollout = Rollout.from_dict(flight)
                except (TypeError, ValueError) as exc:
                    raise ConfigError(f"{where}: not a flight record ({exc}); the file is "
                                      "damaged") from None
                steps = [r for r in recorder.rows if r["flight"] == len(recorder.flights)]
                if steps and not steps[-1]["termination"]:
                    steps[-1]["termination"] = termination
                recorder.flights.append(rollout)
                recorder.measured.append(measured)
            else:
                raise ConfigError(f"{where}: neither a step nor a flight")
        return recorder

    def begin(self, tables: WorldTables, take_off: Telemetry) -> None:
        self._flight += 1
        self._tables = tables
        self._predicted = 0.0
        self._start_pct = float(take_off.energy_pct)
        self._start_j = float(take_off.energy_j)
        self._measured_pct = self._start_pct
        self._measured_j = self._start_j

    def add(self, env, cell: int, action: int, reward: float, info: dict, flown,
            step_s: float) -> None:
        """One step: the env after it, the move (cell, action) taken from, and what the
        pipeline brought back (`flown`, None when nothing was flown)."""
        tables = self._tables
        self._predicted += float(info["energy"])
        measured_pct = 0.0
        nan3 = (math.nan, math.nan, math.nan)
        flown_xyz, wind, quat, at_s = nan3, nan3, nan3 + (math.nan,), math.nan
        positions = np.zeros((0, 2))
        if flown is not None and flown.telemetry is not None:
            t = flown.telemetry
            measured_pct = float(t.energy_pct) - self._measured_pct
            self._measured_pct = float(t.energy_pct)
            self._measured_j = float(t.energy_j)
            flown_xyz = tuple(float(v) for v in t.position_m)
            wind = tuple(float(v) for v in t.wind_mps)
            quat = tuple(float(v) for v in t.attitude_quat)
            at_s = float(t.time_s)
            positions = flown.positions_m
        x, y, z = (float(v) for v in tables.grid.centres_m[env.state.cell])
        self.rows.append({
            "flight": self._flight, "wind_level": tables.wind_level, "layout": tables.layout,
            "step": env.state.steps, "seq": flown.seq if flown is not None else 0,
            "cell": int(cell), "action": int(action),
            "action_name": ACTION_NAMES[action] if 0 <= action < len(ACTION_NAMES) else "",
            "x_m": x, "y_m": y, "z_m": z,
            "flown_x_m": flown_xyz[0], "flown_y_m": flown_xyz[1], "flown_z_m": flown_xyz[2],
            "flown_time_s": at_s, "attitude_qx": quat[0], "attitude_qy": quat[1],
            "attitude_qz": quat[2], "attitude_qw": quat[3],
            "wind_x_mps": wind[0], "wind_y_mps": wind[1], "wind_z_mps": wind[2],
            "battery_pct": float(info["battery"]), "predicted_pct": float(info["energy"]),
            "measured_pct": measured_pct, "predicted_total_pct": self._predicted,
            "measured_total_pct": self._measured_pct - self._start_pct,
            "measured_wh": (self._measured_j - self._start_j) / JOULES_PER_WH,
            "reward": float(reward), "new_labels": int(info["new_detections"]),
            "detections": len(positions),
            "detections_x_m": positions[:, 0].tolist(), "detections_y_m": positions[:, 1].tolist(),
            "vision_new": flown.vision_new if flown is not None else 0,
            "frames": flown.frames if flown is not None else 0,
            "flight_s": flown.flight_s if flown is not None else 0.0,
            "vision_s": flown.vision_s if flown is not None else 0.0,
            "step_s": float(step_s), "termination": info["termination"] or "",
        })
        self._append({"step": self.rows[-1]})

    def finish(self, flight: Rollout) -> None:
        """The flight ended: its rollout, and the energy the backend measured beside it."""
        self.flights.append(flight)
        steps = [r for r in self.rows if r["flight"] == self._flight]
        if steps and not steps[-1]["termination"]:
            steps[-1]["termination"] = flight.termination
        self.measured.append({
            "rollout": len(self.flights) - 1,
            "energy_pct": self._measured_pct - self._start_pct,
            "energy_wh": (self._measured_j - self._start_j) / JOULES_PER_WH,
            "energy_pct_per_step": [r["measured_pct"] for r in steps]})
        if self._fd is not None:
            # The last step's termination is filled in now: the journal says it again.
            self._append({"flight": flight.as_dict(), "measured": self.measured[-1],
                          "termination": steps[-1]["termination"] if steps else ""})
            os.fsync(self._fd)

    def frame(self) -> pd.DataFrame:
        """The steps so far as one table (the columns of `COLUMNS`)."""
        return pd.DataFrame(self.rows, columns=list(COLUMNS))

    def write(self, path: str | Path) -> Path:
        """The flight log as Parquet (atomically)."""
        frame = self.frame()
        return atomic_write(path, lambda tmp: frame.to_parquet(tmp, index=False))


def flight_figure(path: str | Path, cfg: ScenarioConfig, flight: Rollout, steps: pd.DataFrame,
                  backend: str) -> Path:
    """One flight: its path over the field (the house map, `viz.draw_map`, with the positions
    the backend measured at the end of each leg) and the energy of every leg, predicted by the
    world model beside the backend's measurement. PNG at `path`."""
    from windscout.viz import battery_scale, draw_map, pyplot

    plt = pyplot()
    fig, (ax_map, ax_energy) = plt.subplots(1, 2, figsize=(11.5, 5.0), constrained_layout=True,
                                            gridspec_kw={"width_ratios": [1.0, 1.25]})
    flown = steps[steps["frames"] > 0]  # where the backend says the vehicle was, leg ends
    ax_map.plot(flown["flown_x_m"], flown["flown_y_m"], "o", ms=3.5, mfc="white", mec="0.1",
                mew=0.8, zorder=6, label="measured leg ends")
    draw_map(ax_map, cfg, flight.layout, flight.wind_level, [(backend, flight, "-")])
    ax_map.set_title(f"{flight.detected}/{flight.goals} found, {flight.steps} steps, "
                     f"{flight.termination}", fontsize=9)
    fig.colorbar(battery_scale(), ax=ax_map, shrink=0.7, label="battery left (%)")
    legs = steps[steps["frames"] > 0]
    x = np.arange(1, len(legs) + 1)
    width = 0.4
    ax_energy.bar(x - width / 2, legs["predicted_pct"], width, label="predicted (world model)",
                  color="#4c72b0")
    ax_energy.bar(x + width / 2, legs["measured_pct"], width, label=f"flown ({backend})",
                  color="#dd8452")
    ax_energy.set_xlabel("leg")
    ax_energy.set_ylabel("energy of the leg (% battery)")
    total_p, total_m = legs["predicted_pct"].sum(), legs["measured_pct"].sum()
    ax_energy.set_title(f"energy per leg: predicted {total_p:.1f} %, flown {total_m:.1f} %",
                        fontsize=9)
    ax_energy.legend(fontsize=8)
    ax_energy.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{cfg.name}: {backend} flight at wind {flight.wind_level:+g}, layout "
                 f"{flight.layout}", fontsize=11)
    out = write_figure(path, fig, dpi=110)
    plt.close(fig)
    return out
