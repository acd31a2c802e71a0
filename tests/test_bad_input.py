"""The fuzz suite: bad input to every command, scenario and experiment YAML, agent files and
output folders. Each case asserts what a user must see: exit code 2, ONE line on stderr
("error: ...") naming the problem, no traceback, and nothing half-written.

The CLI runs in this process (`windscout.cli.run(argv)`), so the cases cost milliseconds;
only the signal and kill -9 cases start a process.
"""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.mission_fields import small_field
from windscout import __version__
from windscout.agents.io import load_agent, save_agent
from windscout.agents.settings import TrainSettings
from windscout.agents.tabular import TabularAgent
from windscout.cli import run
from windscout.config import MAX_YAML_BYTES, load_scenario, scenario_to_yaml
from windscout.errors import ConfigError
from windscout.experiments.spec import load_experiment
from windscout.files import LOCK_FILE, TMP_MARK, out_lock
from windscout.world.grid import Grid


def _cli(capsys, *args: str) -> tuple[int, str, str]:
    code = run([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _refused(capsys, args, *needles: str) -> str:
    """Run `args`; assert exit 2, one line "error: ..." holding every needle, no traceback."""
    code, _, err = _cli(capsys, *args)
    assert code == 2, err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, err
    return err


def _nothing_partial(folder: Path) -> None:
    left = [p for p in folder.rglob("*") if TMP_MARK in p.name]
    assert not left, left


# ---------------------------------------------------------------------------------------------
# The CLI: options and --set overrides of every command

SCENARIO_CASES = {
    "unknown-preset": (["show", "nowhere"], "unknown scenario 'nowhere'"),
    "bool-for-int": (["show", "planar-5x5", "--set", "world.max_steps=true"],
                     "world.max_steps: takes numbers, not true/false"),
    "bool-in-tuple": (["show", "planar-5x5", "--set", "world.size_cells=[true,3]"],
                      "world.size_cells: takes numbers"),
    "inf-wind": (["show", "planar-5x5", "--set", "wind.max_mps=.inf"],
                 "wind.max_mps: must be a finite number"),
    "nan-direction": (["show", "planar-5x5", "--set", "wind.direction_deg=.nan"],
                      "wind.direction_deg: must be a finite number"),
    "inf-cost": (["show", "planar-5x5", "--set", "power.headwind_cost=.inf"],
                 "power.headwind_cost: must be a finite number"),
    "huge-grid-train": (["train", "planar-5x5", "--set", "world.size_cells=[100000,100000]"],
                        "10,000,000,000 cells is more than the 100,000 allowed"),
    "big-grid-coverage": (["coverage", "planar-5x5", "--set", "world.size_cells=[3000,3000]"],
                          "9,000,000 cells"),
    "big-grid-render": (["render", "planar-5x5", "--set", "world.size_cells=[3000,3000]"],
                        "more than the 100,000 allowed"),
    "negative-grid": (["show", "planar-5x5", "--set", "world.size_cells=[-1,5]"],
                      "at least 1 cell"),
    "huge-camera": (["render", "planar-5x5", "--set", "camera.width_px=100000", "--set",
                     "camera.height_px=100000"], "camera.width_px: must be in 8 ... 4096 px"),
    "camera-frame": (["render", "planar-5x5", "--set", "camera.width_px=4096", "--set",
                      "camera.height_px=4096"], "more than the 8,294,400 px allowed"),
    "negative-goal-seed": (["show", "planar-5x5", "--set", "goals.layout=random", "--set",
                            "goals.cells=null", "--set", "goals.seed=-1"],
                           "goals.seed: must be in 0 ... 2^64 - 1"),
    "count-on-fixed": (["show", "planar-5x5", "--set", "goals.count=26"],
                       "goals.count has no effect: a fixed layout"),
    "count-1000-on-fixed": (["coverage", "planar-5x5", "--set", "goals.count=1000"],
                            "goals.count has no effect"),
    "cells-on-random": (["show", "exploration-630", "--set", "goals.cells=[[1,1]]"],
                        "goals.cells has no effect: layout 'random' draws goals.count balls"),
    "relocate-on-fixed": (["show", "planar-5x5", "--set", "goals.relocate_every=5"],
                          "goals.relocate_every has no effect"),
    "cells-twice": (["show", "planar-5x5", "--set", "goals.cells=[[1,1],[1,1]]"],
                    "goals: cells lists [[1, 1]] more than once"),
    "radii-per-ball": (["show", "altitude-3d", "--set", "goals.cells=[[1,1],[2,2]]"],
                       "radii_m has 4 radii but the fixed layout has 2 balls"),
    "bad-drag-file": (["show", "planar-5x5", "--set", "power.drag_file=/nonexistent.csv"],
                      "/nonexistent.csv"),
    "set-no-equals": (["show", "planar-5x5", "--set", "novalue"], "expected key=value"),
    "set-unknown-key": (["show", "planar-5x5", "--set", "world.nope=1"],
                        "unknown override key 'world.nope'"),
    "set-malformed-value": (["show", "planar-5x5", "--set", "world.start=[1,"],
                            "malformed YAML"),
    "set-python-tag": (["show", "planar-5x5", "--set", "name=!!python/object/apply:os.getpid []"],
                       "windscout reads plain YAML, without tags"),
}


@pytest.mark.parametrize("case", sorted(SCENARIO_CASES))
def test_bad_scenario_input_is_one_line(case, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # any output would land here
    args, message = SCENARIO_CASES[case]
    _refused(capsys, args, message)
    assert list(tmp_path.iterdir()) == []


def test_size_limits_refuse_before_allocating(capsys, tmp_path, monkeypatch):
    """The 10^10-cell grid is refused in milliseconds, not after a MemoryError."""
    monkeypatch.chdir(tmp_path)
    start = time.perf_counter()
    _refused(capsys, ["train", "planar-5x5", "--set", "world.size_cells=[100000,100000]"],
             "cells is more than")
    assert time.perf_counter() - start < 2.0


TRAIN_CASES = {
    "zero-episodes": (["--episodes", "0"], "episodes: must be >= 1, got 0"),
    "10^12-episodes": (["--episodes", str(10**12)], "at most 1,000,000,000 episodes"),
    "10^23-episodes": (["--episodes", str(10**23)], "at most 1,000,000,000 episodes"),
    "seed-2^64": (["--seed", str(2**64)], "seed: must be in 0 ... 2^64 - 1"),
    "seed-negative": (["--seed", "-1"], "seed: must be in 0 ... 2^64 - 1"),
    "battery-bins-10^9": (["--battery-bins", str(10**9)],
                          "battery_bins: must be at most 1,000 bins"),
    "q-table-too-big": (["--battery-bins", "100", "--set", "world.size_cells=[300,300]"],
                        "a Q-table of 360,000,000 entries"),
    "unknown-algo": (["--algo", "dqn"], "unknown algorithm 'dqn'"),
    "unknown-engine": (["--engine", "gpu"], "unknown engine 'gpu'"),
    "unknown-schedule": (["--schedule", "linear"], "unknown schedule 'linear'"),
    "layout-on-fixed": (["--layout", "5"], "--layout 5: planar-5x5 has a fixed goal layout"),
    "nan-alpha": (["--alpha", "nan"], "alpha: must be a finite number"),
    "not-an-int": (["--episodes", "abc"], "'--episodes': Input should be a valid integer",
                   "(see `windscout train --help`)"),
    "unknown-option": (["--nope"], "No such option: --nope"),
    "found-state-on-random": (["--state", "found", "--set", "goals.layout=random",
                               "--set", "goals.cells=null", "--set", "goals.relocate_every=100"],
                              "--state found needs one goal layout"),
}


@pytest.mark.parametrize("case", sorted(TRAIN_CASES))
def test_bad_train_options_are_one_line(case, capsys, tmp_path):
    args, *messages = TRAIN_CASES[case]
    out = tmp_path / "run"
    err = _refused(capsys, ["train", "planar-5x5", "--out", out, *args], *messages)
    assert "Usage" not in err
    assert not (out / "agent.npz").exists()
    _nothing_partial(tmp_path)


OTHER_COMMANDS = {
    "train-no-scenario": (["train"], "Missing argument 'scenario'"),
    "demo-negative-seed": (["demo", "--seed", "-1", "--steps", "2"],
                           "--seed -1: a seed must be an integer in 0 ... 2^64 - 1"),
    "demo-wind-50": (["demo", "--wind", "50"], "--wind 50.0: give a normalised level"),
    "demo-zero-steps": (["demo", "--steps", "0"], "Invalid value for '--steps'"),
    "render-nan-wind": (["render", "planar-5x5", "--wind", "nan"], "--wind nan"),
    "coverage-huge-layout": (["coverage", "planar-5x5", "--layout", str(10**20)],
                             "a layout index is an integer in 0 ... 2^63 - 1"),
    "coverage-fixed-layout": (["coverage", "planar-5x5", "--layout", "3"],
                              "has a fixed goal layout, which has only layout 0"),
    "coverage-negative-layout": (["coverage", "exploration-630", "--layout", "-1"],
                                 "--layout -1: a layout index is an integer in 0"),
    "coverage-axis": (["coverage", "planar-5x5", "--axis", "z"], "sweep axis 'z'"),
    "coverage-planner": (["coverage", "planar-5x5", "--planner", "spiral"],
                         "baseline planner 'spiral'"),
    "coverage-overlap": (["coverage", "planar-5x5", "--overlap", "1"],
                         "side overlap 1.0: allowed 0 <= overlap < 1"),
    "compare-layout": (["compare", "planar-5x5", "--layout", "3"], "only layout 0"),
    "compare-missing-agent": (["compare", "planar-5x5", "--agent", "nowhere"],
                              "nowhere does not exist"),
    "evaluate-missing": (["evaluate", "nowhere"], "nowhere does not exist"),
    "optimum-layout": (["optimum", "planar-5x5", "--layout", "2"], "only layout 0"),
    "optimum-wind": (["optimum", "planar-5x5", "--wind", "9"], "--wind 9.0"),
    "optimum-time-limit": (["optimum", "planar-5x5", "--time-limit", "-1"],
                           "Invalid value for '--time-limit'"),
    "fly-backend": (["fly", "agent", "planar-5x5", "--agent", "nowhere", "--backend", "nope",
                     "--out", "f"], "nope"),
    "fly-no-agent": (["fly", "agent", "planar-5x5", "--out", "f"], "Missing option '--agent'"),
    "fly-level-wind": (["fly", "agent", "planar-5x5", "--agent", "a", "--wind", "6@250",
                        "--out", "f"], "Invalid value for '--wind'"),
    "fly-mission-no-field": (["fly", "mission", "m", "--wind", "6@250", "--out", "f"],
                             "Missing option '--field'"),
    "fly-recover-extra": (["fly", "recover", "--out", "f", "planar-5x5"],
                          "unexpected extra argument"),
    "fly-empty-out": (["fly", "agent", "planar-5x5", "--agent", "a", "--out", ""],
                      "--out '': an empty value"),
    "calibrate-backend": (["calibrate", "planar-5x5", "--out", "p.yaml", "--backend", "grid"],
                          "calibrate flies on rotorpy only"),
    "calibrate-levels": (["calibrate", "planar-5x5", "--out", "p.yaml", "--levels", "abc"],
                         "--levels"),
    "calibrate-seed": (["calibrate", "planar-5x5", "--out", "p.yaml", "--seed", "-3"],
                       "--seed -3"),
    "airsim-fake-layout": (["airsim-fake", "planar-5x5", "--layout", "4"], "only layout 0"),
    "score-no-mission": (["score", "nowhere.plan", "--field", "f.geojson", "--wind", "6@250"],
                         "nowhere.plan"),
    "experiment-unknown": (["experiment", "nowhere"], "unknown experiment 'nowhere'"),
    "experiment-backend": (["experiment", "planar", "--backend", "dask"],
                           "--backend 'dask': allowed are local and ray"),
    "experiment-address-local": (["experiment", "planar", "--address", "127.0.0.1:1"],
                                 "--address has no effect with --backend local"),
    "experiment-ray-unreachable": (["experiment", "planar", "--backend", "ray", "--address",
                                    "127.0.0.1:1"], "no Ray cluster answers there within"),
    "reproduce-address-form": (["reproduce", "--backend", "ray", "--address", "nowhere"],
                               "expected HOST:PORT"),
    "empty-json": (["coverage", "planar-5x5", "--json="], "--json '': an empty value"),
}


@pytest.mark.parametrize("case", sorted(OTHER_COMMANDS))
def test_bad_options_of_every_command_are_one_line(case, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args, message = OTHER_COMMANDS[case]
    _refused(capsys, args, message)
    assert list(tmp_path.iterdir()) == []


def test_plan_refuses_bad_wind_in_one_line(capsys, tmp_path):
    field = small_field(tmp_path / "f.geojson")
    _refused(capsys, ["plan", field, "--wind", "six", "--out", tmp_path / "m"],
             "--wind 'six': expected SPEED@FROM")
    assert not (tmp_path / "m").exists()


def test_an_experiment_on_an_unreachable_ray_fails_fast(capsys):
    start = time.perf_counter()
    _refused(capsys, ["experiment", "planar", "--backend", "ray", "--address", "127.0.0.1:1"],
             "leave --address out to run Ray locally")
    assert time.perf_counter() - start < 10


# ---------------------------------------------------------------------------------------------
# Scenario and experiment YAML files

BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + n)}: &{chr(98 + n)} [{', '.join([f'*{chr(97 + n)}'] * 9)}]\n" for n in range(8))

YAML_CASES = {
    "empty": (b"", "is empty; give the sections to change"),
    "only-comments": (b"# nothing here\n", "is empty"),
    "a-list": (b"- world\n- wind\n", "the top level must be a mapping of sections, got list"),
    "a-scalar": (b"42\n", "got int"),
    "binary": (bytes(range(256)) * 4, "is not UTF-8 text"),
    "control-chars": (b"world: \x00\x01\n", "malformed YAML"),
    "huge": (b"description: '" + b"x" * (MAX_YAML_BYTES + 10) + b"'\n",
             "more than the 100,000 a windscout YAML may have"),
    "nested-lists": (b"[" * 100_000, "nested more than 64 levels deep"),
    "nested-maps": (b"{a: " * 20_000, "nested more than 64 levels deep"),
    "nested-block": ("".join(f"{'  ' * n}a:\n" for n in range(100)).encode(),
                     "nested more than 64 levels deep"),
    "python-tag": (b"name: !!python/object/apply:os.system ['touch pwned']\n",
                   "windscout reads plain YAML, without tags"),
    "duplicate-key": (b"world: {start: [0, 0, 0]}\nwind: {level: 0}\nworld: {start: [1, 1, 0]}\n",
                      "at line 3, column 1: the key 'world' is given twice (first at line 1)"),
    "duplicate-nested-key": (b"wind:\n  level: 0\n  level: 1\n", "the key 'level' is given twice"),
    "unknown-key": (b"wrold: {start: [0, 0, 0]}\n", "wrold: unknown field"),
    "alias-bomb": (BOMB.encode(), "more than 100,000 values once its aliases are expanded"),
    "nan": (b"wind: {max_mps: .nan}\n", "wind.max_mps: must be a finite number"),
    "inf": (b"uav: {ground_speed_mps: .inf}\n", "uav.ground_speed_mps: must be a finite"),
    "negative-size": (b"world: {size_cells: [-3, 5]}\n", "world.size_cells"),
    "huge-size": (b"world: {size_cells: [100000, 100000]}\n", "cells is more than"),
    "bool-size": (b"world: {size_cells: [5, 5], max_steps: yes}\n", "takes numbers"),
    "section-not-mapping": (b"world: 5\n", "world: Input should be a valid dictionary"),
}


@pytest.mark.parametrize("case", sorted(YAML_CASES))
def test_bad_scenario_yaml_is_one_line(case, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    content, message = YAML_CASES[case]
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    start = time.perf_counter()
    _refused(capsys, ["show", path], message)
    assert time.perf_counter() - start < 5.0  # no hang, no alias expansion
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]  # no "pwned"


def test_a_shown_scenario_loads_again_for_every_preset(tmp_path, capsys):
    """`show`'s output is a scenario file: nothing in it is refused as having no effect."""
    for name in ("planar-5x5", "sparse-charging", "altitude-3d", "exploration-630"):
        code, out, err = _cli(capsys, "show", name)
        assert code == 0, err
        path = tmp_path / f"{name}.yaml"
        path.write_text(out)
        assert scenario_to_yaml(load_scenario(path)) == out


def _experiment(tmp_path: Path, **changes) -> Path:
    spec = {"name": "mine", "scenario": "planar-5x5", "algorithms": ["q"], "winds": [1.0],
            "seeds": 1, "episodes": 5, **changes}
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


EXPERIMENT_CASES = {
    "seeds-true": ({"seeds": True}, "seeds: takes numbers, not true/false"),
    "name-escapes": ({"name": "../../escaped"}, "name: '../../escaped' is not a folder name"),
    "name-slash": ({"name": "a/b"}, "is not a folder name"),
    "coverage-axis": ({"options": {"coverage_axis": "z"}},
                      "options.coverage_axis 'z': allowed x, y, best"),
    "eval-winds": ({"options": {"eval_winds": [99]}}, "options.eval_winds 99"),
    "eval-winds-not-list": ({"options": {"eval_winds": 1}}, "options.eval_winds 1"),
    "coverage-not-bool": ({"options": {"coverage": "yes please"}}, "options.coverage"),
    "unknown-option": ({"options": {"colour": "red"}}, "options ['colour']: known are"),
    "unknown-key": ({"wrong": 1}, "wrong: unknown field"),
    "nan-wind": ({"winds": [float("nan")]}, "winds.0: must be a finite number"),
    "negative-seeds": ({"seeds": [-1]}, "seeds must be a non-empty list"),
    "seed-twice": ({"seeds": [1, 1]}, "seeds lists a seed twice"),
    "zero-episodes": ({"episodes": 0}, "episodes: must be at least 1 episode"),
    "bad-override": ({"overrides": {"world.size_cells": [3000, 3000]}},
                     "variant default: planar-5x5: world: a grid of 3000 x 3000"),
    "no-effect-override": ({"overrides": {"goals.count": 3}}, "goals.count has no effect"),
    "bad-battery-bins": ({"options": {"battery_bins": 10**6}},
                         "battery_bins: must be at most 1,000 bins"),
    "unknown-algorithm": ({"algorithms": ["dqn"]}, "unknown algorithm(s) ['dqn']"),
    "missing-scenario": ({"scenario": "gone.yaml"}, "scenario file"),
}


@pytest.mark.parametrize("case", sorted(EXPERIMENT_CASES))
def test_bad_experiment_specs_fail_before_any_work(case, capsys, tmp_path):
    changes, message = EXPERIMENT_CASES[case]
    path = _experiment(tmp_path, **changes)
    out = tmp_path / "results"
    _refused(capsys, ["experiment", path, "--out", out], message)
    assert not out.exists()


@pytest.mark.parametrize("content,message", [
    (b"", "is empty"),
    (b"[1, 2]\n", "the top level must be a mapping"),
    (b"name: !!python/object/new:os.system [echo]\n", "without tags"),
    (b"name: a\nname: b\n", "the key 'name' is given twice"),
])
def test_bad_experiment_yaml_is_one_line(content, message, capsys, tmp_path):
    path = tmp_path / "exp.yaml"
    path.write_bytes(content)
    _refused(capsys, ["experiment", path, "--out", tmp_path / "out"], message)
    assert not (tmp_path / "out").exists()


def test_an_experiments_scenario_path_is_relative_to_the_file(tmp_path, monkeypatch):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "field.yaml").write_text("world: {size_cells: [4, 4]}\n"
                                       "goals: {layout: fixed, cells: [[1, 1]]}\n")
    _experiment(folder, scenario="field.yaml")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    exp = load_experiment(Path("..") / "mine" / "exp.yaml")
    assert Path(exp.scenario) == (folder / "field.yaml").resolve()
    assert load_scenario(exp.scenario).world.size_cells == (4, 4)


# ---------------------------------------------------------------------------------------------
# Agent files


def _agent(path: Path, scenario: str = "planar-5x5", meta: dict | None = None,
           tables=None, done: int = 10) -> Path:
    """A small agent file of `scenario` (untrained tables: the checks read the file only)."""
    cfg = load_scenario(scenario)
    grid = Grid.from_config(cfg.world)
    agent = TabularAgent.create(grid.next_cell, "q", alpha=0.5, gamma=1.0, battery_bins=1,
                                leaving_q_init=-100.0)
    settings = TrainSettings(episodes=10, wind=1.0).model_dump()
    save_agent(path, agent, cfg, settings, done, 7)
    if meta is not None or tables is not None:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
        if meta is not None:
            old = json.loads(str(arrays["meta"]))
            for key, value in meta.items():
                if key.startswith("settings."):
                    old["settings"][key.removeprefix("settings.")] = value
                else:
                    old[key] = value
            arrays["meta"] = np.array(json.dumps(old))
        if tables is not None:
            arrays["tables"] = tables(arrays["tables"])
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)
    return path


def _pickled(path: Path) -> Path:
    """An .npz whose tables are a pickled object array that would run code if unpickled."""
    class Boom:
        def __reduce__(self):
            return (os.system, (f"touch {path.parent / 'pwned'}",))

    good = _agent(path)
    with np.load(good) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["tables"] = np.array([Boom()], dtype=object)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)  # an object array is stored as a pickle
    with np.load(path, allow_pickle=True) as data:  # the file does hold a working pickle
        assert pickle.dumps(Boom()) and data["tables"].dtype == object
    assert (path.parent / "pwned").exists()
    (path.parent / "pwned").unlink()
    return path


AGENT_CASES = {
    "random-bytes": (lambda p: (p.write_bytes(np.random.default_rng(0).bytes(4000)), p)[1],
                     "is corrupted or truncated"),
    "truncated": (lambda p: (p.write_bytes(_agent(p).read_bytes()[:300]), p)[1],
                  "is corrupted or truncated"),
    "empty": (lambda p: (p.write_bytes(b""), p)[1], "is corrupted or truncated"),
    "pickled-object": (_pickled, "is corrupted or truncated"),
    "wrong-shape": (lambda p: _agent(p, tables=lambda t: t[:, :5]), "Q-table shape"),
    "non-finite": (lambda p: _agent(p, tables=lambda t: t * np.nan), "non-finite values"),
    "wrong-version": (lambda p: _agent(p, meta={"version": 99}), "has format version 99"),
    "version-zero": (lambda p: _agent(p, meta={"version": 0}), "format version 0 is not"),
    "wind-abc": (lambda p: _agent(p, meta={"settings.wind": "abc"}),
                 "its training settings do not load"),
    "episodes-abc": (lambda p: _agent(p, meta={"settings.episodes": "abc"}),
                     "its training settings do not load"),
    "episodes-done-negative": (lambda p: _agent(p, meta={"episodes_done": -5}),
                               "episodes_done -5 is outside 0 ... 10"),
    "episodes-done-too-many": (lambda p: _agent(p, meta={"episodes_done": 11}),
                               "episodes_done 11 is outside"),
    "unknown-algo": (lambda p: _agent(p, meta={"algo": "dqn"}), "unknown algorithm 'dqn'"),
    "alpha-nan": (lambda p: _agent(p, meta={"alpha": float("nan")}), "alpha nan"),
}


@pytest.mark.parametrize("case", sorted(AGENT_CASES))
def test_bad_agent_files_are_one_line(case, capsys, tmp_path):
    make, message = AGENT_CASES[case]
    path = make(tmp_path / "agent.npz")
    _refused(capsys, ["evaluate", path, "--no-baselines"], message)
    assert not (tmp_path / "pwned").exists()


def test_resume_refuses_damaged_meta_before_any_work(capsys, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    _agent(out / "agent.npz", meta={"settings.episodes": "abc"})
    before = (out / "agent.npz").read_bytes()
    code, stdout, err = _cli(capsys, "train", "planar-5x5", "--out", out, "--resume")
    assert code == 2 and "its training settings do not load" in err and err.count("\n") == 1
    assert (out / "agent.npz").read_bytes() == before and "episode" not in stdout


def test_another_scenarios_agent_is_refused(capsys, tmp_path):
    path = _agent(tmp_path / "agent.npz", "planar-5x5")
    _refused(capsys, ["compare", "altitude-3d", "--agent", path],
             "the agent's Q-table has 25 cells x 8 actions but scenario 'altitude-3d' has "
             "75 x 10")
    _refused(capsys, ["fly", "agent", "altitude-3d", "--agent", path, "--out", tmp_path / "f"],
             "but scenario 'altitude-3d'")
    assert not (tmp_path / "f").exists()


# ---------------------------------------------------------------------------------------------
# Output folders


def test_train_into_a_finished_run_draws_no_progress_bar(capsys, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    _agent(out / "agent.npz")
    code, stdout, err = _cli(capsys, "train", "planar-5x5", "--out", out)
    assert code == 2 and "already holds a run (agent.npz); pass --resume" in err
    assert "episode" not in stdout and "0/" not in stdout


@pytest.mark.parametrize("make,message", [
    (lambda p: p.write_text("notes"), "is a file, not a folder"),
    (lambda p: None, "nothing to resume"),
])
def test_train_out_faults(make, message, capsys, tmp_path):
    out = tmp_path / "run"
    make(out)
    args = ["train", "planar-5x5", "--out", out] + (["--resume"] if "resume" in message else [])
    _refused(capsys, args, message)
    _nothing_partial(tmp_path)


def test_fly_never_replaces_a_file_with_its_folder(capsys, tmp_path):
    agent = _agent(tmp_path / "agent.npz")
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes")
    _refused(capsys, ["fly", "agent", "planar-5x5", "--agent", agent, "--backend", "grid",
                      "--out", notes], "notes.txt: is a file, not a folder")
    assert notes.read_text() == "my notes"
    _nothing_partial(tmp_path)


def test_an_unwritable_out_is_one_line(capsys):
    _refused(capsys, ["train", "planar-5x5", "--out", "/proc/windscout-cannot-write"],
             "--out /proc/windscout-cannot-write: cannot write there")
    _refused(capsys, ["experiment", "planar", "--out", "/proc/windscout-cannot-write"],
             "cannot write there")


def test_empty_out_is_refused_not_the_current_folder(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for command in (["train", "planar-5x5"], ["render", "planar-5x5"], ["demo"],
                    ["experiment", "planar"], ["reproduce", "--quick"]):
        _refused(capsys, [*command, "--out", ""], "--out '': an empty value")
    assert list(tmp_path.iterdir()) == []


def test_a_second_writer_is_refused_naming_the_first(capsys, tmp_path):
    out = tmp_path / "run"
    with out_lock(out, "train planar-5x5", "run-a"):
        err = _refused(capsys, ["train", "planar-5x5", "--out", out, "--episodes", "5"],
                       "is in use by another windscout run (`train planar-5x5`, pid "
                       f"{os.getpid()}")
        assert "choose another --out" in err
    assert not (out / "agent.npz").exists()


def test_a_second_experiment_into_one_store_is_refused(capsys, tmp_path):
    path = _experiment(tmp_path)
    with out_lock(tmp_path / "results" / "mine", "experiment exp.yaml", "x"):
        _refused(capsys, ["experiment", path, "--out", tmp_path / "results"],
                 "is in use by another windscout run (`experiment exp.yaml`")
    assert not (tmp_path / "results" / "mine" / "cells").exists()


def test_a_stale_lock_and_partial_files_of_a_killed_run_are_recovered(capsys, tmp_path):
    """What kill -9 leaves: a lock record whose process is gone (the flock went with it)
    and temporary files; the next run takes the folder over and removes them."""
    out = tmp_path / "run"
    out.mkdir()
    (out / LOCK_FILE).write_text(json.dumps({"command": "train planar-5x5", "run": "old",
                                             "pid": 999_999_999, "ended": False}))
    partial = out / f".agent.npz{TMP_MARK}abcd.npz"
    partial.write_bytes(b"half an agent")
    code, _, err = _cli(capsys, "train", "planar-5x5", "--out", out, "--episodes", "3",
                        "--wind", "1", "--engine", "reference")
    assert code == 0, err
    assert not partial.exists()
    assert load_agent(out / "agent.npz").episodes_done == 3
    record = json.loads((out / LOCK_FILE).read_text())
    assert record["ended"] and record["pid"] == os.getpid()


def test_resume_refuses_a_folder_another_run_wrote_last(capsys, tmp_path):
    """The mixed folder of a race: the checkpoint is this run's, but another run (with the
    same files) wrote into the folder last."""
    out = tmp_path / "run"
    out.mkdir()
    _agent(out / "agent.npz", done=5)
    (out / LOCK_FILE).write_text(json.dumps({"command": "train sparse-charging",
                                             "run": "another", "ended": True}))
    for _ in range(2):  # a refused run leaves the folder's record as it was
        _refused(capsys, ["train", "planar-5x5", "--out", out, "--resume"],
                 "was last written by `train sparse-charging`, another run", "may be mixed")
    # a checkpoint of other settings is refused by train itself, saying what differs
    _refused(capsys, ["train", "planar-5x5", "--out", out, "--resume", "--seed", "3"],
             "holds a run with other settings: seed 0 (given 3)")


def test_show_keeps_out_of_the_lock_and_lock_names_the_holder(tmp_path):
    with out_lock(tmp_path / "x", "train a", "id-1") as previous:
        assert previous is None
        with pytest.raises(ConfigError, match="in use by another windscout run"):
            with out_lock(tmp_path / "x", "train b", "id-2"):
                pass
    with out_lock(tmp_path / "x", "train b", "id-2") as previous:
        assert previous["run"] == "id-1" and previous["ended"]


def test_taking_a_lock_removes_what_killed_writers_left_anywhere_below(tmp_path):
    store = tmp_path / "mine"
    (store / "cells" / "abc").mkdir(parents=True)
    left = [store / "cells" / f".abc.parquet{TMP_MARK}x1.parquet",
            store / "cells" / "abc" / f".agent.npz{TMP_MARK}x2.npz",
            store / f".figures{TMP_MARK}x3"]
    left[0].write_bytes(b"half")
    left[1].write_bytes(b"half")
    left[2].mkdir()
    kept = store / "cells" / "abc" / "agent.npz"
    kept.write_bytes(b"whole")
    with out_lock(store, "experiment mine", "id"):
        assert not any(p.exists() for p in left) and kept.exists()


def test_ray_starts_locally_and_says_so_unless_given_an_address(capsys, monkeypatch):
    ray = pytest.importorskip("ray")
    from windscout.cli.experiments import check_backend
    from windscout.experiments.runner import start_ray

    check_backend("ray", None, 3)
    assert "starting a local Ray instance (3 workers)" in capsys.readouterr().out
    calls = []
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", lambda **kwargs: calls.append(kwargs))
    assert start_ray(3, None) and calls[-1]["address"] == "local"  # never a found cluster
    assert start_ray(3, "10.0.0.5:6379") and calls[-1]["address"] == "10.0.0.5:6379"


# ---------------------------------------------------------------------------------------------
# Signals and kill -9 (a process each)


TRAIN_SLOW = ["--engine", "reference", "--wind", "1", "--checkpoint-every", "10"]


def _wait_for(path: Path, alive, timeout_s: float = 120) -> None:
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        assert alive(), f"ended before {path} was written"
        assert time.monotonic() < deadline, f"{path} not written"
        time.sleep(0.02)


@pytest.mark.parametrize("sig,code,word", [(signal.SIGINT, 130, "interrupted (Ctrl-C)"),
                                           (signal.SIGTERM, 143, "terminated (SIGTERM)")])
def test_a_signal_during_train_keeps_the_checkpoint_and_says_so(sig, code, word, tmp_path,
                                                                 capsys):
    """The signal reaches the CLI's main thread mid-run (as from a terminal or `kill`), in
    this process: the command ends with one line and its exit code, the checkpoint kept."""
    import threading

    out = tmp_path / "run"
    running = threading.Event()
    running.set()

    def signal_at_first_checkpoint() -> None:
        _wait_for(out / "agent.npz", running.is_set)
        if running.is_set():
            os.kill(os.getpid(), sig)

    thread = threading.Thread(target=signal_at_first_checkpoint, daemon=True)
    thread.start()
    try:
        # enough episodes to be mid-run long after the signal; few enough that a signal
        # that never arrived fails the test in seconds rather than hanging it
        result = _cli(capsys, "train", "planar-5x5", "--out", out, "--episodes", "5000",
                      *TRAIN_SLOW)
    finally:
        running.clear()
        thread.join(timeout=30)
    returned, _, err = result
    assert returned == code, err
    assert err.startswith(f"error: {word}") and err.count("\n") == 1, err
    assert "--resume" in err
    saved = load_agent(out / "agent.npz")
    assert 0 < saved.episodes_done < 5000 and saved.episodes_done % 10 == 0
    assert json.loads((out / LOCK_FILE).read_text())["ended"]
    _nothing_partial(out)


def test_kill_9_leaves_a_folder_the_next_run_resumes(capsys, tmp_path):
    out = tmp_path / "run"
    episodes = 200
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1] / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "windscout", "train", "planar-5x5", "--out", str(out),
         "--episodes", str(episodes), *TRAIN_SLOW],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    _wait_for(out / "agent.npz", lambda: proc.poll() is None)
    proc.kill()
    proc.wait(timeout=30)
    record = json.loads((out / LOCK_FILE).read_text())
    assert not record["ended"] and record["pid"] == proc.pid  # what kill -9 leaves
    assert load_agent(out / "agent.npz").episodes_done < episodes
    code, _, err = _cli(capsys, "train", "planar-5x5", "--out", out, "--resume")
    assert code == 0, err
    assert load_agent(out / "agent.npz").episodes_done == episodes
    assert json.loads((out / LOCK_FILE).read_text())["ended"]
    _nothing_partial(out)


def test_a_pool_worker_cannot_be_interrupted_while_it_starts():
    """Ctrl-C reaching a worker during its start-up (imports, before the pool's initializer
    runs) must not print a KeyboardInterrupt traceback: the worker is born with SIGINT
    blocked. A SIGINT sent the instant it is forked, and again while it runs, changes
    nothing: it sleeps and exits 0 (unblocked, it would die of the first one)."""
    from windscout.experiments.runner import _QuietSpawn, new_pool

    worker = _QuietSpawn().Process(target=time.sleep, args=(0.5,))
    worker.start()
    os.kill(worker.pid, signal.SIGINT)
    time.sleep(0.2)
    os.kill(worker.pid, signal.SIGINT)
    worker.join(30)
    assert worker.exitcode == 0
    with new_pool(1) as pool:  # in the pool: ignored, and no longer blocked
        assert pool.submit(signal.getsignal, signal.SIGINT).result() == signal.SIG_IGN
        mask = pool.submit(signal.pthread_sigmask, signal.SIG_BLOCK, []).result()
        assert signal.SIGINT not in mask


def test_ctrl_c_during_an_experiment_keeps_the_finished_cells(tmp_path):
    """Ctrl-C at a terminal reaches the whole process group, pool workers included: one
    line, exit 130 within seconds (the queued cells never start), finished cells kept."""
    path = _experiment(tmp_path, seeds=40, episodes=200)
    out = tmp_path / "res"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1] / "src")}
    proc = subprocess.Popen([sys.executable, "-m", "windscout", "experiment", str(path),
                             "--out", str(out), "--workers", "2"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    cells = out / "mine" / "cells"
    deadline = time.monotonic() + 120
    def finished() -> list[Path]:
        return [p for p in cells.glob("*.parquet") if not p.name.startswith(".")]

    while not finished():
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    start = time.monotonic()
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - start < 20
    assert proc.returncode == 130, err
    assert err.startswith("error: interrupted (Ctrl-C)") and err.count("\n") == 1, err
    done = finished()
    assert 1 <= len(done) < 40
    exp = load_experiment(path)
    from windscout.experiments.store import ResultStore

    store = ResultStore.of(exp, out)
    assert sum(store.done(c) for c in exp.cells()) == len(done)
    _nothing_partial(out)
    assert json.loads((out / "mine" / LOCK_FILE).read_text())["ended"]


# ---------------------------------------------------------------------------------------------
# --version and help


def test_version(capsys):
    code, out, _ = _cli(capsys, "--version")
    assert code == 0 and out.strip() == f"windscout {__version__}"


def test_help_lists_the_choices(capsys):
    code, out, _ = _cli(capsys, "train", "--help")
    assert code == 0
    flat = "".join(out.split())
    for choices in ("[q|sarsa|expected-sarsa|double-q]", "[compiled|reference]",
                    "[two-phase|episodic|constant]", "[paper|found]"):
        assert choices in flat, choices
    code, out, _ = _cli(capsys, "coverage", "--help")
    assert "[sweep|lawnmower|greedy]" in "".join(out.split())
    code, out, _ = _cli(capsys, "experiment", "--help")
    assert "[local|ray]" in "".join(out.split())


def test_wind_defaults_agree_across_commands(capsys):
    import inspect

    from windscout.cli import learn, scenarios

    defaults = {f.__name__: inspect.signature(f).parameters["wind"].default
                for f in (scenarios.render_cmd, scenarios.demo_cmd, learn.coverage_cmd,
                          learn.compare_cmd)}
    assert set(defaults.values()) == {1.0}, defaults


# ---------------------------------------------------------------------------------------------
# A new user's first hour: the docs' experiment file, and what `analysis: none` prints


def test_the_docs_experiment_file_is_valid(tmp_path):
    readme = (Path(__file__).parents[1] / "docs" / "reproduction.md").read_text()
    block = readme[readme.index("```yaml\nname: mine") + len("```yaml\n"):]
    (tmp_path / "mine.yaml").write_text(block[:block.index("```")])
    exp = load_experiment(tmp_path / "mine.yaml")
    assert len(exp.cells()) == 2 * 2 * 5 * 4 and len(exp.cells(quick=True)) == 2 * 2 * 2 * 4


def test_an_experiment_without_analysis_prints_a_summary(capsys, tmp_path):
    path = _experiment(tmp_path, episodes=3, options={"coverage_axis": "best"})
    code, out, err = _cli(capsys, "experiment", path, "--out", tmp_path / "res",
                          "--workers", "1")
    assert code == 0, err
    flat = "".join(out.split())
    assert "meanoverseedsandwinds" in flat and "default" in flat and "coverage" in flat
    assert (tmp_path / "res" / "mine" / "results.parquet").exists()
    _nothing_partial(tmp_path)


def test_the_overlap_range_the_help_states_is_the_range_taken(capsys, tmp_path):
    """The finding: `coverage --overlap` took 0.2 and 0.9 while its help said 0.4-0.8, and
    0.2 ended with `plan_done`, which the docs did not list. Now the help states the range
    the command takes ([0, 1), the paper's 0.4-0.8 named beside it), 1 and above are
    refused, and docs/model.md lists every ending there is, `plan_done` included."""
    code, out, _ = _cli(capsys, "coverage", "--help")
    assert code == 0 and "[0, 1)" in " ".join(out.split())
    _refused(capsys, ["coverage", "planar-5x5", "--overlap", "1.0"], "overlap")
    record = tmp_path / "c.json"
    code, _, err = _cli(capsys, "coverage", "planar-5x5", "--overlap", "0.2", "--wind", "0",
                        "--json", record)
    assert code == 0, err
    (flight,) = [r for r in json.loads(record.read_text())["rollouts"]
                 if r["policy"] == "lawnmower"]
    docs = (Path(__file__).resolve().parents[1] / "docs" / "model.md").read_text()
    from windscout.world.dynamics import Termination

    endings = [t.name for t in Termination if t is not Termination.running]
    assert "plan_done" in endings and all(f"`{name}`" in docs for name in endings)
    assert flight["termination"] in endings
