"""The live pipeline (issue #11): a trained plan flown by the three processes on the grid
backend is `evaluate`'s rollout bit for bit; faults (a child killed, a backend that hangs or
fails, Ctrl-C, the planner killed) stop every process within 2 s, leave nothing in /dev/shm,
keep the log up to the last step and exit with the documented code."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from multiprocessing import shared_memory
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import typer
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from tests.cli_run import table_rows
from windscout.agents.evaluate import evaluate, rollout
from windscout.agents.training import TrainSettings, train
from windscout.cli import flight as fly_commands
from windscout.cli import learn as learn_commands
from windscout.config import load_scenario
from windscout.env.survey import SurveyEnv
from windscout.errors import ConfigError
from windscout.flight.log import COLUMNS, JOURNAL_VERSION, FlightRecorder
from windscout.flight.messages import Leg, send
from windscout.flight.pipeline import (
    EXIT_BACKEND_FAILED,
    EXIT_FLIGHT_DIED,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_TIMEOUT,
    EXIT_VISION_DIED,
    SHM_PREFIX,
    FlightFault,
    FlightPipeline,
)
from windscout.flight.planner import PipelineEnv, fly_agent
from windscout.flight.run import LOG_FILE, SUMMARY_FILE, journal_path
from windscout.world.model import SurveyModel
from windscout.world.rollout import Rollout

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()
WINDS = (-1.0, -0.5, 0.0, 1.0)


_KEPT: set[str] = set()  # the segments of the module's own pipeline, alive on purpose


def _segments(pid: int | None = None) -> list[str]:
    """The shared-memory segments in /dev/shm of the pipelines that process `pid` (default
    this one) started, but the module pipeline's (other runs on the machine are not ours)."""
    prefix = f"{SHM_PREFIX}{os.getpid() if pid is None else pid}-"
    return sorted(f for f in os.listdir("/dev/shm") if f.startswith(prefix)
                  and f not in _KEPT)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (exited, not yet reaped by its new parent) is not running
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.fixture(scope="module")
def planar():
    return load_scenario("planar-5x5")


@pytest.fixture(scope="module")
def model(planar):
    return SurveyModel(planar)


@pytest.fixture(scope="module")
def run_dir(planar, tmp_path_factory):
    out = tmp_path_factory.mktemp("fly") / "q"
    train(planar, TrainSettings(episodes=400, seed=1), out)
    return out


@pytest.fixture(scope="module")
def agent(run_dir):
    from windscout.agents.io import load_agent

    return load_agent(run_dir).agent


@pytest.fixture(scope="module")
def pipe(planar):
    with FlightPipeline(planar, "grid") as pipe:
        _KEPT.add(pipe.ring.spec.name)
        yield pipe


def test_grid_flight_is_evaluate_bit_for_bit(planar, agent, pipe):
    recorder = FlightRecorder()
    for w in WINDS:
        expected = evaluate(agent, planar, w, 0)
        assert fly_agent(agent, planar, w, 0, pipe, recorder).as_dict() == expected.as_dict()
    assert {r.termination for r in recorder.flights} >= {"all_found"}
    log = recorder.frame()
    assert list(log.columns) == list(COLUMNS)
    for n, flight in enumerate(recorder.flights):
        steps = log[log["flight"] == n]
        assert steps["new_labels"].tolist() == flight.detections
        assert (steps["vision_new"] == steps["new_labels"]).all()  # vision labels agree
        assert steps["predicted_total_pct"].iloc[-1] == flight.energy
        # the grid draws what the world model draws, every leg (the move that empties the
        # battery only what was left), so no flight measures more than its battery
        legs = steps[steps["frames"] > 0]
        np.testing.assert_allclose(legs["measured_pct"], legs["predicted_pct"], rtol=1e-12)
        assert recorder.measured[n]["energy_pct"] == flight.energy
        assert (legs["frames"] == planar.camera.frames_per_move).all()
        flown = legs[["flown_x_m", "flown_y_m", "flown_z_m"]].to_numpy()
        np.testing.assert_array_equal(flown, legs[["x_m", "y_m", "z_m"]].to_numpy())
        # the grid's clock is the world model's flight time
        assert steps[steps["frames"] > 0]["flown_time_s"].iloc[-1] == flight.flight_time_s
    assert pipe.stale == 0


def test_a_found_state_agent_flies_as_evaluated(planar, pipe):
    """The found-set state reads the moves' found bits: the pipeline's tables give the same."""
    found = train(planar, TrainSettings(state="found", episodes=3000, restarts=1, seed=2)).agent
    for w in (-1.0, 0.0, 1.0):
        assert (fly_agent(found, planar, w, 0, pipe, FlightRecorder()).as_dict()
                == evaluate(found, planar, w, 0).as_dict())


def test_the_journal_holds_every_step_as_it_is_recorded(planar, agent, pipe, tmp_path):
    """Every step is in the journal the moment it is recorded; read back, the journal is the
    recorder: the same log table, flights and measured energy; a last line cut short by a
    crash is dropped, a damaged line or an existing journal is refused."""
    journal = tmp_path / "run.journal.jsonl"
    on_disk = []

    class Watched(FlightRecorder):
        def add(self, *args):
            super().add(*args)
            lines = journal.read_text().splitlines()
            on_disk.append(sum('"step"' in line[:8] for line in lines))

    recorder = Watched(journal, meta={"scenario": "planar-5x5"})
    flight = fly_agent(agent, planar, 1.0, 0, pipe, recorder)
    assert flight.as_dict() == evaluate(agent, planar, 1.0, 0).as_dict()
    assert on_disk == list(range(1, len(recorder.rows) + 1))  # each step on disk at once
    recorder.close()
    back = FlightRecorder.from_journal(journal)
    pd.testing.assert_frame_equal(back.frame(), recorder.frame())
    assert [f.as_dict() for f in back.flights] == [f.as_dict() for f in recorder.flights]
    assert back.measured == recorder.measured and back.meta == {"scenario": "planar-5x5"}
    with journal.open("a") as fh:  # the writer killed in the middle of a line
        fh.write('{"step": {"flight": 2, "wind_le')
    pd.testing.assert_frame_equal(FlightRecorder.from_journal(journal).frame(),
                                  recorder.frame())
    with pytest.raises(ConfigError, match="exists already"):
        FlightRecorder(journal)
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join([lines[0], lines[1][:20], *lines[2:]]) + "\n")
    with pytest.raises(ConfigError, match="line 2 is not a flight journal line"):
        FlightRecorder.from_journal(journal)


def test_a_backend_with_the_wrong_camera_is_refused(planar, agent):
    with FlightPipeline(planar, "tests.flight_backends:WrongFrames") as pipe:
        pids = pipe.pids
        with pytest.raises(FlightFault) as fault:
            fly_agent(agent, planar, 0.0, 0, pipe, FlightRecorder())
    assert fault.value.exit_code == EXIT_BACKEND_FAILED
    assert "(72, 128, 3) uint8, not the camera's (144, 256, 3)" in str(fault.value)
    assert not any(_alive(pid) for pid in pids.values()) and _segments() == []


def test_a_pipeline_forked_after_opencv_threads_ran_in_the_parent(planar):
    """OpenCV's thread pool, used in the parent, must not hang the forked vision process."""
    import cv2

    big = np.zeros((1440, 2560, 3), np.uint8)
    for _ in range(5):
        cv2.GaussianBlur(big, (5, 5), 0)
    model = SurveyModel(planar)
    cell = model.grid.index((2, 1, 0))
    with FlightPipeline(planar, "grid", leg_timeout_s=10.0, start_timeout_s=10.0) as pipe:
        pipe.begin(0.0, 0, model.grid.centres_m[cell])
        moved = pipe.fly_move(model.perception(0).poses(cell, 0), 10.0)
    assert moved.frames == planar.camera.frames_per_move and len(moved.positions_m) >= 1


def test_the_frames_travel_whole_through_shared_memory(planar):
    """Every stream of every frame of a move is in the ring as the renderer drew it."""
    model = SurveyModel(planar)
    balls = model.perception(0).balls
    cell = model.grid.index((2, 1, 0))
    poses = model.perception(0).poses(cell, 0)
    with FlightPipeline(planar, "grid", streams=("depth", "scene")) as pipe:
        pipe.begin(0.0, 0, model.grid.centres_m[cell])
        pipe.fly_move(poses, planar.uav.ground_speed_mps)
        assert pipe.ring.spec.streams == ("segmentation", "depth", "scene")
        for slot, pose in enumerate(poses):  # the parent maps the same segment
            views = pipe.ring.views[slot]
            np.testing.assert_array_equal(views["segmentation"],
                                          model.renderer.segmentation(pose, balls))
            np.testing.assert_array_equal(views["depth"], model.renderer.depth(pose, balls))
            np.testing.assert_array_equal(views["scene"], model.renderer.scene(pose, balls))
        first = pipe.ring.views[0]["segmentation"]  # taken over the ball's cell
        assert (first == model.renderer.palette.ball_seg).all(axis=2).any()


@settings(max_examples=20, deadline=None)
@given(layout=st.integers(0, 7), x=st.floats(-40.0, 350.0), y=st.floats(-40.0, 350.0),
       z=st.floats(1.0, 60.0), into=st.booleans())
def test_the_grid_draws_the_renderer_segmentation_bit_for_bit(model, layout, x, y, z, into):
    """The grid backend's numba frames are the renderer's, on any pose over any layout
    (balls cut by the image's edges and corners included), drawn into a slot or new."""
    from windscout.vision import batch

    balls = model.perception(layout).balls
    pose = np.array([x, y, z])
    # poses right over a ball, where its disc is large and often cut by an edge
    shift = (np.array([x, y]) % 9.0 / 9.0 - 0.5) * 0.8 * z  # within the ground footprint
    near = balls.positions_m[layout % len(balls)] + shift
    renderer = model.renderer
    for at in (pose, np.array([*near, z])):
        out = np.full_like(renderer._background_seg, 7) if into else None
        drawn = batch.segmentation_frame(renderer, at, balls, out)
        np.testing.assert_array_equal(drawn, renderer.segmentation(at, balls))
        assert out is None or drawn is out
    assert (drawn == renderer.palette.ball_seg).all(axis=2).any()  # the ball near is drawn
    with pytest.raises(ValueError, match="above the top of every ball"):
        batch.segmentation_frame(renderer, np.array([x, y, balls.max_radius_m]), balls)


def test_a_stale_reply_is_never_acted_on(planar):
    """A reply whose sequence number is not the move awaited is discarded: the planner gets
    the detections of its own move."""
    model = SurveyModel(planar)
    perception = model.perception(0, cache=False)
    cell = model.grid.index((2, 1, 0))  # over a ball
    north = int(model.grid.next_cell[cell, 2])
    with FlightPipeline(planar, "grid") as pipe:
        pipe.begin(0.0, 0, model.grid.centres_m[cell])
        # an old command still in the pipe: the move north, under an earlier number
        send(pipe._cmd, Leg(pipe.seq - 1, perception.poses(cell, 2).tolist(),
                            planar.uav.ground_speed_mps, pipe.streams, 10.0))
        on = pipe.fly_move(perception.poses(north, 2), planar.uav.ground_speed_mps)
        assert on.seq == pipe.seq and pipe.stale == 1
    np.testing.assert_array_equal(on.positions_m, perception.move(north, 2))
    assert len(perception.move(cell, 2)) != len(perception.move(north, 2))  # moves differ


def test_gusts_fly_the_episode_own_field(planar, agent):
    gusty = load_scenario("planar-5x5", {"wind.kind": "gusts", "wind.gust_mps": 4.0})
    with FlightPipeline(gusty, "grid") as pipe:
        for w in (-1.0, 0.5):
            assert (fly_agent(agent, gusty, w, 0, pipe, FlightRecorder()).as_dict()
                    == evaluate(agent, gusty, w, 0).as_dict())


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), wind=st.sampled_from(WINDS))
def test_any_plan_flies_as_through_the_env(planar, pipe, seed, wind):
    """Random plans (leaving the grid, pruned cells, an empty battery) give the env's rollout."""
    def policy():
        rng = np.random.default_rng(seed)
        return lambda obs, info: int(rng.choice(np.flatnonzero(info["action_mask"])))

    env = SurveyEnv(config=planar, perception_cache=False)
    expected = rollout(env, policy(), wind, 0, policy="random")
    recorder = FlightRecorder()
    live = PipelineEnv(planar, pipe, recorder)
    assert rollout(live, policy(), wind, 0, policy="random").as_dict() == expected.as_dict()
    assert len(recorder.rows) == expected.steps
    # the grid backend draws what the world model draws, an emptied battery included
    recorder.finish(expected)
    assert recorder.measured[0]["energy_pct"] == expected.energy <= 100.0


def test_3d_plans_fly_as_through_the_env():
    """Climbs, descents and frames at every layer: random in-grid plans on altitude-3d."""
    cfg = load_scenario("altitude-3d")
    grid = SurveyModel(cfg).grid
    stay = grid.next_cell >= 0

    def policy(seed: int):
        rng = np.random.default_rng(seed)

        def choose(obs, info):
            valid = info["action_mask"].astype(bool)
            inside = valid & stay[grid.index(tuple(int(v) for v in obs[:3]))]
            return int(rng.choice(np.flatnonzero(inside if inside.any() else valid)))

        return choose

    env = SurveyEnv(config=cfg, perception_cache=False)
    with FlightPipeline(cfg, "grid") as pipe:
        live = PipelineEnv(cfg, pipe, FlightRecorder())
        for seed in (2, 3):
            expected = rollout(env, policy(seed), 0.5, 0)
            assert np.diff(grid.cells[expected.path][:, 2]).any()  # it changed layer
            assert rollout(live, policy(seed), 0.5, 0).as_dict() == expected.as_dict()


def _app() -> typer.Typer:
    app = typer.Typer(pretty_exceptions_enable=False)
    learn_commands.register(app)
    fly_commands.register(app)
    return app


EVALUATE_KEYS = {"rollouts", "scenario", "wind", "layout", "agent", "baselines", "optimum",
                 "gap_pct"}  # what `evaluate --json` writes (tests/test_agents_cli.py)


def test_fly_json_is_evaluate_json_with_the_measured_energy(planar, agent, run_dir, tmp_path):
    fly = runner.invoke(_app(), ["fly", "agent", "planar-5x5", "--agent", str(run_dir),
                                 "--wind", "1", "--out", str(tmp_path / "out"),
                                 "--json", str(tmp_path / "f.json")])
    assert fly.exit_code == 0, fly.output
    flown = json.loads((tmp_path / "f.json").read_text())
    assert set(flown) == EVALUATE_KEYS | {"backend", "measured"}
    assert flown["rollouts"] == [evaluate(agent, planar, 1.0, 0).as_dict()]
    record = flown["rollouts"][0]
    assert Rollout.from_dict(record).as_dict() == record
    [measured] = flown["measured"]
    assert measured["rollout"] == 0 and len(measured["energy_pct_per_step"]) == record["steps"]
    log = pd.read_parquet(tmp_path / "out" / LOG_FILE)
    assert len(log) == record["steps"] and log["termination"].iloc[-1] == record["termination"]
    assert (tmp_path / "out" / "flight_0_w+1.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "out" / SUMMARY_FILE).read_text())["exit_code"] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.json", "out"]  # no journal


def test_grid_flown_energy_is_the_predicted_and_the_gap_is_shown(planar, agent, run_dir,
                                                                 tmp_path):
    """`fly agent --backend grid` at every wind (this agent ends battery_empty at two of
    them): each row's flown % is its energy %, at most 100, and every all_found row shows its
    gap % to the optimum (planar-5x5 has one at every wind); --json carries the same."""
    fly = runner.invoke(_app(), ["fly", "agent", "planar-5x5", "--agent", str(run_dir),
                                 "--out", str(tmp_path / "out"), "--json",
                                 str(tmp_path / "f.json")], env={"COLUMNS": "200"})
    assert fly.exit_code == 0, fly.output
    rows = table_rows(fly.output)
    assert {r["end"] for r in rows} == {"battery_empty", "all_found"}, fly.output
    for row in rows:
        assert row["flown %"] == row["energy %"] and float(row["flown %"]) <= 100.0, row
        assert (row["gap %"] != "—") == (row["end"] == "all_found"), row
    assert "flown % = energy %" in fly.output and "no optimum" not in fly.output
    doc = json.loads((tmp_path / "f.json").read_text())
    for record, measured, gap in zip(doc["rollouts"], doc["measured"], doc["gap_pct"],
                                     strict=True):
        assert measured["energy_pct"] == record["energy"] <= 100.0
        assert (gap is not None) == (record["termination"] == "all_found")
    assert "5 figures" in fly.output


def test_the_note_under_fly_says_what_flown_is_beside_the_prediction(planar):
    """The grid (and a backend built on it) flies the world model: one number; rotorpy
    measures its own quadrotor against the paper's relative cost, and the note says so."""
    from windscout.flight.run import energy_note

    for backend in ("grid", "tests.flight_backends:Slow"):
        assert energy_note(planar, backend).startswith("flown % = energy %")
    words = energy_note(planar, "rotorpy")
    assert "rotorpy's electrical energy" in words and "not a vehicle's watts" in words
    assert f"power.battery_wh ({planar.power.battery_wh:g} Wh)" in words


def test_the_old_spellings_fly_as_the_subcommands_do_and_warn(run_dir, tmp_path):
    """`fly SCENARIO --agent RUN` and `fly --recover --out DIR` (kept for one release) run
    the same flight and recovery as `fly agent` and `fly recover`, after one line of
    deprecation warning on stderr."""
    runs = {}
    for spelling, fly in (("new", ["fly", "agent"]), ("old", ["fly"])):
        out = tmp_path / spelling
        result = runner.invoke(_app(), [*fly, "planar-5x5", "--agent", str(run_dir), "--wind",
                                        "1", "--out", str(out), "--json",
                                        str(tmp_path / f"{spelling}.json")])
        assert result.exit_code == 0, result.output
        warned = result.stderr.splitlines()
        assert warned == ([] if spelling == "new" else [
            "warning: `windscout fly SCENARIO --agent RUN` is deprecated and goes in the next "
            "release; use `windscout fly agent SCENARIO --agent RUN`"]), result.stderr
        runs[spelling] = (json.loads((tmp_path / f"{spelling}.json").read_text()),
                          pd.read_parquet(out / LOG_FILE))
    assert runs["old"][0] == runs["new"][0]
    timings = ["flight_s", "vision_s", "step_s"]  # wall clock, the rest is the flight
    pd.testing.assert_frame_equal(runs["old"][1].drop(columns=timings),
                                  runs["new"][1].drop(columns=timings))
    killed = tmp_path / "killed"  # a run killed before its first step: a journal's header
    journal_path(killed).write_text(json.dumps({
        "windscout_flight_journal": JOURNAL_VERSION, "columns": list(COLUMNS),
        "meta": {"scenario": "planar-5x5"}}) + "\n")
    result = runner.invoke(_app(), ["fly", "--recover", "--out", str(killed)])
    assert result.exit_code == 0 and "recovered 0 steps" in result.output, result.output
    assert "use `windscout fly recover --out DIR`" in result.stderr
    assert (killed / LOG_FILE).exists() and not journal_path(killed).exists()


def test_fly_refuses_bad_input(run_dir, tmp_path):
    app = _app()
    agent = ["fly", "agent", "planar-5x5", "--agent", str(run_dir)]
    for args, words in ((["--backend", "nope"], "unknown flight backend"),
                        (["--backend", "no.such.module:X"], "cannot import"),
                        (["--option", "bad"], "name=value"),
                        (["--layout", "-1"], "--layout")):
        result = runner.invoke(app, [*agent, "--wind", "0", "--out", str(tmp_path / "o"),
                                     *args])
        assert isinstance(result.exception, ConfigError), (args, result.output)
        assert words in str(result.exception)
    result = runner.invoke(app, ["fly", "agent", "exploration-630", "--agent", str(run_dir),
                                 "--out", str(tmp_path / "o")])
    assert isinstance(result.exception, ConfigError) and "Q-table" in str(result.exception)
    assert _segments() == [] and list(tmp_path.iterdir()) == []
    journal_path(tmp_path / "o").write_text("")  # a run into o was killed
    result = runner.invoke(app, [*agent, "--wind", "0", "--out", str(tmp_path / "o")])
    assert isinstance(result.exception, ConfigError)
    assert f"`windscout fly recover --out {tmp_path / 'o'}`" in str(result.exception)
    for args in (["planar-5x5"], ["--agent", str(run_dir)]):  # recover takes only --out
        result = runner.invoke(app, ["fly", "recover", "--out", str(tmp_path / "o"), *args])
        assert result.exit_code == 2 and not (tmp_path / "o").exists(), result.output
        result = runner.invoke(app, ["fly", "--recover", "--out", str(tmp_path / "o"), *args])
        assert isinstance(result.exception, ConfigError) and "only --out" in str(
            result.exception)


@pytest.mark.parametrize("victim, code", [("flight", EXIT_FLIGHT_DIED),
                                          ("vision", EXIT_VISION_DIED)])
def test_a_killed_child_stops_everything_within_2_s(planar, agent, victim, code):
    leg_s = 0.25
    expected = evaluate(agent, planar, 0.0, 0)
    assert expected.steps >= 4
    pipe = FlightPipeline(planar, "tests.flight_backends:Slow", {"leg_s": leg_s}).start()
    pids = pipe.pids
    killed = {}

    def kill():
        killed["at"] = time.monotonic()
        os.kill(pids[victim], signal.SIGKILL)

    timer = threading.Timer(leg_s / 2, kill)

    class Recorder(FlightRecorder):
        def add(self, *args):
            super().add(*args)
            if len(self.rows) == 2:  # kill in the middle of the third leg
                timer.start()

    recorder = Recorder()
    try:
        with pytest.raises(FlightFault) as fault:
            fly_agent(agent, planar, 0.0, 0, pipe, recorder)
    finally:
        pipe.close()
        stopped = time.monotonic()
        timer.cancel()
    assert fault.value.exit_code == code and victim in str(fault.value)
    assert stopped - killed["at"] < 2.0
    assert not any(_alive(pid) for pid in pids.values())
    assert _segments() == []
    log = recorder.frame()  # the steps flown before the fault, as flown
    assert len(log) == 2 and log["cell"].tolist() == expected.path[:2]


def test_a_hanging_backend_times_out(planar, agent):
    recorder = FlightRecorder()
    pipe = FlightPipeline(planar, "tests.flight_backends:Hang", {"hang_at": 3},
                          leg_timeout_s=0.3, grace_s=0.2).start()
    pids = pipe.pids
    started = time.monotonic()
    try:
        with pytest.raises(FlightFault) as fault:
            fly_agent(agent, planar, 0.0, 0, pipe, recorder)
    finally:
        pipe.close()
    assert fault.value.exit_code == EXIT_TIMEOUT and "0.5 s" in str(fault.value)
    assert time.monotonic() - started < 0.5 + 2.0 + 1.0  # two legs, the timeout, the stop
    assert not any(_alive(pid) for pid in pids.values()) and _segments() == []
    assert len(recorder.rows) == 2


def test_a_failing_backend_and_the_cli_exit_code(run_dir, tmp_path):
    out = tmp_path / "out"
    result = runner.invoke(_app(), ["fly", "agent", "planar-5x5", "--agent", str(run_dir),
                                    "--wind", "0", "--backend", "tests.flight_backends:Fail",
                                    "--option", "fail_at=3", "--out", str(out)])
    assert result.exit_code == EXIT_BACKEND_FAILED, result.output
    assert "the simulator went away" in result.output
    assert len(pd.read_parquet(out / LOG_FILE)) == 2
    summary = json.loads((out / SUMMARY_FILE).read_text())
    assert summary["exit_code"] == EXIT_BACKEND_FAILED and summary["flights"] == 0
    assert _segments() == []


def _fly_cli(args: list[str]) -> None:
    """`windscout fly ARGS` as from a terminal: its own process group (the session a
    terminal's Ctrl-C reaches), the real entry point (`windscout.cli.main`)."""
    os.setsid()
    # A new interpreter raises KeyboardInterrupt on SIGINT; a fork inherits whatever handler
    # an earlier test in this worker left (a library may reset it), so state it here.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.argv = ["windscout", "fly", *args]
    from windscout.cli import main

    main()


def _fly_process(run_dir: Path, out: Path, legs: Path):
    """`windscout fly` in a forked process (the imports are done already) on the slowed grid
    backend, a line in `legs` per leg flown."""
    proc = mp.get_context("fork").Process(target=_fly_cli, args=([
        "agent", "planar-5x5", "--agent", str(run_dir), "--wind", "0", "--backend",
        "tests.flight_backends:Slow", "--option", "leg_s=0.15", "--option",
        f"legs_file={legs}", "--out", str(out)],))
    proc.start()
    return proc


def _legs_flown(legs: Path, n: int, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if legs.exists() and len(legs.read_text().splitlines()) >= n:
            return
        time.sleep(0.02)
    raise AssertionError(f"fewer than {n} legs flown")


def _children(pid: int, timeout_s: float = 60.0) -> list[int]:
    """The flight and vision processes of `pid`, once it has started them (not
    multiprocessing's resource tracker, its other child)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        kids = []
        try:
            for kid in Path(f"/proc/{pid}/task/{pid}/children").read_text().split():
                if b"resource_tracker" not in Path(f"/proc/{kid}/cmdline").read_bytes():
                    kids.append(int(kid))
        except FileNotFoundError:
            kids = []
        if len(kids) >= 2:
            return kids
        time.sleep(0.05)
    raise AssertionError("the pipeline's children did not start")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, EXIT_INTERRUPTED),
                                       (signal.SIGTERM, EXIT_TERMINATED)])
def test_ctrl_c_or_sigterm_stops_cleanly_and_keeps_the_log(run_dir, tmp_path, sig, code):
    out = tmp_path / "out"
    proc = _fly_process(run_dir, out, tmp_path / "legs")
    kids = _children(proc.pid)
    _legs_flown(tmp_path / "legs", 2)
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)  # as a terminal's Ctrl-C: the whole group
    else:
        os.kill(proc.pid, sig)  # as `kill PID` of the planner
    proc.join(10)
    assert proc.exitcode == code
    assert not any(_alive(k) for k in kids) and _segments(proc.pid) == []
    assert 1 <= len(pd.read_parquet(out / LOG_FILE))  # the steps the planner finished
    assert json.loads((out / SUMMARY_FILE).read_text())["exit_code"] == code
    assert sorted(p.name for p in tmp_path.iterdir()) == ["legs", "out"]  # no journal left


def _journal_steps(journal: Path, n: int, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if journal.exists() and journal.read_text().count('{"step"') >= n:
            return
        time.sleep(0.02)
    raise AssertionError(f"fewer than {n} steps in {journal}")


def test_a_killed_planner_stops_its_children_and_keeps_every_step(planar, agent, run_dir,
                                                                    tmp_path):
    """kill -9 of the planner: its children stop within 2 s and unlink the shared memory,
    no temporary file is left, and the journal holds every step it finished, which
    `fly --recover` writes as the flight log."""
    out = tmp_path / "out"
    proc = _fly_process(run_dir, out, tmp_path / "legs")
    kids = _children(proc.pid)
    _journal_steps(journal_path(out), 2)
    proc.kill()
    proc.join(5)
    killed = time.monotonic()
    while any(_alive(k) for k in kids) and time.monotonic() - killed < 2.0:
        time.sleep(0.02)
    assert not any(_alive(k) for k in kids)
    deadline = time.monotonic() + 2.0
    while _segments(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert _segments(proc.pid) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["legs", "out.journal.jsonl"]
    kept = FlightRecorder.from_journal(journal_path(out)).frame()
    flown = len(kept)
    expected = evaluate(agent, planar, 0.0, 0)
    assert flown >= 2 and kept["cell"].tolist() == expected.path[:flown]
    assert kept["step"].tolist() == list(range(1, flown + 1))
    result = runner.invoke(_app(), ["fly", "recover", "--out", str(out)])
    assert result.exit_code == 0, result.output
    pd.testing.assert_frame_equal(pd.read_parquet(out / LOG_FILE), kept)
    summary = json.loads((out / SUMMARY_FILE).read_text())
    assert summary["recovered"] and summary["steps"] == flown and summary["flights"] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["legs", "out"]
    again = runner.invoke(_app(), ["fly", "recover", "--out", str(out)])
    assert isinstance(again.exception, ConfigError) and "no flight journal" in str(
        again.exception)


def test_the_next_fly_removes_the_segments_of_a_run_killed_with_its_children(run_dir,
                                                                             tmp_path):
    """kill -9 of the planner and its children together leaves the segment nobody unlinks;
    the next `fly` removes it (its name carries the dead pid) and no other: not a live
    process's windscout segment, not another program's."""
    proc = _fly_process(run_dir, tmp_path / "out", tmp_path / "legs")
    kids = _children(proc.pid)
    _legs_flown(tmp_path / "legs", 1)
    left = _segments(proc.pid)
    assert len(left) == 1
    os.killpg(proc.pid, signal.SIGKILL)  # the whole group at once: nobody cleans up
    proc.join(5)
    deadline = time.monotonic() + 5.0
    while any(_alive(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert _segments(proc.pid) == left  # left for good, until a fly sees it
    live = shared_memory.SharedMemory(f"{SHM_PREFIX}{os.getpid()}-{os.urandom(4).hex()}",
                                      create=True, size=64)  # this process's: alive
    other = shared_memory.SharedMemory(f"not-{SHM_PREFIX}{proc.pid}-{os.urandom(4).hex()}",
                                       create=True, size=64)  # another program's
    try:
        result = runner.invoke(_app(), ["fly", "agent", "planar-5x5", "--agent", str(run_dir),
                                        "--wind", "0", "--out", str(tmp_path / "next")])
        assert result.exit_code == 0, result.output
        assert _segments(proc.pid) == []
        present = set(os.listdir("/dev/shm"))
        assert live.name in present and other.name in present
    finally:
        for segment in (live, other):
            segment.close()
            segment.unlink()


def test_fly_out_never_replaces_a_folder_windscout_did_not_write(run_dir, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.txt").write_text("three years")
    args = ["fly", "agent", "planar-5x5", "--agent", str(run_dir), "--wind", "0", "--out"]
    result = runner.invoke(_app(), [*args, str(mine)])
    assert isinstance(result.exception, ConfigError)
    assert "thesis.txt" in str(result.exception)
    assert (mine / "thesis.txt").read_text() == "three years"
    ours = tmp_path / "ours"
    assert runner.invoke(_app(), [*args, str(ours)]).exit_code == 0
    again = runner.invoke(_app(), [*args, str(ours)])  # windscout's folder, as it wrote it
    assert again.exit_code == 0, again.output
    (ours / "notes.md").write_text("flown on Tuesday")
    result = runner.invoke(_app(), [*args, str(ours)])
    assert isinstance(result.exception, ConfigError) and "notes.md" in str(result.exception)
    assert (ours / "notes.md").read_text() == "flown on Tuesday"
    assert (ours / LOG_FILE).exists()
