"""The learning commands: train, evaluate, coverage, compare (on a local typer app; the real
`windscout` app registers the same functions)."""

from __future__ import annotations

import json
import subprocess
import sys
import typing
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from tests.cli_run import cli, table_rows
from windscout.agents.io import load_agent
from windscout.agents.settings import TrainSettings
from windscout.cli.learn import register, train_cmd
from windscout.errors import DataFileError, WindscoutError
from windscout.world.rollout import Rollout

runner = CliRunner()
DOCUMENT_KEYS = {"rollouts", "scenario", "wind", "layout", "agent", "baselines", "optimum",
                 "gap_pct"}


def _flat(output: str) -> str:
    """A table's text without spaces and cell borders, so a wrapped cell reads as one."""
    return "".join(ch for ch in output if not ch.isspace() and ch not in "│┃")


def _document(path: Path) -> dict:
    """A command's --json file, checked: the one shape, and every record round-trips."""
    data = json.loads(path.read_text())
    assert set(data) == DOCUMENT_KEYS
    for record in data["rollouts"]:
        assert Rollout.from_dict(record).as_dict() == record
    return data


@pytest.fixture(scope="module")
def app():
    app = typer.Typer(pretty_exceptions_enable=False)
    register(app)
    return app


@pytest.fixture(scope="module")
def run_dir(app, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "q"
    result = runner.invoke(app, ["train", "planar-5x5", "--algo", "q", "--episodes", "10000",
                                 "--seed", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "episode" in result.output and "wrote" in result.output
    return out


def test_train_writes_the_run(run_dir):
    for name in ("episodes.parquet", "agent.npz", "learning_curve.png"):
        assert (run_dir / name).exists()
    assert (run_dir / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    saved = load_agent(run_dir)
    assert saved.episodes_done == 10000 and saved.settings["wind"] is None


def test_train_resume_takes_the_settings_from_the_run(app, run_dir):
    result = runner.invoke(app, ["train", "planar-5x5", "--out", str(run_dir), "--resume"])
    assert result.exit_code == 0, result.output
    assert load_agent(run_dir).settings["episodes"] == 10000


def test_evaluate_prints_every_wind(app, run_dir, tmp_path):
    result = runner.invoke(app, ["evaluate", str(run_dir), "--json", str(tmp_path / "e.json")],
                           env={"COLUMNS": "160"})
    assert result.exit_code == 0, result.output
    data = _document(tmp_path / "e.json")
    levels = [-1.0, -0.5, 0.0, 0.5, 1.0]
    rl, sweeps, optima = data["rollouts"][:5], data["rollouts"][5:10], data["rollouts"][10:]
    assert [r["wind_level"] for r in rl] == levels and {r["policy"] for r in rl} == {"rl"}
    assert all(r["detected"] == 4 for r in rl)
    # beside each wind, the sweep along the axis the energy model says is cheaper
    assert [r["wind_level"] for r in sweeps] == levels
    assert [b["rollout"] for b in data["baselines"]] == [5, 6, 7, 8, 9]
    for b in data["baselines"]:
        assert b["axis_choice"] == "best" and b["axis"] == min("xy", key=b["axis_energy"].get)
    # and the exact optimum, proven, with every flight's gap to it
    assert [r["policy"] for r in optima] == ["optimum"] * 5
    assert [p["rollout"] for p in data["optimum"]] == list(range(10, 15))
    assert all(p["proven"] for p in data["optimum"])
    gaps = data["gap_pct"]
    assert len(gaps) == 15 and gaps[10:] == [0.0] * 5
    for r, gap, opt in zip(rl, gaps, optima):
        assert gap == pytest.approx(100 * (r["energy"] / opt["energy"] - 1)) and gap >= 0
    assert data["agent"] == str(run_dir / "agent.npz")
    assert (data["scenario"], data["wind"], data["layout"]) == ("planar-5x5", None, 0)
    assert "all_found" in result.output and "xwouldcost" in _flat(result.output)


def test_evaluate_without_baselines_still_shows_the_gap(app, run_dir, tmp_path):
    """--no-baselines drops the rows beside, not the gap % column: every all_found flight
    has its gap to the optimum (planar-5x5 has one at every wind), in the table and --json
    (which holds no optimum flights then)."""
    result = runner.invoke(app, ["evaluate", str(run_dir), "--no-baselines", "--json",
                                 str(tmp_path / "e.json")], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    rows = table_rows(result.output)
    assert [r["planner"] for r in rows] == ["rl"] * 5
    assert all(r["end"] == "all_found" and r["gap %"] != "—" for r in rows), result.output
    data = _document(tmp_path / "e.json")
    assert len(data["rollouts"]) == 5 and data["optimum"] == [] and data["baselines"] == []
    assert all(g is not None and g >= 0 for g in data["gap_pct"])
    assert [f"{g:+.1f}" for g in data["gap_pct"]] == [r["gap %"] for r in rows]


def test_coverage_command(app, tmp_path):
    result = runner.invoke(app, ["coverage", "planar-5x5", "--wind", "-1", "--json",
                                 str(tmp_path / "c.json"), "--png", str(tmp_path / "c.png")],
                           env={"COLUMNS": "160"})
    assert result.exit_code == 0, result.output
    data = _document(tmp_path / "c.json")
    flight, optimum = data["rollouts"]
    # the default axis is best: y, not the paper's x sweep that runs dry after one ball
    assert flight["detected"] == 4 and flight["policy"] == "coverage"
    # it found the last ball on the move that emptied the battery: no gap to the optimum
    assert flight["termination"] == "battery_empty" and data["gap_pct"] == [None, 0.0]
    assert optimum["policy"] == "optimum" and data["optimum"][0]["proven"]
    [choice] = data["baselines"]
    assert choice["axis"] == "y" and choice["axis_choice"] == "best"
    assert choice["axis_energy"]["y"] < choice["axis_energy"]["x"]
    assert (choice["rollout"], choice["layer"], choice["altitude_m"], choice["overlap"]) == (
        0, 0, 30.0, None)
    assert data["agent"] is None and data["wind"] == -1.0
    assert "axisy(xwouldcost240.9%,y165.0%),layer0(30m),everyline" in _flat(result.output)
    assert (tmp_path / "c.png").exists()


def test_coverage_along_x_is_the_papers_sweep(app, tmp_path):
    result = runner.invoke(app, ["coverage", "planar-5x5", "--wind", "-1", "--axis", "x",
                                 "--json", str(tmp_path / "c.json")])
    assert result.exit_code == 0, result.output
    data = _document(tmp_path / "c.json")
    flight = data["rollouts"][0]
    assert flight["termination"] == "battery_empty" and flight["detected"] == 1
    assert data["baselines"][0]["axis_choice"] == "given"


def test_coverage_greedy(app, tmp_path):
    result = runner.invoke(app, ["coverage", "planar-5x5", "--wind", "0", "--planner", "greedy",
                                 "--json",
                                 str(tmp_path / "g.json")], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    data = _document(tmp_path / "g.json")
    assert data["rollouts"][0]["policy"] == "greedy" and data["rollouts"][0]["detected"] == 4
    assert data["baselines"][0]["policy"] == "greedy"
    assert "cheapestunseencellnext" in _flat(result.output)


def test_coverage_lawnmower_names_its_overlap(app, tmp_path):
    result = runner.invoke(app, ["coverage", "planar-5x5", "--overlap", "0.6", "--axis", "y",
                                 "--json", str(tmp_path / "l.json")], env={"COLUMNS": "160"})
    assert result.exit_code == 0, result.output
    data = _document(tmp_path / "l.json")
    choice = data["baselines"][0]
    assert (choice["axis"], choice["layer"], choice["overlap"]) == ("y", 0, 0.6)
    assert data["rollouts"][0]["policy"] == "lawnmower"
    assert "axisy,layer0(30m),overlap0.6" in _flat(result.output)


def test_compare_with_an_agent(app, run_dir, tmp_path):
    out = tmp_path / "cmp.json"
    result = runner.invoke(app, ["compare", "planar-5x5", "--wind", "-1", "--agent",
                                 str(run_dir), "--json", str(out), "--png",
                                 str(tmp_path / "cmp.png")], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    data = _document(out)
    rl, cov, optimum = data["rollouts"]
    assert (rl["policy"], cov["policy"], optimum["policy"]) == ("rl", "coverage", "optimum")
    assert rl["energy"] >= optimum["energy"] and data["gap_pct"][2] == 0.0
    assert rl["detected_one_battery"] >= cov["detected_one_battery"]
    assert data["baselines"][0]["axis"] == "y" and data["baselines"][0]["rollout"] == 1
    assert data["agent"] == str(run_dir / "agent.npz") and data["wind"] == -1.0
    assert "axisy(xwouldcost240.9%,y165.0%),layer0(30m),everyline" in _flat(result.output)
    assert (tmp_path / "cmp.png").read_bytes()[:4] == b"\x89PNG"


def test_compare_loads_the_agent_file_it_is_given(app, run_dir, tmp_path):
    """--agent DIR/other.npz flies other.npz, not DIR/agent.npz (here a damaged file)."""
    folder = tmp_path / "x"
    folder.mkdir()
    other = folder / "other.npz"
    other.write_bytes((run_dir / "agent.npz").read_bytes())
    (folder / "agent.npz").write_bytes(other.read_bytes()[:500])
    result = runner.invoke(app, ["compare", "planar-5x5", "--wind", "-1", "--agent", str(other),
                                 "--json", str(tmp_path / "o.json")])
    assert result.exit_code == 0, result.output
    data = _document(tmp_path / "o.json")
    assert data["agent"] == str(other) and data["rollouts"][0]["detected"] == 4
    assert (folder / "compare_w-1.png").exists()


def test_compare_trains_first_without_an_agent(app, tmp_path):
    result = runner.invoke(app, ["compare", "planar-5x5", "--wind", "0.5", "--episodes", "500",
                                 "--out", str(tmp_path / "t"), "--json",
                                 str(tmp_path / "j.json")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "t" / "agent.npz").exists()
    assert (tmp_path / "t" / "compare_w+0.5.png").exists()
    assert _document(tmp_path / "j.json")["agent"] == str(tmp_path / "t" / "agent.npz")
    again = runner.invoke(app, ["compare", "planar-5x5", "--wind", "0.5", "--episodes", "500",
                                "--out", str(tmp_path / "t")])
    assert again.exit_code == 0, again.output  # the finished run is reused


@pytest.mark.parametrize("args,match", [
    (["train", "planar-5x5", "--algo", "dqn"], "unknown algorithm 'dqn'; allowed: q, sarsa"),
    (["train", "planar-5x5", "--episodes", "-5"], "episodes: must be >= 1, got -5"),
    (["train", "planar-5x5", "--alpha", "2"], "alpha: must be in (0, 1], got 2"),
    (["train", "planar-5x5", "--epsilon-init", "1"], "epsilon_init: must be in (0, 1), got 1"),
    (["train", "planar-5x5", "--schedule", "linear"], "unknown schedule 'linear'"),
    (["compare", "planar-5x5", "--algo", "dqn"], "unknown algorithm 'dqn'"),
    (["compare", "planar-5x5", "--episodes", "-1"], "episodes: must be >= 1, got -1"),
    (["train", "planar-5x5", "--engine", "gpu"], "unknown engine 'gpu'"),
    (["train", "planar-5x5", "--state", "belief"], "unknown state 'belief'; allowed: paper"),
    (["train", "exploration-630", "--state", "found"],
     "--state found needs one goal layout (fixed, or random and never relocated) of at most "
     "8 goals; exploration-630 has a random layout of 10 relocated every 100 episodes"),
    (["train", "planar-5x5", "--state", "found", "--set",
      "goals.cells=[[0,0],[0,1],[0,2],[0,3],[0,4],[1,0],[1,1],[1,2],[1,3]]"],
     "planar-5x5 has a fixed layout of 9"),
    (["train", "nowhere-9x9"], "unknown scenario"),
    (["train", "planar-5x5", "--set", "world.size=3"], "unknown override key"),
    (["evaluate", "NO_SUCH_DIR"], "NO_SUCH_DIR does not exist"),
    (["coverage", "planar-5x5", "--axis", "z"], "sweep axis 'z'"),
    (["coverage", "planar-5x5", "--overlap", "1"], "side overlap 1.0: allowed 0 <= overlap < 1"),
    (["coverage", "planar-5x5", "--overlap", "-0.1"], "side overlap -0.1"),
    (["coverage", "planar-5x5", "--layer", "1"], "layer 1 is not an altitude layer"),
    (["coverage", "altitude-3d", "--layer", "3"], "allowed 0..2"),
    (["coverage", "planar-5x5", "--planner", "spiral"], "baseline planner 'spiral'"),
    (["coverage", "planar-5x5", "--planner", "sweep", "--overlap", "0.5"], "the lawnmower's"),
    (["compare", "planar-5x5", "--axis", "diagonal"], "sweep axis 'diagonal'"),
    (["compare", "planar-5x5", "--agent", "NO_SUCH_DIR"], "does not exist"),
])
def test_bad_arguments_raise_clear_errors(app, tmp_path, args, match):
    if args[0] == "train":
        args = [*args, "--out", str(tmp_path / "x")]
    result = runner.invoke(app, args)
    assert isinstance(result.exception, WindscoutError), result.output
    assert match in str(result.exception)
    assert "\n" not in str(result.exception)


def test_corrupted_agent_file_is_a_clear_error(app, run_dir, tmp_path):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "agent.npz").write_bytes((run_dir / "agent.npz").read_bytes()[:500])
    result = runner.invoke(app, ["evaluate", str(bad)])
    assert isinstance(result.exception, DataFileError)
    assert "corrupted or truncated" in str(result.exception)


def test_bad_training_settings_exit_2_with_one_line(tmp_path):
    """The real `windscout` entry point: a one-line error on stderr, exit code 2."""
    result = subprocess.run([sys.executable, "-m", "windscout", "train", "planar-5x5",
                             "--alpha", "2", "--out", str(tmp_path / "x")], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr == "error: training settings: alpha: must be in (0, 1], got 2\n"
    assert "Traceback" not in result.stdout + result.stderr and not (tmp_path / "x").exists()


@pytest.mark.parametrize("args,message", [
    (["--axis", "z"], "error: sweep axis 'z': allowed are 'x', 'y', 'best'"),
    (["--overlap", "1.5"], "error: side overlap 1.5: allowed 0 <= overlap < 1"),
    (["--layer", "4"], "error: layer 4 is not an altitude layer; allowed 0..0"),
])
def test_bad_baseline_choices_exit_2_with_one_line(args, message):
    result = cli("coverage", "planar-5x5", *args)
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith(message) and result.stderr.count("\n") == 1


def test_a_state_the_scenario_cannot_hold_exits_2_with_one_line(tmp_path):
    result = cli("train", "exploration-630", "--state", "found", "--out", str(tmp_path / "x"))
    assert result.returncode == 2
    assert result.stderr.startswith("error: --state found needs one goal layout")
    assert result.stderr.count("\n") == 1 and not result.stdout
    assert not (tmp_path / "x").exists()


def test_train_options_are_the_settings_fields():
    """Every TrainSettings field is a `train` option, documented by the field itself."""
    hints = typing.get_type_hints(train_cmd, include_extras=True)
    for name in TrainSettings.model_fields:
        option = hints[name].__metadata__[0]
        assert option.help == TrainSettings.option_help(name)
    assert "ε_init⁰ = 1" in TrainSettings.option_help("epsilon_init")


def test_compare_refuses_its_baseline_choices_before_training(app, tmp_path, monkeypatch):
    """A bad baseline choice is refused before an agent is trained into runs/compare."""
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["compare", "planar-5x5", "--axis", "diagonal"])
    assert isinstance(result.exception, WindscoutError), result.output
    assert "sweep axis 'diagonal'" in str(result.exception)
    assert not (tmp_path / "runs").exists()
