"""Experiments (issue 4): the runner's resumability and backends, bad experiment files, and
the quick reproduction end to end; the store's saved agents and flights, which analyses read
instead of training or flying again (issue 6)."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from tests import failing_cell
from windscout.agents.io import load_agent
from windscout.cli import main as cli_main
from windscout.errors import ConfigError, DataFileError
from windscout.experiments.analyses import ANALYSES
from windscout.experiments.analyses.sections import analyse
from windscout.experiments.claims import BY_ID, THRESHOLD_FROM
from windscout.experiments.runner import run_experiment
from windscout.experiments.spec import load_experiment, shipped_experiments
from windscout.experiments.store import ResultStore

SMALL = """
name: small
title: small test experiment
analysis: planar
scenario: planar-5x5
algorithms: [q, sarsa]
winds: [1.0]
seeds: 3
episodes: 40
options: {schedule: constant, epsilon: 0.1}
"""


@pytest.fixture
def small(tmp_path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    return path


def _sorted(table: pd.DataFrame) -> pd.DataFrame:
    return table.sort_values(["cell_id", "record", "episode"], kind="stable").reset_index(
        drop=True)


def test_every_shipped_experiment_validates():
    assert set(shipped_experiments()) >= {"planar", "sparse", "altitude", "altitude-paths",
                                          "exploration"}
    for name in shipped_experiments():
        exp = load_experiment(name)
        assert len(exp.cells(quick=True)) <= len(exp.cells())


@pytest.mark.parametrize(("change", "pattern"), [
    (("scenario: planar-5x5", "scenario: nowhere"), "unknown scenario 'nowhere'"),
    (("algorithms: [q, sarsa]", "algorithms: [q, dqn]"), r"unknown algorithm\(s\) \['dqn'\]"),
    (("seeds: 3", "seeds: -2"), "seeds count must be at least 1"),
    (("episodes: 40", "episodes: 40\noverrides: {world.strat: [0, 0, 0]}"),
     "unknown override key 'world.strat'"),
    (("episodes: 40", "episodes: 40\nbogus: 1"), "bogus: unknown field"),
    (("options: {schedule: constant, epsilon: 0.1}", "options: {schedule: sometimes}"),
     "unknown schedule 'sometimes'"),
    (("options: {schedule: constant, epsilon: 0.1}", "options: {shedule: constant}"),
     r"options \['shedule'\]: known are"),
    (("options: {schedule: constant, epsilon: 0.1}", "options: {alpha: 2}"),
     r"variant default: training settings: alpha: must be in \(0, 1\], got 2"),
    (("winds: [1.0]", "winds: [.nan]"), "winds.0: must be a finite number"),
    (("analysis: planar", "analysis: planer"),
     "unknown analysis 'planer'; allowed: planar, sparse, altitude, altitude-paths, "
     "exploration, none"),
    (("episodes: 40", "episodes: 40\nquick: {seeds: -1}"), "quick.seeds: .*at least 1"),
])
def test_bad_experiment_file_fails_before_any_work(tmp_path, change, pattern, monkeypatch,
                                                   capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(SMALL.replace(*change))
    with pytest.raises(ConfigError, match=pattern):
        load_experiment(path)
    out = tmp_path / "out"
    # The command's own entry point, in process (a subprocess per case costs seconds of
    # imports; tests/test_agents_cli.py runs the real executable's error path).
    monkeypatch.setattr(sys, "argv", ["windscout", "experiment", str(path), "--out", str(out)])
    with pytest.raises(SystemExit) as exit_:
        cli_main()
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.startswith("error: ") and err.count("\n") == 1, err
    assert not out.exists()  # nothing started


def test_rerun_skips_finished_cells_and_gives_the_same_table(small, tmp_path):
    exp = load_experiment(small)
    first, report = run_experiment(exp, tmp_path, workers=1)
    assert len(report.ran) == 6 and not report.failed
    again, report2 = run_experiment(exp, tmp_path, workers=1)
    assert report2.ran == [] and len(report2.skipped) == 6
    pd.testing.assert_frame_equal(first, again)
    assert set(first["record"]) == {"episode", "eval", "coverage"}


def test_kill_half_way_then_resume_matches_uninterrupted(small, tmp_path):
    reference, _ = run_experiment(load_experiment(small), tmp_path / "clean", workers=1)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "windscout", "experiment", str(small), "--out", str(out),
           "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    cells = out / "small" / "cells"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(cells.glob("[!.]*.parquet"))) < 2:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = {p.name: p.stat().st_mtime_ns for p in cells.glob("[!.]*.parquet")}
    assert 2 <= len(done_before) < 6, "the kill should land half-way"
    resumed, report = run_experiment(load_experiment(small), out, workers=1)
    assert len(report.skipped) == len(done_before)  # finished cells are not recomputed
    for name, mtime in done_before.items():
        assert (cells / name).stat().st_mtime_ns == mtime
    pd.testing.assert_frame_equal(_sorted(reference.drop(columns=[])), _sorted(resumed))


def test_a_failing_cell_is_retried_once_and_loses_nothing(small, tmp_path):
    exp = load_experiment(small)
    table, report = run_experiment(exp, tmp_path, workers=1, cell=failing_cell.run_cell)
    assert len(report.failed) == 3  # the sarsa cells always fail
    assert all("deliberate" in v for v in report.failed.values())
    assert len(report.ran) == 3 and set(table["algo"]) == {"q"}
    store = ResultStore(tmp_path / "small")
    assert sum(store.done(c) for c in exp.cells()) == 3


@pytest.mark.parametrize(("backend", "workers"), [("local", 1), ("local", 2), ("ray", 2)])
def test_a_cell_failing_once_is_retried_once_and_lands(small, tmp_path, monkeypatch,
                                                        backend, workers):
    if backend == "ray":
        pytest.importorskip("ray")
    small.write_text(SMALL.replace("seeds: 3", "seeds: 1"))
    attempts = tmp_path / "attempts"
    attempts.mkdir()
    monkeypatch.setenv(failing_cell.ATTEMPTS_DIR, str(attempts))
    exp = load_experiment(small)
    table, report = run_experiment(exp, tmp_path / "out", backend=backend, workers=workers,
                                   cell=failing_cell.flaky_cell)
    assert not report.failed and len(report.ran) == 2
    assert set(table["algo"]) == {"q", "sarsa"}
    assert sorted(len(p.read_text().splitlines()) for p in attempts.iterdir()) == [2, 2]


def test_local_process_pool_and_ray_give_identical_results(small, tmp_path):
    pytest.importorskip("ray")
    exp = load_experiment(small)
    local, _ = run_experiment(exp, tmp_path / "local", workers=2)
    ray_table, report = run_experiment(exp, tmp_path / "ray", backend="ray", workers=2)
    assert not report.failed
    pd.testing.assert_frame_equal(local, ray_table)


def test_quick_reproduction_end_to_end(tmp_path):
    from windscout.experiments.reproduce import reproduce

    claims_json = tmp_path / "claims.json"
    md, html, reports, wall = reproduce(tmp_path, quick=True, json_path=claims_json,
                                        readme_block=tmp_path / "readme.md")
    assert not any(r.failed for r in reports.values())
    _check_report(md, html, tmp_path)
    _check_claims_json(claims_json, md)
    first = md.read_text()
    with pytest.MonkeyPatch.context() as patch:  # the report again: no training, no flying
        _forbid_training_and_flying(patch)
        md, html, reports, _ = reproduce(tmp_path, quick=True, json_path=claims_json)
    assert all(not r.ran and not r.rerun for r in reports.values())
    _check_report(md, html, tmp_path)
    claims = [line for line in first.splitlines() if line.startswith("| 4.")]
    assert claims == [line for line in md.read_text().splitlines() if line.startswith("| 4.")]
    readme = (tmp_path / "readme.md").read_text()  # the README block: the tally in words
    counts = [int(n) for n in re.findall(r"(\d+) (?:holds?|are|is)\b", readme)]
    assert readme.count("Of the paper's 35 claims, ") == 1 and sum(counts) == len(BY_ID)
    results = tmp_path / "docs" / "results.md"  # each claim, then every row, beside it
    tally = [line for line in claims if line.split(" | ")[0][2:] in BY_ID]
    assert len(tally) >= 24 and all(line in results.read_text() for line in tally)
    rows = [line for line in claims if line not in tally]
    assert all(line.split(" | ")[0] + " |" in results.read_text() for line in rows)
    # written again from the finished store: neither file changes
    before = readme, results.read_text()
    with pytest.MonkeyPatch.context() as patch:
        _forbid_training_and_flying(patch)
        reproduce(tmp_path, quick=True, readme_block=tmp_path / "readme.md")
    assert ((tmp_path / "readme.md").read_text(), results.read_text()) == before


def _check_report(md: Path, html: Path, tmp_path: Path) -> None:
    text = md.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| 4.")]
    assert len(rows) >= 25
    for row in rows:
        ours = row.split("|")[5]
        assert any(ch.isdigit() for ch in ours) and "n/a" not in ours, row
    # a quick report says on every section that its verdicts are indicative only
    sections = text.split("\n## ")[1:]
    assert sections and all("indicative only" in s for s in sections)
    assert html.read_text().count("data:image/png;base64,") >= 5
    figures = list((tmp_path / "figures").glob("*.png"))
    # a quick report draws PNGs only (`figures.EXTRAS`); the full one adds an SVG of each
    # and the flight GIF
    assert len(figures) >= 8
    assert not [*(tmp_path / "figures").glob("*.svg"), *(tmp_path / "figures").glob("*.gif")]
    assert (tmp_path / "figures" / "drag_theta.png").exists()


def _check_claims_json(path: Path, md: Path) -> None:
    from windscout.experiments.stats import HOLDS, VERDICTS

    doc = json.loads(path.read_text())
    rows = doc["claims"]
    assert doc["quick"] is True and len(rows) >= 25
    keys = {"id", "section", "claim", "paper", "ours", "ci_low", "ci_high", "unit", "verdict",
            "note", "paper_claim", "threshold_from", "context"}
    assert all(keys <= set(r) for r in rows)
    assert all(r["paper_claim"] in BY_ID and r["threshold_from"] in THRESHOLD_FROM
               for r in rows)
    # the paper's claims, each with a verbatim quote (tests/test_paper_design.py) and the
    # verdict of its headline row
    paper = {c["id"]: c for c in doc["paper_claims"]}
    assert len([c for c in paper if BY_ID[c].section.startswith("4")]) >= 24
    by_id = {r["id"]: r for r in rows}
    for c in paper.values():
        assert c["quote"] == BY_ID[c["id"]].quote
        assert c["verdict"] == by_id[c["headline"]]["verdict"], c  # quick runs measure all
    battery = by_id["4.4-battery"]  # the calm sweep flown through the env's step
    assert battery["unit"] == "share" and battery["sweep_end"] == "plan_done"
    assert 0.95 <= battery["value"] <= 1.0
    assert doc["seed_dependent"] and set(doc["seed_dependent"]) <= set(by_id)
    assert len({r["id"] for r in rows}) == len(rows)
    assert sum(doc["counts"].values()) == len(rows)
    text = md.read_text()
    for r in rows:
        assert r["verdict"] in VERDICTS
        assert f"| {r['id']} |" in text and f"**{r['verdict']}**" in text
        if r["ci_low"] is not None:
            assert r["ci_low"] <= r["value"] <= r["ci_high"], r
        if r["verdict"] == HOLDS and r["tolerance"].startswith(">"):
            assert r["ci_low"] > float(r["tolerance"][2:]), r  # never holds across the line
    # the §4.4 rows compare with the stated sweep; the other axes and the 20-minute battery
    # (in quick runs too) are context columns on the same row, not rows
    ids = {r["id"] for r in rows}
    assert {"4.4-objects-q-w1", "4.4-objects-q-w0.5"} <= ids
    assert {"sweep y", "sweep best", "battery 20min"} <= set(by_id["4.4-objects-q-w1"]["context"])
    # §4.3 "converges slower" where convergence is defined: the fixed-layout pair
    assert "4.3-slower-3d-fixed" in ids
    # "the RL path is optimal" at all five winds, for the paper's state and --state found
    assert {f"4.1-optimal-{state}-w{w:g}" for state in ("paper", "found")
            for w in (-1, -0.5, 0, 0.5, 1)} <= ids


def test_cells_save_their_agent_and_every_flight(two_cells):
    exp, table, out = two_cells
    store = ResultStore.of(exp, out)
    for cell in exp.cells():
        rows = table[table["cell_id"] == cell.id]
        saved = load_agent(store.agent_path(cell.id))
        assert saved.complete and saved.settings["algo"] == cell.algo
        doc = json.loads(store.flights_path(cell.id).read_text())
        assert doc["cell_id"] == cell.id and doc["records"] == ["eval", "coverage"]
        for (_, row), record in zip(rows[rows["record"] != "episode"].iterrows(),
                                    doc["rollouts"]):
            flight = store.flight(row)
            assert flight.as_dict() == record
            assert flight.path == json.loads(row["path"])
            assert len(flight.battery_pct) == len(flight.path) == len(flight.detections) + 1
            assert flight.battery_pct[-1] == pytest.approx(row["battery_end"])
            assert flight.energy == pytest.approx(row["energy"])


def _forbid_training_and_flying(monkeypatch) -> None:
    """Every way a report could train an agent or fly a path raises."""
    from windscout.agents import evaluate, training
    from windscout.env import SurveyEnv
    from windscout.experiments import cells
    from windscout.planners import coverage

    def forbidden(*args, **kwargs):
        raise AssertionError("an analysis over finished cells trained or flew")

    for module, name in ((training, "train"), (evaluate, "evaluate"), (evaluate, "rollout"),
                         (coverage, "fly_coverage"), (cells, "train"), (cells, "evaluate"),
                         (cells, "fly")):
        monkeypatch.setattr(module, name, forbidden)
    monkeypatch.setattr(SurveyEnv, "step", forbidden)


def test_a_rerun_over_finished_cells_trains_and_flies_nothing(small, tmp_path, monkeypatch):
    exp = load_experiment(small)
    first, _ = run_experiment(exp, tmp_path, workers=1)
    _forbid_training_and_flying(monkeypatch)
    again, report = run_experiment(exp, tmp_path, workers=1)
    assert report.ran == [] and not report.rerun
    pd.testing.assert_frame_equal(first, again)
    section = analyse(exp, again, ResultStore.of(exp, tmp_path), tmp_path / "figures")
    names = {p.name for p in section.figures}
    assert {"planar_paths.png", "planar_policy.png", "planar_flight.gif"} <= names
    assert section.claims


@pytest.fixture(scope="module")
def _two_cells_once(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("two-cells")
    (folder / "small.yaml").write_text(SMALL.replace("seeds: 3", "seeds: 1"))
    run_experiment(load_experiment(folder / "small.yaml"), folder / "out", workers=1)
    return folder


@pytest.fixture
def two_cells(_two_cells_once, tmp_path):
    """A finished store of two cells (q, sarsa), a fresh copy per test: (exp, table, out)."""
    shutil.copytree(_two_cells_once, tmp_path, dirs_exist_ok=True)
    exp = load_experiment(tmp_path / "small.yaml")
    return exp, pd.read_parquet(tmp_path / "out" / exp.name / "results.parquet"), tmp_path / "out"


def _damage(store: ResultStore, cell_id: str, which: str, how: str) -> Path:
    path = {"agent": store.agent_path, "flights": store.flights_path,
            "rows": lambda i: store.cells_dir / f"{i}.parquet"}[which](cell_id)
    if how == "missing":
        path.unlink()
    else:
        path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
    return path


@pytest.mark.parametrize("how", ["missing", "truncated"])
@pytest.mark.parametrize("which", ["agent", "flights", "rows"])
def test_a_damaged_cell_is_run_again_not_used(two_cells, which, how):
    exp, first, out = two_cells
    keep, cell = exp.cells()
    path = _damage(ResultStore.of(exp, out), cell.id, which, how)
    again, report = run_experiment(exp, out, workers=1)
    assert report.ran == [cell.label] and report.skipped == [keep.label]
    if which != "rows" or how != "missing":
        assert str(path) in report.rerun[cell.label]
    pd.testing.assert_frame_equal(first, again)


def test_a_sealed_cell_is_known_finished_without_parsing_and_one_byte_breaks_the_seal(
        two_cells, monkeypatch):
    exp, first, out = two_cells
    store = ResultStore.of(exp, out)
    a, b = exp.cells()
    assert (store.cells_dir / a.id / "seal.json").is_file()  # written with the cell

    def no_parsing(*_):
        raise AssertionError("a sealed cell was parsed")

    monkeypatch.setattr(ResultStore, "read", no_parsing)
    assert store.problem(a) is None and store.problem(b) is None
    monkeypatch.undo()
    # a flipped byte keeps the size; the seal no longer matches, the full check runs and fails
    path = store.agent_path(a.id)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    assert ResultStore.of(exp, out).problem(a) is not None
    again, report = run_experiment(exp, out, workers=1)
    assert report.ran == [a.label] and report.skipped == [b.label]
    pd.testing.assert_frame_equal(first, again)


def test_flights_of_another_cell_are_not_used(two_cells):
    exp, _, out = two_cells
    store = ResultStore.of(exp, out)
    a, b = exp.cells()
    doc = json.loads(store.flights_path(b.id).read_text()) | {"cell_id": a.id}
    store.flights_path(a.id).write_text(json.dumps(doc))
    assert "no longer matches" in store.problem(a)  # the seal sees the file changed
    (store.cells_dir / a.id / "seal.json").unlink()  # as a store written before seals:
    assert "does not hold the flights" in store.problem(a)  # the full check sees it too
    _, report = run_experiment(exp, out, workers=1)
    assert report.ran == [a.label]


@pytest.mark.parametrize("which", ["agent", "flights"])
@pytest.mark.parametrize("how", ["missing", "truncated"])
def test_reading_a_damaged_artefact_names_the_file_and_what_to_do(two_cells, which, how):
    exp, table, out = two_cells
    store = ResultStore.of(exp, out)
    cell = exp.cells()[0]
    path = _damage(store, cell.id, which, how)
    with pytest.raises(DataFileError) as err:
        if which == "agent":
            store.agent(cell.id)
        else:
            store.flight(table[(table["cell_id"] == cell.id) & (table["record"] == "eval")].iloc[0])
    message = str(err.value)
    assert str(path) in message and "run the experiment again" in message
    assert "\n" not in message


def test_every_analysis_of_the_shipped_experiments_is_registered():
    assert set(ANALYSES) >= {load_experiment(n).analysis for n in shipped_experiments()}


def test_a_sweep_is_flown_once_per_layout_and_equals_fly_coverage(tmp_path, monkeypatch):
    """The cells' sweeps (`cells.sweep_flights`) are `fly_coverage`'s flights; "best" is the
    x or the y sweep, and another cell on the same layout reads them without flying."""
    from windscout.config import load_scenario
    from windscout.experiments import cells
    from windscout.planners.coverage import fly_coverage

    cfg = load_scenario("planar-5x5")
    first = cells.sweep_flights(cfg, 1.0, 0, ["x", "y", "best"], str(tmp_path))
    for axis in ("x", "y", "best"):
        assert first[axis].as_dict() == fly_coverage(cfg, 1.0, 0, axis=axis).as_dict()
    assert first["best"] is first["x"] or first["best"] is first["y"]

    def forbidden(*args, **kwargs):
        raise AssertionError("a sweep shared by the cells of a layout was flown again")

    monkeypatch.setattr(cells, "fly", forbidden)
    again = cells.sweep_flights(cfg, 1.0, 0, ["x", "y", "best"], str(tmp_path))
    assert {a: r.as_dict() for a, r in again.items()} == {
        a: r.as_dict() for a, r in first.items()}
    with pytest.raises(AssertionError, match="flown again"):  # another wind: not shared
        cells.sweep_flights(cfg, -1.0, 0, ["x"], str(tmp_path))


def test_the_stores_flight_text_is_json_safe_text():
    """`store.json_text` writes what `json.dumps(json_safe(doc))` writes: NaN and infinity
    as null, numpy numbers as numbers."""
    import numpy as np

    from windscout.experiments.store import json_text
    from windscout.files import json_safe

    clean = {"a": [1, 2.5, [3.0, 4]], "b": np.float64(0.1), "c": np.int64(7), "d": None}
    dirty = clean | {"e": [1.0, float("nan")], "f": np.float32("inf")}
    for doc in (clean, dirty):
        assert json_text(doc) == json.dumps(json_safe(doc))
    assert json.loads(json_text(dirty))["e"] == [1.0, None]


def test_the_optimum_of_each_seeds_own_layout(tmp_path, monkeypatch):
    """With `layout_seed_from_seed` every seed flies its own goals (layout index 0 for all):
    the optimality gap compares each flight with the optimum of its own layout, which the
    cells solved (option `optimum`) so that the analysis only reads it."""
    from windscout.experiments.analyses.estimates import with_gap
    from windscout.experiments.shared import optimum
    from windscout.planners import optimum as optimum_module

    path = tmp_path / "own.yaml"
    path.write_text(SMALL.replace("algorithms: [q, sarsa]", "algorithms: [q]").replace(
        "{schedule: constant, epsilon: 0.1}",
        "{schedule: constant, epsilon: 0.1, layout_seed_from_seed: true, optimum: true}\n"
        "overrides: {goals.layout: random, goals.count: 3, goals.cells: null}"))
    exp = load_experiment(path)
    table, _ = run_experiment(exp, tmp_path / "out", workers=1)
    store = ResultStore.of(exp, tmp_path / "out")
    ev = table[table["record"] == "eval"]

    def forbidden(*args, **kwargs):
        raise AssertionError("the analysis solved an optimum the cells had solved")

    monkeypatch.setattr(optimum_module, "optimum_or_reason", forbidden)
    gaps = with_gap(store, ev)
    assert len(gaps) == len(ev) == 3 and set(ev["layout"]) == {0}
    for _, row in gaps.iterrows():
        own = optimum(store, store.agent(row["cell_id"]).cfg, 1.0, 0)
        assert row["opt_energy"] == own["opt_energy"]
    assert gaps["opt_energy"].nunique() > 1  # three layouts, not the first one thrice


def test_the_design_line_names_the_winds_the_cells_fly():
    """A variant with its own winds (altitude's fixed pairs: calm air) shows in the report's
    design line beside the experiment's winds (drawn per episode)."""
    from windscout.experiments.reproduce import design

    text = design(load_experiment("altitude"), False)
    assert "winds all (drawn per episode), +0," in text
    assert "winds +1, +0.5, +0, -0.5, -1, all (drawn per episode)," in design(
        load_experiment("planar"), True)


def _flip_a_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def test_a_rerun_reads_the_sealed_results_table_and_a_changed_one_is_built_again(
        two_cells, monkeypatch):
    """results.parquet is sealed with the cells it holds: a re-run over the same finished
    cells reads it alone (no cell's rows parsed) and gets the same table; a changed byte, a
    lost or stale seal make it build the table from the cells again (and seal it again)."""
    exp, first, out = two_cells
    folder = out / exp.name
    assert (folder / "results.seal.json").is_file()

    import pyarrow.parquet as pq

    reads = []  # the cells' Parquet files parsed
    original = pq.read_table
    monkeypatch.setattr(pq, "read_table", lambda source, **k: (
        reads.append(source) if Path(str(source)).parent == folder / "cells" else None)
        or original(source, **k))
    again, report = run_experiment(exp, out, workers=1)
    assert report.ran == [] and len(report.skipped) == 2
    pd.testing.assert_frame_equal(first, again)
    assert reads == [], "a cell's rows were parsed although results.parquet is sealed"
    for damage in (lambda: _flip_a_byte(folder / "results.parquet"),
                   lambda: (folder / "results.seal.json").unlink(),
                   lambda: (folder / "results.seal.json").write_text(json.dumps(
                       {"cells": [], "file": None}))):
        damage()
        reads.clear()
        rebuilt, _ = run_experiment(exp, out, workers=1)
        assert len(reads) == 2  # built from the cells
        pd.testing.assert_frame_equal(first, rebuilt)
        pd.testing.assert_frame_equal(first, pd.read_parquet(folder / "results.parquet"))
        reads.clear()
        run_experiment(exp, out, workers=1)
        assert reads == []  # and sealed again


def test_a_rerun_with_other_cells_does_not_take_the_sealed_table(two_cells):
    """The seal names the cells: the table of a subset of them is built from their rows."""
    exp, first, out = two_cells
    a, _ = exp.cells()
    only_a, report = run_experiment(exp, out, workers=1, cells=[a])
    assert report.skipped == [a.label]
    pd.testing.assert_frame_equal(
        only_a, first[first["cell_id"] == a.id].reset_index(drop=True))


def test_the_fast_parquet_reader_gives_pandas_frame(two_cells, tmp_path):
    """`store.read_parquet` (string columns read dictionary-encoded) returns the frame
    `pd.read_parquet` returns, from a file or its bytes: values, dtypes, nulls, no rows."""
    from windscout.experiments.store import read_parquet

    _, table, out = two_cells
    files = [*sorted((out / "small" / "cells").glob("*.parquet")),
             out / "small" / "results.parquet"]
    odd = tmp_path / "odd.parquet"
    pd.DataFrame({"s": ["x", None, "y"], "none": [None] * 3, "f": [1.0, None, 2.0],
                  "i": [1, 2, 3]}).to_parquet(odd, index=False)
    empty = tmp_path / "empty.parquet"
    table.iloc[:0].to_parquet(empty, index=False)
    for path in [*files, odd, empty]:
        expected = pd.read_parquet(path)
        for source in (path, path.read_bytes()):
            got = read_parquet(source)
            pd.testing.assert_frame_equal(got, expected, check_exact=True)
            assert list(got.dtypes) == list(expected.dtypes)


def test_the_results_table_is_the_concatenation_of_its_cells_rows(two_cells):
    """`ResultStore.table` (number columns filled cell by cell, strings decoded once) gives
    `pd.concat` of the cells' frames: gaps in floats and strings, whole numbers, no rows,
    and cells whose columns differ (whole numbers with a gap: pandas makes them floats)."""
    exp, table, out = two_cells
    cells = exp.cells()
    store = ResultStore.of(exp, out)
    done = {c.id for c in cells}

    def expected() -> pd.DataFrame:
        return pd.concat([pd.read_parquet(store.path(c)) for c in cells], ignore_index=True)

    def check() -> None:
        got = ResultStore.of(exp, out).table(cells, done)
        pd.testing.assert_frame_equal(got, expected(), check_exact=True)
        pd.testing.assert_frame_equal(pd.read_parquet(store.folder / "results.parquet"),
                                      expected(), check_exact=True)

    check()  # the cells as they ran
    odd = [pd.DataFrame({"s": ["x", None, "y"], "f": [1.0, None, 2.0], "i": [1, 2, 3]}),
           pd.DataFrame({"s": [None, "z"], "f": [float("nan"), 4.0], "i": [4, 5]})]
    for frames in (odd, [odd[0], odd[0].iloc[:0]], [odd[0], odd[1].drop(columns="f")],
                   [odd[0], odd[1].assign(i=[None, 5])]):
        for c, frame in zip(cells, frames):
            frame.to_parquet(store.path(c), index=False)
        check()


def test_the_columns_no_analysis_reads_change_no_section(two_cells, tmp_path):
    """`analyses.sections.unread_dropped` (what `reproduce` hands the analyses): the same section as
    the whole table gives; the columns it drops are in the table. (§4.2's own list: the
    full report over a finished store is the same.)"""
    from windscout.experiments.analyses.sections import UNREAD_BY, UNREAD_COLUMNS, unread_dropped

    exp, table, out = two_cells
    assert set(UNREAD_COLUMNS) | {c for cs in UNREAD_BY.values() for c in cs} <= set(
        table.columns)
    store = ResultStore.of(exp, out)
    whole = analyse(exp, table, store, tmp_path / "whole")
    dropped = analyse(exp, unread_dropped(table), store, tmp_path / "dropped")
    assert repr((dropped.text, dropped.tables, dropped.claims)) == repr(
        (whole.text, whole.tables, whole.claims))  # repr: a NaN is equal to itself there


def test_a_reproduction_holds_one_experiments_rows_at_a_time(small, tmp_path, monkeypatch):
    """Issue 26: when `reproduce` analyses an experiment, nothing of an earlier one is left
    in the process: not its table, not its store (the agents and flights it read), not its
    cells' results (a finished future holds its cell's bytes)."""
    import gc
    import weakref

    import windscout.experiments.analyses.sections as sections
    import windscout.experiments.reproduce as rp
    import windscout.experiments.runner as runner

    other = tmp_path / "other.yaml"
    other.write_text(SMALL.replace("name: small", "name: other").replace("seeds: 3", "seeds: 2"))
    queued, seen = [], []
    real_submit, real_analyse = runner.submit, sections.analyse

    def submit(*args, **kwargs):
        queued.append(real_submit(*args, **kwargs))
        return queued[-1]

    def analyse(exp, table, store, out):
        gc.collect()
        assert [ref() for ref in seen] == [None] * len(seen), "an earlier table or store"
        assert all(not futures for futures in queued[:len(seen) // 2 + 1]), [len(f) for f in queued]
        seen.extend([weakref.ref(table), weakref.ref(store)])
        return real_analyse(exp, table, store, out)

    monkeypatch.setattr(rp, "submit", submit)
    monkeypatch.setattr(sections, "analyse", analyse)
    _, _, reports, _ = rp.reproduce(tmp_path / "out", experiments=(str(small), str(other)),
                                    workers=2)
    assert not any(r.failed for r in reports.values())
    assert len(seen) == 4 and len(queued) == 2


def test_a_large_table_is_analysed_once_the_pool_has_closed(small, tmp_path, monkeypatch):
    """A table of more than `reproduce.PARALLEL_ROWS` rows waits for every cell to be saved
    and the pool to close (the workers' memory and its own never add up); a small one is
    analysed while the pool trains the next experiment's cells; the report keeps the order
    asked for."""
    import windscout.experiments.analyses.sections as sections
    import windscout.experiments.reproduce as rp
    from windscout.experiments.shared import POOL

    other = tmp_path / "other.yaml"
    other.write_text(SMALL.replace("small", "other"))
    pools, real = [], sections.analyse
    monkeypatch.setattr(sections, "analyse", lambda exp, *a: pools.append(
        (exp.name, POOL["pool"] is not None)) or real(exp, *a))
    monkeypatch.setattr(rp, "PARALLEL_ROWS", 100)  # small: 3 seeds × 2 algorithms × 40 rows
    md, _, _, _ = rp.reproduce(tmp_path / "out", experiments=(str(small), str(other)),
                               workers=2)
    assert pools == [("small", False), ("other", False)]
    text = md.read_text()
    assert text.index(load_experiment(small).title) < text.index(
        load_experiment(other).title)
    monkeypatch.setattr(rp, "PARALLEL_ROWS", 10**6)
    pools.clear()
    shutil.rmtree(tmp_path / "out")
    rp.reproduce(tmp_path / "out", experiments=(str(small), str(other)), workers=2)
    assert pools == [("small", True), ("other", False)]


def test_a_cells_scenario_from_its_spec_is_the_one_its_agent_saved(two_cells):
    """`ResultStore.scenario` parses a known cell's scenario YAML instead of loading its
    agent: the same resolved scenario; a cell the store was not handed: from its agent."""
    exp, _, out = two_cells
    store = ResultStore.of(exp, out)
    for cell in exp.cells():
        assert ResultStore.of(exp, out).scenario(cell.id) == store.agent(cell.id).cfg
        assert store.problem(cell) is None
        assert store.scenario(cell.id) == store.agent(cell.id).cfg


def test_rows_select_what_a_copy_of_the_table_selects(two_cells):
    """`analyses.rows.Rows` (masks over the table, no copies) selects the rows that copying
    the table variant by variant and selecting again selects: same rows, index and columns."""
    from windscout.experiments.analyses.rows import Rows, episodes_of, episodes_trained, flights_of

    _, table, _ = two_cells
    view = Rows(table)
    for algo in ("q", "sarsa"):
        sub = table[table["algo"] == algo]
        rows = view.where(algo=algo)
        assert len(rows) == len(sub) and rows["seed"].equals(sub["seed"])
        pd.testing.assert_frame_equal(episodes_of(rows, wind=1.0), episodes_of(sub, wind=1.0))
        pd.testing.assert_frame_equal(flights_of(rows, "eval", seed=0),
                                      flights_of(sub, "eval", seed=0))
        assert episodes_trained(rows) == int(episodes_of(sub)["episode"].max()) + 1
    assert flights_of(view, "eval", wind=0.5).empty


def test_scenario_yaml_is_the_pure_python_emitters_text():
    """Cell ids hash the scenario YAML, so the emitter `config.scenario_to_yaml` uses
    (libyaml's, where installed) must write the pure-Python emitter's text: else every
    finished cell of a results folder would count as another cell and run again."""
    import yaml

    from windscout.config import load_scenario, preset_names, scenario_to_yaml
    from windscout.config.yaml_io import _plain
    from windscout.experiments.spec import cell_scenario

    cfgs = [load_scenario(p) for p in preset_names()]
    for name in shipped_experiments():
        exp = load_experiment(name)
        cfgs += [cell_scenario(c.as_dict()) for c in exp.cells()[:: max(1, len(exp.cells()) // 20)]]
    for cfg in cfgs:
        data = cfg.model_dump()
        if cfg.goals.layout == "fixed":
            del data["goals"]["count"]
        assert scenario_to_yaml(cfg) == yaml.dump(_plain(data), Dumper=yaml.SafeDumper,
                                                  sort_keys=False)


def test_a_rerun_with_the_same_cells_and_code_reuses_the_analyses(small, tmp_path):
    """The report's sections are kept beside the figures' stamp: a re-run over the same
    finished cells with the same code writes the same report and claims without analysing
    (nor reading the results tables); a damaged sections file, or other cells, analyse
    again, to the same report."""
    import windscout.experiments.analyses.sections as sections
    import windscout.experiments.reproduce as rp

    out = tmp_path / "out"
    claims = tmp_path / "claims.json"
    md, _, _, _ = rp.reproduce(out, experiments=(str(small),), workers=1, json_path=claims)

    def body(path):  # the report without its header line (it names the wall time)
        return [line for line in path.read_text().splitlines()
                if "reproduction of Niaraki" not in line]

    first, first_claims = body(md), json.loads(claims.read_text())["claims"]
    calls = []
    real = sections.analyse
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sections, "analyse", lambda *a: calls.append(a) or real(*a))
        patch.setattr(ResultStore, "table", lambda *a, **k: pytest.fail("a table was read"))
        md, _, reports, _ = rp.reproduce(out, experiments=(str(small),), workers=1,
                                         json_path=claims)
        assert not calls and all(r.skipped and not r.ran for r in reports.values())
        assert body(md) == first and json.loads(claims.read_text())["claims"] == first_claims
    (out / "figures" / rp.SECTIONS_FILE).write_bytes(b"not a pickle")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sections, "analyse", lambda *a: calls.append(a) or real(*a))
        md, _, _, _ = rp.reproduce(out, experiments=(str(small),), workers=1)
    assert len(calls) == 1 and body(md) == first
    small.write_text(SMALL.replace("seeds: 3", "seeds: 2"))  # other cells: analysed again
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sections, "analyse", lambda *a: calls.append(a) or real(*a))
        rp.reproduce(out, experiments=(str(small),), workers=1)
    assert len(calls) == 2
