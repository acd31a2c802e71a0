"""Experiments (issue 4): the runner's resumability and backends, bad experiment files, and
the quick reproduction end to end."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from windscout.errors import ConfigError
from windscout.experiments.runner import ResultStore, run_experiment
from windscout.experiments.spec import load_experiment, shipped_experiments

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
    (("winds: [1.0]", "winds: [.nan]"), "finite and within"),
    (("episodes: 40", "episodes: 40\nquick: {seeds: -1}"), "quick.seeds: .*at least 1"),
])
def test_bad_experiment_file_fails_before_any_work(tmp_path, change, pattern):
    path = tmp_path / "bad.yaml"
    path.write_text(SMALL.replace(*change))
    with pytest.raises(ConfigError, match=pattern):
        load_experiment(path)
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "windscout", "experiment", str(path),
                             "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "Traceback" not in result.stderr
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
    table, report = run_experiment(exp, tmp_path, workers=1,
                                   function="tests.failing_cell:run_cell")
    assert len(report.failed) == 3  # the sarsa cells always fail
    assert all("deliberate" in v for v in report.failed.values())
    assert len(report.ran) == 3 and set(table["algo"]) == {"q"}
    store = ResultStore(tmp_path / "small")
    assert sum(store.done(c) for c in exp.cells()) == 3


def test_local_process_pool_and_ray_give_identical_results(small, tmp_path):
    pytest.importorskip("ray")
    exp = load_experiment(small)
    local, _ = run_experiment(exp, tmp_path / "local", workers=2)
    ray_table, report = run_experiment(exp, tmp_path / "ray", backend="ray", workers=2)
    assert not report.failed
    pd.testing.assert_frame_equal(local, ray_table)


def test_quick_reproduction_end_to_end(tmp_path):
    from windscout.experiments.reproduce import reproduce

    md, html, reports, wall = reproduce(tmp_path, quick=True)
    assert not any(r.failed for r in reports.values())
    text = md.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| 4.")]
    assert len(rows) >= 10
    for row in rows:
        ours = row.split("|")[4]
        assert any(ch.isdigit() for ch in ours) and "n/a" not in ours, row
    assert html.read_text().count("data:image/png;base64,") >= 5
    figures = list((tmp_path / "figures").glob("*.png"))
    assert len(figures) >= 8 and all(p.with_suffix(".svg").exists() for p in figures)
