"""The rotorpy flight backend: legs end at their points, hover energy is hover power × time,
headwinds cost more than tailwinds, gusts have the configured RMS and replay from their seed,
frames follow the vehicle's true pose, and a tilted camera at zero attitude is the nadir one.

Legs are short (16 m cells at 8 m/s: a few hundred 100 Hz steps) to keep the file fast."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from windscout.config import load_scenario
from windscout.errors import ConfigError, WindscoutError
from windscout.flight.backend import BackendTimeout, make_backend
from windscout.flight.quadrotor import hover_power_w, paper_quad_params
from windscout.flight.rotorpy_backend import LegReference, RotorpyBackend
from windscout.physics.gusts import DrydenGusts
from windscout.vision import Balls, ColourDetector, NumpyRenderer, PinholeCamera

SMALL = {"world.cell_m": [16.0, 16.0], "uav.ground_speed_mps": 8.0}
ALT_M = 30.0


def _cfg(**extra):
    return load_scenario("planar-5x5", {**SMALL, **extra})


def _backend(level: float = 0.0, **options) -> RotorpyBackend:
    backend = make_backend("rotorpy", _cfg(), wind_level=level, **options)
    assert isinstance(backend, RotorpyBackend)
    return backend


def test_a_leg_ends_within_tolerance_of_its_points():
    backend = _backend(0.5)
    start = np.array([8.0, 8.0, ALT_M])
    backend.take_off(start)
    points = np.array([[8.0, 8.0, ALT_M], [16.0, 8.0, ALT_M], [24.0, 8.0, ALT_M]])
    captures = backend.fly_leg(points, 8.0, ("segmentation", "depth"), timeout_s=120.0)
    assert len(captures) == 3
    end = backend.telemetry()
    assert np.linalg.norm(end.position_m - points[-1]) <= backend.tolerance_m + 1e-9
    assert np.linalg.norm(end.velocity_mps) <= 0.3
    times = [c.telemetry.time_s for c in captures]
    assert times == sorted(times)
    for point, cap in zip(points, captures, strict=True):
        assert np.linalg.norm(cap.telemetry.position_m - point) < 0.5
        assert cap.frames["segmentation"].shape == (144, 256, 3)
        assert cap.frames["depth"].dtype == np.float32
    energies = [c.telemetry.energy_j for c in captures]
    assert 0.0 <= energies[0] < energies[1] < energies[2] <= end.energy_j
    assert end.energy_pct == pytest.approx(100 * end.energy_j / (89.2 * 3600))


def test_hover_energy_is_hover_power_times_time():
    backend = _backend(0.0)
    backend.take_off(np.array([8.0, 8.0, ALT_M]))
    e1 = backend.hover(0.5).energy_j
    e2 = backend.hover(0.5).energy_j
    power = hover_power_w(backend.params)
    assert e1 == pytest.approx(power * 0.5, rel=1e-6)
    assert e2 - e1 == pytest.approx(power * 0.5, rel=1e-6)
    # The paper's drone class hovers on 100-250 W (a 1.5 kg quadrotor).
    assert 100.0 < power < 250.0


def test_an_upwind_leg_costs_more_than_a_downwind_leg():
    """Wind level 1 blows 10 m/s toward +x: flying west at 12 m/s is into the wind (22 m/s
    airspeed), east is with it (2 m/s). Over the same flight time (the reference's) and over
    the whole leg (with the stop), upwind costs more."""
    cfg = _cfg(**{"uav.ground_speed_mps": 12.0})
    same_time, whole = {}, {}
    for name, sign in (("downwind", 1.0), ("upwind", -1.0)):
        backend = RotorpyBackend(cfg, wind_level=1.0)
        start = np.array([40.0, 8.0, ALT_M])
        backend.take_off(start)
        end = start + np.array([sign * 32.0, 0.0, 0.0])
        backend.fly_leg(end[None, :], 12.0, (), 120.0)
        log = backend.last_leg
        assert np.linalg.norm(log.position_m[-1] - end) <= backend.tolerance_m
        same_time[name] = log.energy_j[np.searchsorted(log.time_s, log.reference.duration_s)]
        whole[name] = log.energy_j[-1]
    assert same_time["upwind"] > 1.05 * same_time["downwind"]
    assert whole["upwind"] > 1.1 * whole["downwind"]


def test_gusts_have_the_configured_rms_and_replay_from_their_seed():
    amplitude = 3.0
    gusts = DrydenGusts(np.array([4.0, -1.0, 0.0]), amplitude, length_m=10.0, airspeed_mps=20.0,
                        seed=7)  # τ = 0.5 s
    times = np.arange(150_000) * 0.01
    series = np.array([gusts.gust(t) for t in times])
    assert np.std(series[:, 0]) == pytest.approx(amplitude / np.sqrt(2), rel=0.08)
    assert np.std(series[:, 1]) == pytest.approx(amplitude / np.sqrt(2), rel=0.08)
    assert np.sqrt(np.mean(np.sum(series[:, :2] ** 2, axis=1))) == pytest.approx(amplitude,
                                                                                  rel=0.08)
    assert np.all(series[:, 2] == 0.0)
    # Correlated over τ = L / V: the autocorrelation at lag τ is about e^-1.
    x = series[:, 0] - series[:, 0].mean()
    lag = 50
    rho = np.dot(x[:-lag], x[lag:]) / np.dot(x, x)
    assert rho == pytest.approx(np.exp(-1.0), abs=0.08)
    # rotorpy's interface adds the mean; the same seed replays bit for bit whatever is asked.
    again = DrydenGusts(np.array([4.0, -1.0, 0.0]), amplitude, 10.0, 20.0, seed=7)
    assert np.array_equal(again.update(123.45, np.zeros(3)), gusts.update(123.45, np.zeros(3)))
    assert np.array_equal(again.gust(0.0), series[0])
    other = DrydenGusts(np.zeros(3), amplitude, 10.0, 20.0, seed=8)
    assert not np.array_equal(other.gust(0.0), series[0])


def test_a_gusty_flight_replays_bit_for_bit_from_its_seed():
    cfg = _cfg(**{"wind.kind": "gusts", "wind.gust_mps": 3.0})

    def flight(seed: int) -> np.ndarray:
        backend = RotorpyBackend(cfg, wind_level=0.5, seed=seed)
        backend.take_off(np.array([8.0, 8.0, ALT_M]))
        backend.hover(0.5)
        return np.concatenate([backend.last_leg.position_m.ravel(),
                               backend.last_leg.wind_mps.ravel(), backend.last_leg.power_w])

    first = flight(3)
    assert np.array_equal(first, flight(3))
    assert not np.array_equal(first, flight(4))


def test_frames_at_a_displaced_true_position_shift_the_detection():
    """The vehicle hovers 3 m east and 2 m south of the ball's cell centre: geolocated from
    the nominal pose (the centre) the detection is off by the drift; from the telemetry's true
    pose it is on the ball."""
    cfg = _cfg()
    backend = RotorpyBackend(cfg, wind_level=0.0)
    ball = backend.balls.positions_m[0]
    drift = np.array([3.0, -2.0, 0.0])
    nominal = np.array([ball[0], ball[1], ALT_M])
    backend.take_off(nominal + drift)
    capture = backend.fly_leg((nominal + drift)[None, :], 8.0, ("segmentation",), 60.0)[0]
    detector = ColourDetector(backend.camera)
    seen = capture.frames["segmentation"]
    from_nominal = detector.detect(seen, nominal).positions_m
    from_true = detector.detect(seen, capture.telemetry.position_m).positions_m
    assert len(from_nominal) == 1
    np.testing.assert_allclose(from_nominal[0], ball - drift[:2], atol=0.1)
    np.testing.assert_allclose(from_true[0], ball, atol=0.1)


@settings(max_examples=15, deadline=None)
@given(x=st.floats(-20, 20), y=st.floats(-20, 20), z=st.floats(5, 60))
def test_a_tilted_camera_at_zero_attitude_is_the_nadir_camera(x, y, z):
    renderer = NumpyRenderer(PinholeCamera(), texture_seed=2)
    balls = Balls(np.array([[1.0, 2.0], [-6.0, 3.5], [12.0, -4.0]]), np.array([0.4, 1.0, 2.0]))
    nadir = renderer.render((x, y, z), balls)
    tilted = renderer.render((x, y, z), balls, rotation=np.eye(3))
    for stream in ("segmentation", "depth", "scene"):
        assert np.array_equal(getattr(nadir, stream), getattr(tilted, stream))
    camera = renderer.camera
    u, v = np.array([0.0, 100.5, 255.0]), np.array([3.0, 71.5, 143.0])
    np.testing.assert_allclose(camera.pixel_to_ground(u, v, (x, y, z), np.eye(3)),
                               camera.pixel_to_ground(u, v, (x, y, z)), rtol=0, atol=1e-9)


def test_a_tilted_camera_geolocates_what_it_sees():
    """Pitched 20°, a ball near the nadir point appears shifted in the image; geolocation with
    the rotation puts it back on the ball, the nadir formula does not."""
    camera = PinholeCamera()
    renderer = NumpyRenderer(camera)
    balls = Balls(np.array([[2.0, 1.0]]), np.array([0.4]))
    rotation = Rotation.from_euler("y", 20, degrees=True).as_matrix()
    seg = renderer.segmentation((0.0, 0.0, ALT_M), balls, rotation)
    detector = ColourDetector(camera)
    tilted = detector.detect(seg, (0.0, 0.0, ALT_M), rotation).positions_m
    flat = detector.detect(seg, (0.0, 0.0, ALT_M)).positions_m
    np.testing.assert_allclose(tilted[0], [2.0, 1.0], atol=0.2)
    assert np.linalg.norm(flat[0] - [2.0, 1.0]) > 5.0
    # A ray above the horizon meets no ground.
    up = Rotation.from_euler("y", 120, degrees=True).as_matrix()
    assert np.isnan(camera.pixel_to_ground(127.5, 71.5, (0.0, 0.0, ALT_M), up)).all()
    assert np.isinf(renderer.depth((0.0, 0.0, ALT_M), balls, up)[71, 127])


def test_the_body_camera_follows_the_attitude():
    """At rest in calm air the attitude is level: the body camera films the nadir frame; in a
    crosswind leg the vehicle banks, and the body camera's frame differs from the nadir one."""
    cfg = _cfg()
    nadir = RotorpyBackend(cfg, wind_level=0.0)
    body = RotorpyBackend(cfg, wind_level=0.0, camera="body")
    point = np.array([[8.0, 8.0, ALT_M]])
    frames = []
    for backend in (nadir, body):
        backend.take_off(point[0])
        frames.append(backend.fly_leg(point, 8.0, ("segmentation",), 60.0)[0])
    assert np.array_equal(frames[0].frames["segmentation"], frames[1].frames["segmentation"])
    tilted_tel = replace(frames[1].telemetry,
                         attitude_quat=Rotation.from_euler("x", 15, degrees=True).as_quat())
    assert not np.array_equal(body._frames(tilted_tel, ("segmentation",))["segmentation"],
                              nadir._frames(tilted_tel, ("segmentation",))["segmentation"])
    np.testing.assert_allclose(body.camera_rotation(tilted_tel),
                               Rotation.from_euler("x", 15, degrees=True).as_matrix())
    assert nadir.camera_rotation(tilted_tel) is None


def test_the_reference_flies_at_constant_speed_with_bounded_acceleration():
    ref = LegReference(np.array([[0.0, 0, 30], [100.0, 0, 30]]), 22.0, 8.0)
    times = np.arange(0.0, ref.duration_s, 0.01)
    states = [ref.at(t) for t in times]
    speed = np.array([np.linalg.norm(v) for _x, v, _a in states])
    accel = np.array([np.linalg.norm(a) for _x, _v, a in states])
    assert speed.max() == pytest.approx(22.0) and accel.max() <= 8.0 + 1e-9
    assert ref.at(ref.duration_s)[0] == pytest.approx([100.0, 0, 30])
    # A short leg never reaches the cruise speed and still ends at rest on its point.
    short = LegReference(np.array([[0.0, 0, 30], [10.0, 0, 30]]), 22.0, 8.0)
    assert short.peak_mps < 22.0 and short.cruise_s == 0.0
    assert short.at(short.duration_s)[0] == pytest.approx([10.0, 0, 30])


@settings(max_examples=25, deadline=None)
@given(points=st.lists(st.tuples(st.floats(-200, 200), st.floats(-200, 200), st.floats(10, 60)),
                       min_size=2, max_size=5),
       speed=st.floats(1.0, 30.0), accel=st.floats(1.0, 15.0))
def test_any_reference_starts_and_ends_at_rest_on_its_points(points, speed, accel):
    ref = LegReference(np.array(points), speed, accel)
    x0, v0, _ = ref.at(0.0)
    x1, v1, _ = ref.at(ref.duration_s)
    np.testing.assert_allclose(x0, ref.vertices_m[0], atol=1e-9)
    np.testing.assert_allclose(x1, ref.vertices_m[-1], atol=1e-6)
    assert np.linalg.norm(v0) == 0.0 and np.linalg.norm(v1) < 1e-9
    times = np.linspace(0.0, ref.duration_s, 100)
    assert max(np.linalg.norm(ref.at(t)[1]) for t in times) <= speed + 1e-9
    assert max(np.linalg.norm(ref.at(t)[2]) for t in times) <= accel + 1e-9


def test_bad_use_is_refused_with_a_message():
    with pytest.raises(ConfigError, match="camera"):
        _backend(camera="fisheye")
    backend = _backend()
    with pytest.raises(WindscoutError, match="take_off"):
        backend.fly_leg(np.zeros((1, 3)) + ALT_M, 8.0, (), 10.0)
    backend.take_off(np.array([8.0, 8.0, ALT_M]))
    with pytest.raises(ConfigError, match="stream"):
        backend.fly_leg(np.array([[8.0, 8.0, ALT_M]]), 8.0, ("thermal",), 10.0)
    with pytest.raises(BackendTimeout):
        backend.fly_leg(np.array([[24.0, 8.0, ALT_M]]), 8.0, (), timeout_s=0.0)
    assert paper_quad_params()["k_d"] > 0  # rotor drag: what makes headwinds cost more


def test_the_pipeline_geolocates_a_body_camera_along_its_tilt():
    """A crosswind leg (5 m/s toward +x, flying +y at 8 m/s) over the ball at (40, 24) with
    the body-fixed camera: the vehicle banks ~14°, so the nadir formula would put the ball
    metres off; the vision process geolocates with the capture's rotation and finds it within
    0.3 m — the same detections as the backend's frames geolocated in this process."""
    from windscout.flight.pipeline import FlightPipeline

    cfg = _cfg()
    start = np.array([40.0, 12.0, ALT_M])
    points = np.array([[40.0, 24.0, ALT_M], [40.0, 32.0, ALT_M]])
    with FlightPipeline(cfg, "rotorpy", options={"camera": "body"}) as pipe:
        pipe.begin(0.5, 0, start)
        result = pipe.fly_move(points, 8.0)
    balls = RotorpyBackend(cfg, wind_level=0.5).balls.positions_m
    assert len(result.positions_m) >= 1
    for found in result.positions_m:
        assert np.linalg.norm(balls - found, axis=1).min() < 0.3
    assert np.linalg.norm(result.positions_m - [40.0, 24.0], axis=1).min() < 0.3
    # The same flight in this process: the frames are tilted, the nadir formula is off.
    backend = RotorpyBackend(cfg, wind_level=0.5, camera="body")
    backend.take_off(start)
    captures = backend.fly_leg(points, 8.0, ("segmentation",), 60.0)
    detector = ColourDetector(backend.camera)
    tilted, flat = [], []
    for cap in captures:
        seg, tel = cap.frames["segmentation"], cap.telemetry
        tilted.append(detector.detect(seg, tel.position_m, backend.camera_rotation(tel))
                      .positions_m)
        flat.append(detector.detect(seg, tel.position_m).positions_m)
    np.testing.assert_array_equal(np.concatenate(tilted), result.positions_m)
    flat = np.concatenate(flat)
    assert len(flat) and np.linalg.norm(balls[None] - flat[:, None], axis=2).min() > 2.0
