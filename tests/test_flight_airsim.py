"""The airsim backend: the real `cosysairsim` client against windscout's fake AirSim server on
loopback (msgpack-rpc on an ephemeral port), so the client's encode and decode paths run."""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from windscout.cli import main as cli_main
from windscout.config import load_scenario
from windscout.errors import ConfigError, WindscoutError
from windscout.flight.airsim_backend import (
    AirSimBackend,
    airsim_settings,
    attitude_world,
    ned_from_world,
    world_from_ned,
)
from windscout.flight.airsim_fake import FakeAirSim, SilentServer
from windscout.flight.backend import STREAMS, BackendTimeout, make_backend
from windscout.world.grid import UP
from windscout.world.model import SurveyModel

EAST, NE, WEST = 0, 1, 4  # actions (SPEC §1)
STEP_S = 0.25  # sim seconds per clock step: the tests' legs take a dozen steps
CFG = load_scenario("planar-5x5")
MODEL = SurveyModel(CFG)


def _backend(fake: FakeAirSim, wind: float = 0.0, **options) -> AirSimBackend:
    return make_backend("airsim", CFG, wind_level=wind, port=fake.port,
                        **{"timeout_s": 2, "step_s": STEP_S, **options})


def _move_poses(cell: int, action: int) -> np.ndarray:
    return MODEL.perception(0).poses(cell, action)


START = MODEL.grid.index(CFG.world.start)
NEXT = int(MODEL.grid.next_cell[START, NE])


@pytest.fixture(scope="module")
def flown():
    """Take off at the start cell, fly NE then E (onto the ball at cell (2, 1)), all streams."""
    with FakeAirSim(CFG) as fake:
        backend = _backend(fake, wind=1.0)
        try:
            start = backend.take_off(MODEL.grid.centres_m[START])
            legs = [backend.fly_leg(_move_poses(START, NE), CFG.uav.ground_speed_mps, STREAMS,
                                    timeout_s=30.0),
                    backend.fly_leg(_move_poses(NEXT, EAST), CFG.uav.ground_speed_mps, STREAMS,
                                    timeout_s=30.0)]
            yield start, legs, fake.wind_ned
        finally:
            backend.close()


def test_take_off_reaches_the_start_pose_with_the_clock_and_energy_at_zero(flown):
    start, _, _ = flown
    np.testing.assert_allclose(start.position_m, MODEL.grid.centres_m[START], atol=1e-9)
    assert start.time_s == 0.0 and start.energy_pct == 0.0 and start.energy_j == 0.0


def test_a_leg_gives_one_capture_per_frame_point_at_that_point(flown):
    _, legs, _ = flown
    for leg, (cell, action) in zip(legs, ((START, NE), (NEXT, EAST)), strict=True):
        poses = _move_poses(cell, action)
        assert len(leg) == len(poses) == CFG.camera.frames_per_move
        for capture, pose in zip(leg, poses, strict=True):
            np.testing.assert_allclose(capture.telemetry.position_m, pose, atol=1e-6)
    # Sim time runs at the ground speed: the NE move is √2 cells long.
    times = [c.telemetry.time_s for leg in legs for c in leg]
    assert np.all(np.diff(times) >= 0)
    np.testing.assert_allclose(legs[0][-1].telemetry.time_s,
                               math.sqrt(2) * 62.0 / CFG.uav.ground_speed_mps, rtol=1e-6)


def test_frames_decode_to_the_streams_shapes_and_equal_the_renderer_at_the_pose(flown):
    _, legs, _ = flown
    balls = MODEL.perception(0).balls
    h, w = MODEL.camera.shape
    for capture in (legs[0][1], legs[1][-1]):
        pose, frames = capture.telemetry.position_m, capture.frames
        seg = frames["segmentation"]
        assert seg.shape == (h, w, 3) and seg.dtype == np.uint8
        assert frames["scene"].shape == (h, w, 3) and frames["scene"].dtype == np.uint8
        assert frames["depth"].shape == (h, w) and frames["depth"].dtype == np.float32
        np.testing.assert_array_equal(frames["segmentation"],
                                      MODEL.renderer.segmentation(pose, balls))
        np.testing.assert_array_equal(frames["depth"], MODEL.renderer.depth(pose, balls))
        np.testing.assert_array_equal(frames["scene"], MODEL.renderer.scene(pose, balls))


def test_detections_in_the_airsim_frames_are_at_the_true_ball(flown):
    _, legs, _ = flown
    last = legs[1][-1]  # above the ball at cell (2, 1)
    found = MODEL.detector.detect(last.frames["segmentation"], last.telemetry.position_m)
    ball = MODEL.grid.centre_m((2, 1, 0))[:2]
    assert len(found) == 1
    np.testing.assert_allclose(found.positions_m[0], ball, atol=0.25)
    # The same as the world model's perception at that pose.
    np.testing.assert_allclose(found.positions_m,
                               MODEL.perception(0).frame_detections(last.telemetry.position_m))


def test_the_scenario_wind_is_set_in_airsim_ned_and_reported_in_world_axes(flown):
    _, legs, wind_ned = flown
    np.testing.assert_allclose(wind_ned, [0.0, 10.0, 0.0])  # +x east 10 m/s is NED east
    np.testing.assert_allclose(legs[0][0].telemetry.wind_mps, [10.0, 0.0, 0.0])


def test_attitude_and_velocity_are_in_world_axes(flown):
    _, legs, _ = flown
    tel = legs[1][1].telemetry  # mid-way along an east move, yaw 0 in AirSim (north)
    np.testing.assert_allclose(tel.velocity_mps, [CFG.uav.ground_speed_mps, 0.0, 0.0],
                               atol=1e-9)
    np.testing.assert_allclose(tel.attitude_quat, [0, 0, math.sqrt(0.5), math.sqrt(0.5)],
                               atol=1e-12)


@pytest.mark.parametrize("wind", [-1.0, 0.0, 0.5])
def test_estimated_energy_of_a_straight_leg_is_the_grids_cost(wind):
    """Flown exactly along the cell line at the ground speed, the power model over the track
    gives the world model's step cost; upwind costs more than downwind."""
    with FakeAirSim(CFG) as fake:
        backend = _backend(fake, wind=wind)
        try:
            backend.take_off(MODEL.grid.centres_m[START])
            east = backend.fly_leg(_move_poses(START, EAST), 22.0, (), 30.0)[-1].telemetry
            cell = int(MODEL.grid.next_cell[START, EAST])
            west = backend.fly_leg(_move_poses(cell, WEST), 22.0, (), 30.0)[-1].telemetry
        finally:
            backend.close()
    costs = MODEL.cost_table(wind)
    np.testing.assert_allclose(east.energy_pct, costs[START, EAST], rtol=1e-9)
    np.testing.assert_allclose(west.energy_pct - east.energy_pct, costs[cell, WEST], rtol=1e-9)
    np.testing.assert_allclose(west.energy_j,
                               west.energy_pct / 100 * CFG.power.battery_wh * 3600, rtol=1e-12)
    if wind < 0:  # the wind blows west: the east leg is the upwind one
        assert east.energy_pct > west.energy_pct - east.energy_pct
    assert backend.energy_source.startswith("estimate")


def test_climbing_costs_the_scenarios_climb_cost_per_layer():
    cfg = load_scenario("altitude-3d", {"world.altitudes_m": [30.0, 60.0, 90.0]})
    model = SurveyModel(cfg)
    start = model.grid.index(cfg.world.start)
    with FakeAirSim(cfg) as fake:
        backend = make_backend("airsim", cfg, wind_level=0.0, port=fake.port, timeout_s=2,
                               step_s=STEP_S)
        try:
            backend.take_off(model.grid.centres_m[start])
            up = backend.fly_leg(model.perception(0).poses(start, UP), 22.0, (), 30.0)
        finally:
            backend.close()
    np.testing.assert_allclose(up[-1].telemetry.position_m[2], 60.0, atol=1e-6)
    np.testing.assert_allclose(up[-1].telemetry.energy_pct, model.cost_table(0.0)[start, UP],
                               rtol=1e-9)


def test_a_lagging_vehicle_is_filmed_where_it_truly_is_near_each_frame_point():
    """With the fake's velocity lag the vehicle cuts corners and overshoots: each frame is
    taken at its true pose, near (not at) the plan's point, and still finds the ball."""
    with FakeAirSim(CFG, response_s=0.5) as fake:
        backend = _backend(fake, wind=-1.0)
        try:
            backend.take_off(MODEL.grid.centres_m[START])
            legs = [backend.fly_leg(_move_poses(START, NE), 22.0, ("segmentation",), 30.0),
                    backend.fly_leg(_move_poses(NEXT, EAST), 22.0, ("segmentation",), 30.0)]
        finally:
            backend.close()
    balls = MODEL.perception(0).balls
    offsets = []
    for leg, (cell, action) in zip(legs, ((START, NE), (NEXT, EAST)), strict=True):
        for capture, pose in zip(leg, _move_poses(cell, action), strict=True):
            tel = capture.telemetry
            offsets.append(float(np.linalg.norm(tel.position_m - pose)))
            np.testing.assert_array_equal(capture.frames["segmentation"],
                                          MODEL.renderer.segmentation(tel.position_m, balls))
    assert max(offsets) < 2.0 and offsets[4] > 0.5  # the corner at (93, 93) is cut
    last = legs[1][-1]
    found = MODEL.detector.detect(last.frames["segmentation"], last.telemetry.position_m)
    np.testing.assert_allclose(found.positions_m, [MODEL.grid.centre_m((2, 1, 0))[:2]],
                               atol=0.25)
    predicted = MODEL.cost_table(-1.0)[START, NE] + MODEL.cost_table(-1.0)[NEXT, EAST]
    assert last.telemetry.energy_pct != pytest.approx(predicted, rel=1e-6)
    assert last.telemetry.energy_pct == pytest.approx(predicted, rel=0.1)


def test_ball_mesh_recolours_airsims_segmentation_ids_to_the_class_colours():
    with FakeAirSim(CFG) as fake:
        backend = _backend(fake, ball_mesh="Ball_.*", ball_segmentation_id=7)
        try:
            backend.take_off(MODEL.grid.centres_m[START])
            # The fake now paints AirSim's colour of ID 7 (not orange) on the balls.
            assert fake.dispatcher.ball_id == 7 and fake.dispatcher.ground_id == 0
            legs = [backend.fly_leg(_move_poses(START, NE), 22.0, ("segmentation",), 30.0),
                    backend.fly_leg(_move_poses(NEXT, EAST), 22.0, ("segmentation",), 30.0)]
        finally:
            backend.close()
    last = legs[1][-1]
    balls = MODEL.perception(0).balls
    np.testing.assert_array_equal(last.frames["segmentation"],
                                  MODEL.renderer.segmentation(last.telemetry.position_m, balls))
    assert len(MODEL.detector.detect(last.frames["segmentation"], last.telemetry.position_m))


def _fly_east(backend):
    """Take off at the start cell, fly one leg east filming segmentation, close; the leg."""
    try:
        backend.take_off(MODEL.grid.centres_m[START])
        return backend.fly_leg(_move_poses(START, EAST), 22.0, ("segmentation",), 30.0)
    finally:
        backend.close()


def test_a_ball_mesh_matching_nothing_is_a_config_error():
    with FakeAirSim(CFG) as fake, pytest.raises(ConfigError, match="ball_mesh"):
        _backend(fake, ball_mesh="Sphere_.*")


def test_the_fake_option_serves_the_fake_from_the_backends_process():
    leg = _fly_east(make_backend("airsim", CFG, wind_level=0.0, fake=True, timeout_s=2,
                                 step_s=STEP_S))
    np.testing.assert_allclose(leg[-1].telemetry.position_m,
                               MODEL.grid.centres_m[MODEL.grid.next_cell[START, EAST]],
                               atol=1e-6)


def test_a_server_that_stops_answering_times_out_within_timeout_s():
    with FakeAirSim(CFG) as fake:
        backend = _backend(fake)
        try:
            backend.take_off(MODEL.grid.centres_m[START])
            fake.stall()
            begin = time.monotonic()
            with pytest.raises(BackendTimeout, match="did not answer within 2 s"):
                backend.fly_leg(_move_poses(START, EAST), 22.0, STREAMS, 30.0)
            elapsed = time.monotonic() - begin
        finally:
            backend.close()
    assert 0.9 < elapsed <= 2.75


def test_a_server_that_never_answers_is_a_one_line_error_within_timeout_s():
    with SilentServer() as silent:
        begin = time.monotonic()
        with pytest.raises(WindscoutError) as info:
            make_backend("airsim", CFG, wind_level=0.0, port=silent.port, timeout_s=2)
        elapsed = time.monotonic() - begin
    message = str(info.value)
    assert "no AirSim server answered" in message and f"127.0.0.1:{silent.port}" in message
    assert "\n" not in message and 0.9 < elapsed <= 2.75


def test_no_server_is_a_one_line_error_naming_the_address():
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    begin = time.monotonic()
    with pytest.raises(WindscoutError) as info:
        make_backend("airsim", CFG, wind_level=0.0, port=port, timeout_s=2)
    message = str(info.value)
    assert message.startswith(f"no AirSim server at 127.0.0.1:{port}; start AirSim/Colosseum")
    assert "\n" not in message and time.monotonic() - begin < 2.0


@pytest.mark.parametrize("options, match", [
    ({"timeout_s": 1.5}, "whole number of seconds >= 2"),
    ({"timeout_s": 1}, "whole number of seconds >= 2"),
    ({"step_s": 0.0}, "step_s must be > 0"),
    ({"port": 70000}, "port must be an integer"),
])
def test_bad_options_are_config_errors(options, match):
    with pytest.raises(ConfigError, match=match):
        make_backend("airsim", CFG, wind_level=0.0, **options)


def test_unknown_streams_and_legs_before_take_off_are_refused():
    with FakeAirSim(CFG) as fake:
        backend = _backend(fake)
        try:
            with pytest.raises(WindscoutError, match="take off first"):
                backend.fly_leg(_move_poses(START, EAST), 22.0, (), 30.0)
            backend.take_off(MODEL.grid.centres_m[START])
            with pytest.raises(ConfigError, match="unknown camera streams"):
                backend.fly_leg(_move_poses(START, EAST), 22.0, ("thermal",), 30.0)
        finally:
            backend.close()


finite = st.floats(-1e4, 1e4, allow_nan=False)


@given(st.tuples(finite, finite, finite))
def test_world_and_ned_round_trip(xyz):
    world = np.array(xyz)
    ned = ned_from_world(world)
    assert ned[0] == world[1] and ned[1] == world[0] and ned[2] == -world[2]
    np.testing.assert_array_equal(world_from_ned(ned), world)


@given(st.floats(-179.0, 179.0))
def test_airsim_yaw_clockwise_from_north_is_world_yaw_counter_clockwise_from_east(yaw_deg):
    from scipy.spatial.transform import Rotation

    q = attitude_world(Rotation.from_euler("z", yaw_deg, degrees=True).as_quat())
    heading = Rotation.from_quat(q).apply([1.0, 0.0, 0.0])  # the body's forward axis
    expected = math.radians(90.0 - yaw_deg)
    np.testing.assert_allclose(heading, [math.cos(expected), math.sin(expected), 0.0],
                               atol=1e-9)


unit = st.floats(-1.0, 1.0, allow_nan=False)


@given(st.tuples(unit, unit, unit, unit).filter(lambda q: sum(c * c for c in q) > 1e-3))
def test_attitude_is_the_matrix_change_of_axes(q):
    """Any AirSim attitude: the world-frame rotation is NED->ENU · R · FLU->FRD (scipy)."""
    from scipy.spatial.transform import Rotation

    swap = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    flip = np.diag([1.0, -1.0, -1.0])
    expected = swap @ Rotation.from_quat(q).as_matrix() @ flip
    got = attitude_world(np.array(q))
    assert got[3] >= 0 and abs(np.linalg.norm(got) - 1.0) < 1e-12
    np.testing.assert_allclose(Rotation.from_quat(got).as_matrix(), expected, atol=1e-9)


def test_airsim_fake_command_serves_a_backend_from_another_process():
    """The README's recipe: `windscout airsim-fake` in one process, the backend in another."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = subprocess.Popen(
        [sys.executable, "-m", "windscout", "airsim-fake", "planar-5x5", "--port", str(port)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        line = server.stdout.readline()
        assert f"127.0.0.1:{port}" in line, server.stderr.read()
        leg = _fly_east(make_backend("airsim", CFG, wind_level=0.5, port=port, timeout_s=5,
                                     step_s=STEP_S))
        assert leg[-1].frames["segmentation"].shape == (144, 256, 3)
        server.send_signal(signal.SIGINT)
        assert server.wait(10) == 0
    finally:
        server.kill()
        server.wait()


def test_airsim_settings_give_the_backends_camera_at_the_scenarios_size(tmp_path, monkeypatch,
                                                                       capsys):
    cfg = load_scenario("planar-5x5", {"camera.width_px": 320, "camera.height_px": 180})
    settings = airsim_settings(cfg)
    camera = settings["Vehicles"]["drone"]["Cameras"]["bottom_center"]
    assert {c["ImageType"] for c in camera["CaptureSettings"]} == {0, 2, 5}
    assert all((c["Width"], c["Height"], c["FOV_Degrees"]) == (320, 180, 90.0)
               for c in camera["CaptureSettings"])
    assert camera["Pitch"] == -90.0 and settings["ClockType"] == "SteppableClock"
    out = tmp_path / "settings.json"
    monkeypatch.setattr(sys, "argv", ["windscout", "airsim-settings", "planar-5x5", "--set",
                                      "camera.width_px=320", "--set", "camera.height_px=180",
                                      "--out", str(out)])
    with pytest.raises(SystemExit) as exit_:
        cli_main()
    assert exit_.value.code == 0 and json.loads(out.read_text()) == settings


def test_airsim_fake_on_a_port_in_use_is_a_one_line_error(monkeypatch, capsys):
    with FakeAirSim(CFG) as fake:
        monkeypatch.setattr(sys, "argv", ["windscout", "airsim-fake", "planar-5x5", "--port",
                                          str(fake.port)])
        with pytest.raises(SystemExit) as exit_:
            cli_main()
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1
    assert err.startswith(f"error: the fake AirSim server cannot listen on 127.0.0.1:{fake.port}")
