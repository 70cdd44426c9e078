"""The ray-casting renderer on small hand-made worlds: geometry, textures, shading, laser."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import Pose
from sim.primitives import Light, Lighting, Material, Primitive, linear_to_srgb, srgb_to_linear
from sim.render import Renderer
from sim.sensors import LaserModel, PinholeCamera, transform_points

CAM = PinholeCamera(160, 120, 130.0, 130.0, 79.5, 59.5)
GREY = Material.uniform((128, 128, 128))
# the robot's camera at the origin, looking along base_link +x (optical z)
FORWARD = Pose.look_at((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
FLAT = Lighting(ambient=1.0, lights=())


def _wall(x: float, material: Material = GREY) -> Primitive:
    """A large plane at base_link x = ``x`` facing the robot."""
    facing = Pose.look_at((x, 0.0, 0.0), (0.0, 0.0, 0.0))  # plane normal (z) to the robot
    return Primitive("plane", (10.0, 10.0, 0.0), facing, (material,), 0, "wall")


def test_depth_is_z_along_the_optical_axis() -> None:
    r = Renderer([_wall(2.0)], FLAT).render_camera(CAM, FORWARD, supersample=1)
    # a fronto-parallel plane has the same z-depth at every pixel (not the ray length)
    np.testing.assert_allclose(r.depth, 2.0, atol=1e-5)
    assert r.depth.shape == (120, 160) and r.instance.shape == (120, 160)
    corner_ray = math.hypot(79.5 / 130, 59.5 / 130, 1.0) * 2.0
    assert float(np.linalg.norm(r.points[0, 0])) == pytest.approx(corner_ray, rel=1e-4)
    np.testing.assert_allclose(r.cos_incidence[60, 80], 1.0, atol=1e-4)


def test_instance_mask_matches_the_projection_of_a_box() -> None:
    box = Primitive("box", (0.2, 0.3, 0.2), Pose((1.5, 0.1, -0.05)), (GREY,), 7, "box")
    r = Renderer([_wall(3.0), box], FLAT).render_camera(CAM, FORWARD, supersample=1)
    assert set(np.unique(r.instance).tolist()) == {0, 7}
    # the front face (x = 1.4) projects to an axis-aligned rectangle
    corners = np.array([[1.4, 0.1 + sy, -0.05 + sz] for sy in (-0.15, 0.15) for sz in (-0.1, 0.1)])
    cam_pts = transform_points(_inverse(FORWARD), corners)
    uv = CAM.project(cam_pts)
    u0, v0 = np.ceil(uv.min(axis=0)).astype(int)  # pixel centres inside the face
    u1, v1 = np.floor(uv.max(axis=0)).astype(int)
    ys, xs = np.nonzero(r.instance == 7)
    assert xs.min() == u0 and xs.max() == u1 and ys.min() == v0 and ys.max() == v1
    assert len(xs) == (u1 - u0 + 1) * (v1 - v0 + 1)
    np.testing.assert_allclose(r.depth[r.instance == 7], 1.4, atol=1e-5)
    assert u0 < 80  # larger y (left) is on the left of the image


def _inverse(p: Pose) -> Pose:
    return Pose.from_matrix(np.linalg.inv(p.matrix()))


def _halves(left: tuple[int, int, int], right: tuple[int, int, int], w: int = 64) -> np.ndarray:
    t = np.zeros((32, w, 3), np.uint8)
    t[:, : w // 2] = left
    t[:, w // 2:] = right
    return t


RED, BLUE, GREEN = (220, 30, 30), (30, 30, 220), (30, 200, 30)


def test_box_faces_show_their_texture_unmirrored() -> None:
    label = Material(_halves(RED, BLUE))
    box = Primitive("box", (0.2, 0.4, 0.3), Pose((1.0, 0.0, 0.0)), (label,), 1, "box")
    r = Renderer([box, _wall(3.0)], FLAT).render_camera(CAM, FORWARD, supersample=1)
    ys, xs = np.nonzero(r.instance == 1)
    row = int(np.median(ys))
    left = r.color[row, xs.min() + 3]
    right = r.color[row, xs.max() - 3]
    assert left[0] > 150 and left[2] < 80  # the texture's left half (red) on the image's left
    assert right[2] > 150 and right[0] < 80


def test_can_label_centre_faces_the_robot() -> None:
    tex = np.zeros((32, 96, 3), np.uint8)
    tex[:] = RED
    tex[:, 40:56] = GREEN  # a stripe at u = 0.5
    can = Primitive("cylinder", (0.2, 0.2, 0.3), Pose((1.0, 0.0, 0.0)), (Material(tex), GREY),
                    2, "can")
    r = Renderer([can, _wall(3.0)], FLAT).render_camera(CAM, FORWARD, supersample=1)
    ys, xs = np.nonzero(r.instance == 2)
    centre = r.color[int(np.median(ys)), int(np.median(xs))]
    side = r.color[int(np.median(ys)), xs.min() + 2]
    assert centre[1] > 150 and centre[0] < 80
    assert side[0] > 150 and side[1] < 80
    # smooth normals: the incidence falls off towards the silhouette
    assert r.cos_incidence[int(np.median(ys)), xs.min()] < 0.5 < r.cos_incidence[
        int(np.median(ys)), int(np.median(xs))]


def test_bottle_is_narrower_at_the_neck() -> None:
    bottle = Primitive("bottle", (0.08, 0.08, 0.24), Pose((0.8, 0.0, 0.0)), (GREY,), 3, "b")
    r = Renderer([bottle, _wall(3.0)], FLAT).render_camera(CAM, FORWARD, supersample=1)
    ys, _ = np.nonzero(r.instance == 3)
    widths = {y: int((ys == y).sum()) for y in np.unique(ys)}
    top, bottom = min(widths), max(widths)
    assert widths[top + 2] < 0.6 * widths[bottom - 2]


@pytest.mark.parametrize("tilt_deg", [0.0, 60.0])
def test_lambert_shading(tilt_deg: float) -> None:
    t = math.radians(tilt_deg)
    sun = Lighting(ambient=0.2, lights=(Light(intensity=0.8,
                                              direction=(math.sin(t), 0.0, -math.cos(t))),))
    floor = Primitive("plane", (10.0, 10.0, 0.0), Pose((0.0, 0.0, -0.5)), (GREY,), 0, "floor")
    post = Primitive("box", (0.2, 0.2, 0.2), Pose((1.2, 0.3, -0.4)), (GREY,), 4, "post")
    down = Pose.look_at((0.0, 0.0, 0.5), (1.2, 0.0, -0.5))
    r = Renderer([floor, post], sun).render_camera(CAM, down, supersample=1)
    albedo = float(srgb_to_linear(np.array(128 / 255)))

    def srgb(lin: float) -> float:
        return float(linear_to_srgb(np.array(lin))) * 255

    on_floor = (np.abs(r.points[..., 2] + 0.5) < 1e-3) & (np.abs(r.points[..., 1] + 0.3) < 0.1)
    top = (r.instance == 4) & (np.abs(r.points[..., 2] + 0.3) < 1e-3)
    front = (r.instance == 4) & (np.abs(r.points[..., 0] - 1.1) < 1e-3)
    lit = srgb(albedo * (0.2 + 0.8 * math.cos(t)))
    assert on_floor.sum() > 20 and top.sum() > 20 and front.sum() > 20
    np.testing.assert_allclose(r.color[on_floor], lit, atol=0.05)
    np.testing.assert_allclose(r.color[top], lit, atol=0.05)
    # the face towards the robot (normal -x): cos = sin(tilt) for light from behind the robot
    np.testing.assert_allclose(r.color[front], srgb(albedo * (0.2 + 0.8 * math.sin(t))),
                               atol=0.05)


def test_shadow_behind_an_occluder_seen_at_an_angle() -> None:
    sun = Lighting(ambient=0.2, lights=(Light(intensity=0.8, direction=(0.0, -1.0, -1.0)),))
    floor = Primitive("plane", (10.0, 10.0, 0.0), Pose((0.0, 0.0, -0.5)), (GREY,), 0, "floor")
    blocker = Primitive("box", (0.1, 0.1, 0.4), Pose((1.2, 0.3, -0.3)), (GREY,), 4, "blocker")
    down = Pose.look_at((0.0, 0.0, 0.6), (1.2, 0.0, -0.5))
    r = Renderer([floor, blocker], sun).render_camera(CAM, down, supersample=1)
    pts = r.points
    on_floor = np.abs(pts[..., 2] + 0.5) < 1e-3
    # light travels towards -y and down: the shadow falls on the -y side of the blocker
    shadow = on_floor & (np.abs(pts[..., 0] - 1.2) < 0.04) & (np.abs(pts[..., 1] - 0.05) < 0.1)
    open_floor = on_floor & (np.abs(pts[..., 0] - 1.2) < 0.04) & (np.abs(pts[..., 1] + 0.4) < 0.1)
    assert shadow.sum() > 5 and open_floor.sum() > 5
    assert r.color[shadow].mean() < 0.75 * r.color[open_floor].mean()


def test_specular_highlight_brightens_a_shiny_surface() -> None:
    light = Lighting(ambient=0.1, lights=(Light(intensity=0.6, position=(0.0, 0.0, 0.0),
                                                reference_distance=2.0, shadows=False),))
    matte = Renderer([_wall(2.0, GREY)], light).render_camera(CAM, FORWARD, supersample=1)
    shiny = Renderer([_wall(2.0, Material.uniform((128, 128, 128), specular=0.6,
                                                  shininess=30.0))],
                     light).render_camera(CAM, FORWARD, supersample=1)
    assert shiny.color[60, 80].mean() > matte.color[60, 80].mean() + 30
    assert shiny.specular[60, 80] == pytest.approx(0.6)
    # the highlight is at the mirror direction (the image centre), not at the border
    assert shiny.color[60, 80].mean() - matte.color[60, 80].mean() > 3 * (
        shiny.color[5, 5].mean() - matte.color[5, 5].mean())


def test_tiled_texture_repeats_and_mipmaps_average_it() -> None:
    checker = np.zeros((8, 8, 3), np.uint8)
    checker[::2, ::2] = 255
    checker[1::2, 1::2] = 255
    fine = Material(checker, tile=0.004)  # 2 mm per 4 squares: far below a pixel at 2 m
    r = Renderer([_wall(2.0, fine)], FLAT).render_camera(CAM, FORWARD, supersample=1)
    # a distant fine checkerboard renders as its average (no aliasing moire)
    expected = 255 * (0.5 ** (1 / 2.4) * 1.055 - 0.055)
    assert float(r.color.std()) < 4
    assert float(r.color.mean()) == pytest.approx(expected, abs=6)


def test_supersampling_keeps_the_mean_and_softens_edges() -> None:
    box = Primitive("box", (0.2, 0.3, 0.2), Pose((1.5, 0.1, -0.05)),
                    (Material.uniform((250, 250, 250)),), 7, "box")
    world = Renderer([_wall(3.0, Material.uniform((10, 10, 10))), box], FLAT)
    one = world.render_camera(CAM, FORWARD, supersample=1)
    two = world.render_camera(CAM, FORWARD, supersample=2)
    np.testing.assert_array_equal(one.instance, two.instance)
    np.testing.assert_array_equal(one.depth, two.depth)
    levels_one = np.unique(np.rint(one.color[..., 0]))
    levels_two = np.unique(np.rint(two.color[..., 0]))
    assert len(levels_two) > len(levels_one)  # partial-coverage pixels at the border


def test_renders_are_bit_identical() -> None:
    box = Primitive("box", (0.2, 0.3, 0.2), Pose((1.5, 0.1, -0.05)), (GREY,), 7, "box")
    a = Renderer([_wall(3.0), box]).render_camera(CAM, FORWARD, supersample=2)
    b = Renderer([_wall(3.0), box]).render_camera(CAM, FORWARD, supersample=2)
    for name in ("color", "depth", "instance", "cos_incidence", "ir_reflectance"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_visible_from_detects_occlusion() -> None:
    box = Primitive("box", (0.1, 0.1, 0.1), Pose((1.0, 0.0, 0.0)), (GREY,), 1, "box")
    world = Renderer([_wall(2.0), box], FLAT)
    behind = np.array([[1.999, 0.0, 0.0], [1.999, 0.5, 0.0], [np.nan, np.nan, np.nan]])
    vis = world.visible_from(behind, (0.0, 0.0, 0.0))
    assert vis.tolist() == [False, True, False]


def test_laser_ranges_to_a_wall_and_a_post() -> None:
    ring = [
        Primitive("box", (0.1, 8.0, 1.0), Pose((2.05, 0.0, 0.0)), (GREY,), 0, "front"),
        Primitive("box", (0.1, 8.0, 1.0), Pose((-2.05, 0.0, 0.0)), (GREY,), 0, "back"),
        Primitive("box", (8.0, 0.1, 1.0), Pose((0.0, 2.05, 0.0)), (GREY,), 0, "left"),
        Primitive("box", (8.0, 0.1, 1.0), Pose((0.0, -2.05, 0.0)), (GREY,), 0, "right"),
        Primitive("box", (0.1, 0.1, 1.0), Pose((1.0, 1.0, 0.0)), (GREY,), 9, "post"),
    ]
    model = LaserModel(beams=1081, fov_deg=270.0, range_min=0.05, range_max=30.0)
    scan = Renderer(ring, FLAT).render_laser(model, Pose((0.0, 0.0, 0.0)))
    a = model.angles()
    assert scan.ranges[np.argmin(np.abs(a))] == pytest.approx(2.0, abs=1e-4)
    assert scan.ranges[np.argmin(np.abs(a - math.pi / 2))] == pytest.approx(2.0, abs=1e-4)
    at_post = np.argmin(np.abs(a - math.pi / 4))
    assert scan.instance[at_post] == 9
    assert scan.ranges[at_post] == pytest.approx(math.sqrt(2) - 0.05 * math.sqrt(2), abs=2e-3)
    assert np.all(np.isfinite(scan.ranges))
    short = LaserModel(beams=1081, fov_deg=270.0, range_min=0.05, range_max=1.5)
    assert np.isinf(Renderer(ring, FLAT).render_laser(short, Pose()).ranges[540])


def test_distorted_camera_rays_round_trip() -> None:
    cam = PinholeCamera(160, 120, 130.0, 130.0, 79.5, 59.5, (0.1, -0.05, 0.001, -0.002, 0.01))
    rays = cam.ray_directions()
    uv = cam.project(rays.reshape(-1, 3).astype(float)).reshape(120, 160, 2)
    u, v = np.meshgrid(np.arange(160), np.arange(120))
    np.testing.assert_allclose(uv[..., 0], u, atol=1e-3)
    np.testing.assert_allclose(uv[..., 1], v, atol=1e-3)
    assert cam.camera_info(5, "cam").d == cam.distortion


def test_bad_inputs_are_rejected() -> None:
    with pytest.raises(ValueError, match="shape"):
        Primitive("sphere", (1.0, 1.0, 1.0), Pose(), (GREY,))
    with pytest.raises(ValueError, match="texture"):
        Material(np.zeros((4, 4), np.uint8))
    with pytest.raises(ValueError, match="primitive"):
        Renderer([])
    with pytest.raises(ValueError, match="supersample"):
        Renderer([_wall(2.0)]).render_camera(CAM, FORWARD, supersample=0)


def test_banding_does_not_change_the_image(monkeypatch: pytest.MonkeyPatch) -> None:
    import sim.render as render

    box = Primitive("box", (0.2, 0.3, 0.2), Pose((1.5, 0.1, -0.05)), (GREY,), 7, "box")
    world = Renderer([_wall(3.0), box])
    whole = world.render_camera(CAM, FORWARD, supersample=2)
    monkeypatch.setattr(render, "_BAND_RAYS", 1000)  # bands of a few rows
    banded = world.render_camera(CAM, FORWARD, supersample=2)
    for name in ("color", "depth", "instance", "points"):
        np.testing.assert_array_equal(getattr(whole, name), getattr(banded, name))
