"""Camera, renderer, detector and drawing (SPEC §3): the behaviour a user relies on."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from windscout.vision import (
    Balls,
    ColourDetector,
    Detections,
    NumpyRenderer,
    Palette,
    PinholeCamera,
    draw_detections,
)

CAMERA = PinholeCamera()
RENDERER = NumpyRenderer(CAMERA)
DETECTOR = ColourDetector(CAMERA)
FAST = settings(deadline=None, max_examples=60)

coords = st.floats(-500.0, 500.0, allow_nan=False)
heights = st.floats(5.0, 120.0, allow_nan=False)
# At 30 m a ball needs r >= 0.3 m to cover min_area_px = 4 pixel centres wherever it lies
# (r = 0.3 m covers 4..10); r = 0.2 m needs <= 20 m. Smaller balls vanish: SPEC §3.
radii = st.floats(0.3, 0.5, allow_nan=False)
unit = st.floats(0.0, 1.0, allow_nan=False)


def one_ball(x: float, y: float, r: float) -> Balls:
    return Balls(np.array([[x, y]]), np.array([r]))


def ball_pixels(segmentation: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels with the ball class colour."""
    return (segmentation == np.array(Palette().ball_seg, dtype=np.uint8)).all(axis=-1)


def brute_force_discriminants(xyz: tuple[float, float, float], balls: Balls) -> np.ndarray:
    """Reference ray caster: max over balls of the normalised discriminant at every pixel."""
    d = CAMERA.rays()
    best = np.full(CAMERA.shape, -np.inf)
    for (bx, by), r in zip(balls.positions_m, balls.radii_m, strict=True):
        oc = np.asarray(xyz) - np.array([bx, by, r])
        b = d @ oc
        disc = (b * b - (d * d).sum(-1) * (oc @ oc - r * r)) / (oc @ oc)
        best = np.maximum(best, disc)
    return best


def inside_view_position(xyz: tuple[float, float, float], fx: float, fy: float,
                         margin_m: float = 2.0) -> tuple[float, float]:
    """A ground point whose ball (r <= 0.5 m, Z >= 20 m) lies fully inside the view.

    fx, fy in [0, 1] span the footprint shrunk by margin_m on each side.
    """
    width_m, height_m = CAMERA.footprint_m(xyz[2])
    x = xyz[0] + (fx - 0.5) * (width_m - 2 * margin_m)
    y = xyz[1] + (fy - 0.5) * (height_m - 2 * margin_m)
    return x, y


# ----- camera -------------------------------------------------------------------------------


def test_intrinsics_and_footprint_match_spec():
    assert CAMERA.fx == 128.0 and CAMERA.fy == 128.0
    assert (CAMERA.cx, CAMERA.cy) == (127.5, 71.5)
    assert CAMERA.footprint_m(30.0) == pytest.approx((60.0, 33.75))


def test_image_edges_map_to_footprint_edges():
    xyz = (10.0, -4.0, 30.0)
    corners = CAMERA.pixel_to_ground([-0.5, 255.5], [-0.5, 143.5], xyz)
    np.testing.assert_allclose(corners, [[10.0 - 30.0, -4.0 + 16.875],
                                         [10.0 + 30.0, -4.0 - 16.875]])


def test_rays_follow_the_axis_convention_and_are_cached():
    rays = CAMERA.rays()
    assert rays.shape == (144, 256, 3) and rays.dtype == np.float64
    np.testing.assert_allclose(rays[0, 255], [127.5 / 128, 71.5 / 128, -1.0])  # top right: +x, +y
    assert CAMERA.rays() is rays
    assert not rays.flags.writeable


@given(u=st.floats(-50, 300), v=st.floats(-50, 200), x=coords, y=coords, z=heights)
def test_pixel_ground_round_trip(u, v, x, y, z):
    xyz = (x, y, z)
    ground = CAMERA.pixel_to_ground(u, v, xyz)
    assert ground.shape == (2,)
    np.testing.assert_allclose(CAMERA.ground_to_pixel(ground, xyz), [u, v], atol=1e-6)


def test_pixel_to_ground_is_vectorised():
    u, v = np.meshgrid(np.arange(4.0), np.arange(3.0))
    ground = CAMERA.pixel_to_ground(u, v, (0.0, 0.0, 12.8))
    assert ground.shape == (3, 4, 2)
    np.testing.assert_allclose(ground[1, 2], [(2 - 127.5) * 0.1, -(1 - 71.5) * 0.1])


# ----- render -> detect ---------------------------------------------------------------------


@FAST
@given(cx=coords, cy=coords, fractions=st.lists(st.tuples(unit, unit, radii), min_size=1,
                                                 max_size=4))
def test_every_ball_in_view_is_found_within_1m(cx, cy, fractions):
    check_balls_found(cx, cy, 30.0, fractions)


@FAST
@given(cx=coords, cy=coords, fractions=st.lists(st.tuples(unit, unit, st.floats(0.2, 0.5)),
                                                 min_size=1, max_size=4))
def test_balls_from_20cm_are_found_at_20m(cx, cy, fractions):
    check_balls_found(cx, cy, 20.0, fractions)


def check_balls_found(cx: float, cy: float, z: float,
                      fractions: list[tuple[float, float, float]]) -> None:
    xyz = (cx, cy, z)
    positions = np.array([inside_view_position(xyz, fx, fy) for fx, fy, _ in fractions])
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=-1)
    assume((gaps + np.eye(len(positions)) * 1e9).min() > 2.0)  # separate blobs
    balls = Balls(positions, np.array([r for _, _, r in fractions]))
    detections = DETECTOR.detect(RENDERER.segmentation(xyz, balls), xyz)
    assert len(detections) == len(balls)
    errors = np.linalg.norm(positions[:, None] - detections.positions_m[None], axis=-1)
    assert errors.min(axis=1).max() < 1.0


def test_ground_position_error_distribution(record_property):
    rng = np.random.default_rng(7)
    errors = []
    for _ in range(200):
        xyz = (*rng.uniform(-1000, 1000, 2), 30.0)
        position = inside_view_position(xyz, *rng.uniform(0, 1, 2))
        balls = one_ball(*position, rng.uniform(0.3, 0.5))
        detections = DETECTOR.detect(RENDERER.segmentation(xyz, balls), xyz)
        assert len(detections) == 1
        errors.append(np.linalg.norm(detections.positions_m[0] - position))
    errors = np.array(errors)
    summary = {"mean_m": errors.mean(), "p95_m": np.percentile(errors, 95), "max_m": errors.max()}
    print("ground position error at 30 m over 200 balls:",
          ", ".join(f"{k} {v:.3f}" for k, v in summary.items()))
    for key, value in summary.items():
        record_property(key, float(value))
    # The formula assumes the ground plane; the ball's centroid sits at height ~r, so the bias
    # grows with the off-centre distance (~ d·r/Z): up to ~0.6 m at the corners.
    assert errors.max() < 1.0


@pytest.mark.parametrize("du", [0.0, 0.25, 0.5, 0.75])
@pytest.mark.parametrize("dv", [0.0, 0.3, 0.5, 0.9])
def test_small_ball_below_is_seen_at_30m_not_at_70m(du, dv):
    for z, expected in ((30.0, 1), (70.0, 0)):
        xyz = (3.0, -7.0, z)
        x, y = CAMERA.pixel_to_ground(CAMERA.cx + du, CAMERA.cy + dv, xyz)
        frame = RENDERER.segmentation(xyz, one_ball(x, y, 0.3))
        assert len(DETECTOR.detect(frame, xyz)) == expected
        # The cause is the pixel count: at 70 m the ball covers 0..3 pixel centres.
        assert (ball_pixels(frame).sum() >= 4) == bool(expected)
        anything = ColourDetector(CAMERA, min_area_px=1)
        assert len(anything.detect(frame, xyz)) == int(ball_pixels(frame).any())


@FAST
@given(fx=unit, fy=unit, cx=coords, cy=coords)
def test_small_ball_anywhere_in_view_is_seen_at_30m_not_at_70m(fx, fy, cx, cy):
    for z, expected in ((30.0, 1), (70.0, 0)):
        xyz = (cx, cy, z)
        balls = one_ball(*inside_view_position(xyz, fx, fy, margin_m=1.0), 0.3)
        assert len(DETECTOR.detect(RENDERER.segmentation(xyz, balls), xyz)) == expected


def test_empty_field_outside_and_two_balls():
    xyz = (50.0, 50.0, 30.0)
    assert len(DETECTOR.detect(RENDERER.segmentation(xyz, Balls.empty()), xyz)) == 0
    outside = one_ball(50.0 + 31.0, 50.0, 0.5)  # footprint half-width 30 m
    assert not RENDERER.balls_in_view(xyz, outside)[0]
    assert len(DETECTOR.detect(RENDERER.segmentation(xyz, outside), xyz)) == 0
    two = Balls(np.array([[40.0, 45.0], [62.0, 58.0]]), np.array([0.4, 0.4]))
    detections = DETECTOR.detect(RENDERER.segmentation(xyz, two), xyz)
    assert len(detections) == 2
    assert detections.centroids_px.shape == (2, 2) and detections.boxes_px.shape == (2, 4)


@settings(deadline=None, max_examples=150)
@given(cx=st.floats(-50, 50), cy=st.floats(-50, 50), z=st.floats(2.0, 80.0),
       bx=st.floats(-1.0, 1.0), by=st.floats(-1.0, 1.0), r=st.floats(0.05, 0.9))
def test_fast_renderer_matches_brute_force_and_culling_is_conservative(cx, cy, z, bx, by, r):
    assume(z > 2 * r + 0.05)
    xyz = (cx, cy, z)
    # Ball centres around the view's edges (|fraction| ~ 1 is the border), in and out of view.
    width_m, height_m = CAMERA.footprint_m(z)
    balls = one_ball(cx + bx * 0.6 * width_m, cy + by * 0.6 * height_m, r)
    disc = brute_force_discriminants(xyz, balls)
    fast = ball_pixels(RENDERER.segmentation(xyz, balls))
    clear = np.abs(disc) > 1e-9  # away from round-off at the exact silhouette
    np.testing.assert_array_equal(fast[clear], (disc >= 0)[clear])
    if (disc >= -1e-9).any():
        assert RENDERER.balls_in_view(xyz, balls)[0]


# ----- detector -----------------------------------------------------------------------------


def test_default_colour_range_separates_the_palette():
    palette = Palette()
    image = np.zeros((144, 256, 3), dtype=np.uint8)
    image[...] = palette.ground_seg
    image[0, 0] = palette.ball_seg
    mask = DETECTOR.mask(image)
    assert mask[0, 0] == 255 and mask.sum() == 255


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.tuples(*[st.integers(0, 255)] * 3),
       st.tuples(*[st.integers(0, 255)] * 3))
def test_colours_inside_is_the_mask_rule(seed, a, b):
    # the numpy statement of the colour range (checks that must not load cv2) = cv2.inRange
    lower = tuple(min(x, y) for x, y in zip(a, b))
    upper = tuple(max(x, y) for x, y in zip(a, b))
    detector = ColourDetector(CAMERA, lower, upper)
    image = np.random.default_rng(seed).integers(0, 256, (144, 256, 3), dtype=np.uint8)
    image[0, 0], image[0, 1] = lower, upper  # the bounds are inside
    assert np.array_equal(detector.colours_inside(image), detector.mask(image) == 255)


def test_min_area_and_8_connectivity():
    image = np.zeros((144, 256, 3), dtype=np.uint8)
    orange = Palette().ball_seg
    for k in range(4):  # a diagonal of 4 pixels: one component with 8-connectivity
        image[10 + k, 20 + k] = orange
    image[100, 100:103] = orange  # 3 pixels: under min_area_px = 4
    detections = DETECTOR.detect(image, (0.0, 0.0, 10.0))
    assert len(detections) == 1
    assert detections.areas_px.tolist() == [4]
    assert detections.boxes_px.tolist() == [[20, 10, 4, 4]]
    np.testing.assert_allclose(detections.centroids_px, [[21.5, 11.5]])
    four = ColourDetector(CAMERA, connectivity=4, min_area_px=1)
    assert len(four.detect(image, (0.0, 0.0, 10.0))) == 4 + 1


@settings(deadline=None, max_examples=100)
@given(seed=st.integers(0, 2**32 - 1), blobs=st.integers(1, 20),
       density=st.sampled_from([0.0, 0.0002, 0.002, 0.05]),
       connectivity=st.sampled_from([4, 8]), min_area=st.integers(1, 5))
def test_banded_fast_path_matches_whole_image_labelling(seed, blobs, density, connectivity,
                                                         min_area):
    rng = np.random.default_rng(seed)
    image = np.zeros((144, 256, 3), dtype=np.uint8)
    for _ in range(blobs):  # small rectangles, touching the borders at times
        u, v = rng.integers(0, 256), rng.integers(0, 144)
        image[v : v + rng.integers(1, 6), u : u + rng.integers(1, 6)] = Palette().ball_seg
    image[rng.random((144, 256)) < density] = Palette().ball_seg
    detector = ColourDetector(CAMERA, min_area_px=min_area, connectivity=connectivity)
    xyz = (1.0, 2.0, 20.0)
    fast, reference = detector.detect(image, xyz), detector.detect_reference(image, xyz)
    order_fast = np.lexsort(fast.boxes_px.T[::-1])
    order_ref = np.lexsort(reference.boxes_px.T[::-1])
    np.testing.assert_array_equal(fast.boxes_px[order_fast], reference.boxes_px[order_ref])
    np.testing.assert_array_equal(fast.areas_px[order_fast], reference.areas_px[order_ref])
    np.testing.assert_allclose(fast.positions_m[order_fast], reference.positions_m[order_ref])


def test_empty_detections():
    empty = Detections.empty()
    assert len(empty) == 0 and empty.positions_m.shape == (0, 2) and empty.boxes_px.shape == (0, 4)


# ----- depth and scene ----------------------------------------------------------------------


def test_depth_of_ground_and_of_a_ball_below():
    xyz = (5.0, 5.0, 30.0)
    ground = RENDERER.depth(xyz, Balls.empty())
    assert ground.shape == (144, 256) and ground.dtype == np.float32
    assert ground[71, 127] == pytest.approx(30.0, rel=1e-4)
    assert ground.min() >= 30.0 - 1e-4
    r = 0.5
    # The ball straight below, its top on the ray of the centre pixel (127, 71).
    top_xy = CAMERA.pixel_to_ground(127, 71, (5.0, 5.0, 30.0 - 2 * r))
    depth = RENDERER.depth(xyz, one_ball(*top_xy, r))
    assert depth[71, 127] == pytest.approx(30.0 - 2 * r, abs=1e-3)


@FAST
@given(cx=coords, cy=coords, fx=unit, fy=unit, r=radii)
def test_depth_is_nearer_exactly_on_ball_pixels(cx, cy, fx, fy, r):
    xyz = (cx, cy, 20.0)
    balls = one_ball(*inside_view_position(xyz, fx, fy), r)
    ground = RENDERER.depth(xyz, Balls.empty())
    depth = RENDERER.depth(xyz, balls)
    on_ball = ball_pixels(RENDERER.segmentation(xyz, balls))
    np.testing.assert_array_equal(depth < ground, on_ball)
    assert (depth[on_ball] >= 20.0 - 2 * r - 1e-3).all()


def test_scene_is_deterministic_per_seed_and_moves_with_the_world():
    xyz = (12.0, -3.0, 30.0)
    balls = one_ball(12.0, -3.0, 0.4)
    scene = RENDERER.scene(xyz, balls)
    assert scene.shape == (144, 256, 3) and scene.dtype == np.uint8
    np.testing.assert_array_equal(scene, NumpyRenderer(CAMERA).scene(xyz, balls))
    assert (scene != NumpyRenderer(CAMERA, texture_seed=1).scene(xyz, balls)).any()
    # Moving the camera 3 px east shifts the ground texture 3 columns west.
    shifted = (12.0 + 3 * 30.0 / CAMERA.fx, -3.0, 30.0)
    a = RENDERER.scene(xyz, Balls.empty()).astype(int)
    b = RENDERER.scene(shifted, Balls.empty()).astype(int)
    assert np.abs(a[:, 3:] - b[:, :-3]).max() <= 1
    assert ball_pixels(RENDERER.segmentation(xyz, balls)).any()
    assert (scene[71, 127] != a[71, 127]).any()  # the ball is drawn over the ground


@settings(deadline=None, max_examples=40)
@given(cx=coords, cy=coords, z=heights, seed=st.integers(0, 10_000))
def test_detector_finds_nothing_on_an_empty_field_scene(cx, cy, z, seed):
    scene = NumpyRenderer(CAMERA, texture_seed=seed).scene((cx, cy, z), Balls.empty())
    assert not DETECTOR.mask(scene).any()
    assert len(DETECTOR.detect(scene, (cx, cy, z))) == 0


def test_render_returns_all_three_streams():
    xyz = (0.0, 0.0, 30.0)
    balls = one_ball(1.0, 1.0, 0.4)
    frame = RENDERER.render(xyz, balls)
    np.testing.assert_array_equal(frame.segmentation, RENDERER.segmentation(xyz, balls))
    np.testing.assert_array_equal(frame.depth, RENDERER.depth(xyz, balls))
    np.testing.assert_array_equal(frame.scene, RENDERER.scene(xyz, balls))


# ----- drawing ------------------------------------------------------------------------------


def test_draw_detections_draws_box_outlines_on_a_copy():
    xyz = (0.0, 0.0, 30.0)
    balls = Balls(np.array([[-10.0, 5.0], [12.0, -6.0]]), np.array([0.5, 0.4]))
    frame = RENDERER.render(xyz, balls)
    detections = DETECTOR.detect(frame.segmentation, xyz)
    scene = frame.scene
    before = scene.copy()
    out = draw_detections(scene, detections, label=False)
    np.testing.assert_array_equal(scene, before)
    assert out is not scene and out.shape == scene.shape and out.dtype == np.uint8
    outline = np.zeros(scene.shape[:2], dtype=bool)
    for x, y, w, h in detections.boxes_px:
        outline[y - 1 : y + h + 1, x - 1 : x + w + 1] = True
        outline[y : y + h, x : x + w] = False
    changed = (out != scene).any(axis=-1)
    red = (scene == (255, 0, 0)).all(axis=-1)
    np.testing.assert_array_equal(changed, outline & ~red)
    labelled = draw_detections(scene, detections, label=True)
    assert ((labelled != scene).any(axis=-1) & ~outline).any()
    np.testing.assert_array_equal(draw_detections(scene, Detections.empty()), scene)


# ----- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize("z", [0.0, -5.0])
def test_camera_on_or_under_the_ground_is_rejected(z):
    with pytest.raises(ValueError, match="Z must be > 0"):
        RENDERER.segmentation((0.0, 0.0, z), Balls.empty())
    with pytest.raises(ValueError, match="Z must be > 0"):
        DETECTOR.detect(np.zeros((144, 256, 3), dtype=np.uint8), (0.0, 0.0, z))


def test_camera_below_a_ball_top_is_rejected():
    with pytest.raises(ValueError, match="above the top of every ball"):
        RENDERER.render((0.0, 0.0, 0.9), one_ball(0.0, 0.0, 0.5))


@pytest.mark.parametrize(
    "image",
    [np.zeros((144, 256), np.uint8), np.zeros((256, 144, 3), np.uint8),
     np.zeros((144, 256, 3), np.float32)],
)
def test_wrong_image_is_rejected(image):
    with pytest.raises(ValueError, match=r"\(144, 256, 3\) uint8"):
        DETECTOR.detect(image, (0.0, 0.0, 30.0))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"min_area_px": 0}, "min_area_px must be an integer >= 1"),
     ({"connectivity": 6}, "connectivity must be 4 or 8"),
     ({"lower_rgb": (255, 0, 0), "upper_rgb": (200, 255, 255)}, "must be <= upper_rgb"),
     ({"lower_rgb": (0, 0)}, "three integers in 0..255")],
)
def test_bad_detector_arguments_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ColourDetector(CAMERA, **kwargs)


def test_bad_balls_and_camera_are_rejected():
    with pytest.raises(ValueError, match=r"radii_m must have shape"):
        Balls(np.zeros((2, 2)), np.ones(3))
    with pytest.raises(ValueError, match="radii_m must be > 0"):
        Balls(np.zeros((1, 2)), np.zeros(1))
    with pytest.raises(ValueError, match="three numbers"):
        RENDERER.segmentation((0.0, 30.0), Balls.empty())
    with pytest.raises(ValueError, match="hfov_deg"):
        PinholeCamera(hfov_deg=180.0)
    with pytest.raises(ValueError, match="scene must be an"):
        draw_detections(np.zeros((4, 4)), Detections.empty())
