"""Every command that trains, solves or flies checks all its options before any work: a bad
option is one `error:` line and exit code 2, the work (training, a baseline's flight, a
search, a calibration flight, reading logs) never starts, and nothing is written — no --out
folder, no runs/ under the working folder, no journal. Long searches and flights show their
progress before the first one ends."""

from __future__ import annotations

import io
import socket

import pytest
from rich.console import Console

from tests.cli_run import cli
from windscout.errors import WindscoutError

# Where each command's work starts: patched to fail the test if it is reached.
WORK = {
    "train": "windscout.agents.training.train",
    "fly_baseline": "windscout.planners.baselines.fly_baseline",
    "solve_optimum": "windscout.planners.optimum.solve_optimum",
    "solve_ceiling": "windscout.planners.cpsat.solve_ceiling",
    "reproduce": "windscout.experiments.reproduce.reproduce",
    "run_experiment": "windscout.experiments.runner.run_experiment",
    "calibration_flight": "windscout.flight.calibrate.calibration_flight",
    "read_logs": "windscout.energy.readers.read_logs",
}


def _never(name: str):
    def worked(*args, **kwargs):
        raise AssertionError(f"{name} ran before the command refused its options")

    return worked


def _refused(monkeypatch, tmp_path, args: list[str], work: tuple[str, ...], message: str):
    """Run `windscout ARGS` in tmp_path (DIR in ARGS: an existing folder there) with the
    `work` functions failing if called; it exits 2 with one line and writes nothing."""
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "DIR"
    folder.mkdir()
    for name in work:
        monkeypatch.setattr(WORK[name], _never(name))
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    result = cli(*args)
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1, result.stderr
    assert message in result.stderr
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # nothing new


GUSTS = ["--set", "wind.kind=gusts"]


@pytest.mark.parametrize("args, work, message", [
    # the case: a bad sweep axis, refused before an agent is trained into runs/compare
    (["compare", "planar-5x5", "--axis", "diagonal", "--out", "t"], ("train",),
     "sweep axis 'diagonal'"),
    (["compare", "planar-5x5", "--json", "DIR"], ("train", "fly_baseline"),
     "--json DIR: is a folder"),
    (["compare", "planar-5x5", "--png", "DIR", "--out", "t"], ("train", "fly_baseline"),
     "--png DIR: is a folder"),
    (["compare", "planar-5x5", *GUSTS, "--out", "t"], ("train", "fly_baseline"),
     "wind.kind 'gusts' changes with time"),
    (["train", "planar-5x5", *GUSTS, "--out", "t"], ("train",),
     "wind.kind 'gusts' changes with time, so the compiled engine cannot tabulate"),
    (["coverage", "planar-5x5", "--json", "DIR"], ("fly_baseline",), "--json DIR: is a folder"),
    (["optimum", "planar-5x5", "--json", "DIR"], ("solve_optimum",), "--json DIR: is a folder"),
    (["optimum", "planar-5x5", "--ceiling", "--png", "DIR"], ("solve_ceiling",),
     "--png DIR: is a folder"),
    (["reproduce", "--quick", "--out", "r", "--json", "DIR"], ("reproduce",),
     "--json DIR: is a folder"),
    (["reproduce", "--quick", "--out", "r", "--readme", "DIR"], ("reproduce",),
     "--readme DIR: is a folder"),
    (["experiment", "planar", "--quick", "--out", "e", "--backend", "dask"],
     ("run_experiment",), "--backend 'dask'"),
    (["calibrate", "planar-5x5", "--out", "DIR"], ("calibration_flight",),
     "--out DIR: is a folder"),
    (["calibrate", "planar-5x5", "--out", "q.yaml", "--json", "DIR"], ("calibration_flight",),
     "--json DIR: is a folder"),
    (["energy", "fit", "nope.ulg", "--out", "DIR"], ("read_logs",), "--out DIR: is a folder"),
])
def test_a_bad_option_is_refused_before_any_work(monkeypatch, tmp_path, args, work, message):
    _refused(monkeypatch, tmp_path, args, work, message)


def test_an_output_under_a_file_is_refused_before_training(monkeypatch, tmp_path):
    (tmp_path / "f").write_text("mine\n")
    _refused(monkeypatch, tmp_path, ["compare", "planar-5x5", "--json", "f/cmp.json"],
             ("train", "fly_baseline"), "--json f/cmp.json: cannot write there (Not a directory)")


def test_a_new_output_in_new_folders_is_accepted_and_nothing_is_made(monkeypatch, tmp_path):
    """What a run would write at its end passes the check; the check creates nothing."""
    monkeypatch.chdir(tmp_path)
    for name in ("reproduce", "fly_baseline"):
        monkeypatch.setattr(WORK[name], _never(name))
    result = cli("coverage", "planar-5x5", "--json", "a/b/c.json", "--png", "-")
    assert result.returncode == 1 and "fly_baseline ran before" in result.stderr
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "old.json").write_text("{}")
    result = cli("reproduce", "--out", "r", "--json", "old.json", "--readme", "x/README.md")
    assert result.returncode == 1 and "reproduce ran before" in result.stderr


def test_compare_axis_diagonal_exits_2_and_writes_nothing_from_a_fresh_clone(monkeypatch,
                                                                            tmp_path):
    """The issue's command as a newcomer types it (no --out: the default runs/compare)."""
    _refused(monkeypatch, tmp_path, ["compare", "planar-5x5", "--axis", "diagonal"],
             ("train",), "error: sweep axis 'diagonal': allowed are")
    assert not (tmp_path / "runs").exists()


def _free_port() -> int:
    with socket.socket() as s:  # a port nothing listens on once it is closed
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def agent_run(tmp_path_factory):
    from windscout.agents.settings import TrainSettings
    from windscout.agents.training import train
    from windscout.config import load_scenario

    out = tmp_path_factory.mktemp("agent") / "q"
    train(load_scenario("planar-5x5"), TrainSettings(episodes=50, seed=1), out)
    return out


def test_fly_with_no_airsim_server_is_one_line_exit_2_and_no_folder(agent_run, monkeypatch,
                                                                   tmp_path):
    port = _free_port()
    monkeypatch.chdir(tmp_path)
    result = cli("fly", "agent", "planar-5x5", "--agent", str(agent_run), "--backend", "airsim",
                 "--option", f"port={port}", "--out", "fly")
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.startswith(f"error: no AirSim server at 127.0.0.1:{port}; start "
                                    "AirSim/Colosseum")
    assert "windscout airsim-fake" in result.stderr and result.stderr.count("\n") == 1
    assert not result.stdout  # nothing started
    assert list(tmp_path.iterdir()) == []  # no --out folder, no fly.journal.jsonl


def test_only_a_backend_with_a_server_is_asked_for_it():
    """`fake: true` serves its own AirSim, the grid backend has no server: nothing to reach
    beforehand."""
    from windscout.flight.backend import check_reachable

    check_reachable("airsim", {"fake": True, "port": _free_port()})
    check_reachable("grid", {})
    with pytest.raises(WindscoutError, match="no AirSim server at 127.0.0.1"):
        check_reachable("airsim", {"port": _free_port()})


@pytest.mark.parametrize("args", [
    ["energy", "fit", "nope.ulg", "--out", "p.yaml", "--json", "f.json"],
    ["energy", "check", "nope.csv", "--vehicle", "dji-m100", "--json", "c.json"],
])
def test_a_missing_log_is_one_line_exit_2_and_nothing_written(monkeypatch, tmp_path, args):
    monkeypatch.chdir(tmp_path)
    result = cli(*args)
    assert result.returncode == 2
    assert result.stderr == f"error: {args[2]}: no such file or folder\n"
    assert list(tmp_path.iterdir()) == []


def _terminal(monkeypatch, module: str) -> io.StringIO:
    """The consoles of the command module and of `cli.common` (the progress bars'), as one
    terminal writing into the returned buffer (rich draws progress only on a terminal)."""
    screen = io.StringIO()
    terminal = Console(file=screen, force_terminal=True, width=120)
    for name in (module, "windscout.cli.common"):
        monkeypatch.setattr(f"{name}.console", terminal)
    return screen


def test_optimum_ceiling_shows_its_progress_before_the_first_search_ends(monkeypatch):
    import windscout.planners.cpsat as cpsat

    screen = _terminal(monkeypatch, "windscout.cli.learn")
    solve, seen = cpsat.solve_ceiling, []

    def watched(model, wind_level, *args, **kwargs):
        seen.append(screen.getvalue())  # what the terminal shows as this search starts
        return solve(model, wind_level, *args, **kwargs)

    monkeypatch.setattr(cpsat, "solve_ceiling", watched)
    result = cli("optimum", "planar-5x5", "--ceiling", "--wind", "1")
    assert result.returncode == 0, result.stderr
    assert len(seen) == 1 and "most goals on one battery: wind +1" in seen[0]
    assert "0/1" in seen[0]  # the bar, before the search
    assert "most goals on one battery on planar-5x5" in screen.getvalue()  # then the table


def test_calibrate_shows_its_progress_before_the_first_leg_ends(monkeypatch, tmp_path):
    import windscout.flight.calibrate as calibrate

    screen = _terminal(monkeypatch, "windscout.cli.energy")
    seen = []

    def flight(cfg, level, speeds, headings, *args):
        seen.append(screen.getvalue())  # as the flight starts: the backend is starting
        args[-1]("climb")  # the progress callback, after a leg
        raise WindscoutError("stop here")

    monkeypatch.setattr(calibrate, "calibration_flight", flight)
    result = cli("calibrate", "planar-5x5", "--out", str(tmp_path / "q.yaml"), "--speeds", "8",
                 "--headings", "1", "--levels", "1")
    assert result.returncode == 2 and "stop here" in result.stderr
    assert "wind level 1: taking off" in seen[0] and "0/6" in seen[0]  # before any leg
    assert not (tmp_path / "q.yaml").exists()
