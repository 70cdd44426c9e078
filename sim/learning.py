"""Learning instances of the catalogue objects: rendered views with their masks.

The paper's object library was learnt from 794 learning instances of 25 objects (images of
each object with its region). :func:`learning_instances` renders such a set from the
simulator: each catalogue object alone on a patch of the table, seen by a pinhole camera
from many directions (all around the object), elevations, distances and focal lengths (the
1394 camera's and the Kinect's), under varied ambient and directional light, with the
colour camera's optical blur and noise. Each :class:`LearningInstance` holds the image, the
object's pixel mask (from the renderer's instance mask), the surface point each pixel sees
in the object's own frame (``object_points``, metres: what lets recognition verify a match
by the object's 3D pose, on curved labels too), the object's name, categories, shape and
size, and the view's parameters (with the camera's intrinsics).

Every draw comes from ``numpy.random.default_rng([seed, object_index, instance])``: the same
parameters give the same pixels, and an instance does not depend on the others (a subset
of objects or fewer instances per object gives a subset of the same images). The image is
only as large as the object's projection plus a margin (the principal point is placed so
that the object fills it), which keeps rendering cheap.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from sim import noise as nz
from sim.errors import SceneError
from sim.objects import CATALOGUE, ObjectModel, find_model
from sim.render import Light, Lighting, Renderer, object_primitives, room_primitives
from sim.scene import ObjectSpec, Pose, SceneSpec
from sim.sensors import PinholeCamera

__all__ = ["LearningInstance", "LearningParams", "learning_instances", "render_view",
           "render_view_points"]


@dataclass(frozen=True, slots=True)
class LearningParams:
    """How learning instances are drawn (angles in degrees, lengths in metres).

    - ``instances_per_object``: views per object (32 x 25 objects = 800, about the
      paper's 794); the views' azimuths are stratified all around the object (view ``k``
      of ``n`` within ``360 / n`` degrees of ``360 k / n``);
    - ``elevation_deg``: the camera's elevation above the table plane, seen from the object;
    - ``distance_m``: camera to object centre (KeJia's cameras see the table top from
      0.6 to 1.4 m); ``focal_px``: the focal length range (around the 1394 camera's
      1100 px, whose view recognition uses); ``roll_deg``: camera roll (+-);
    - ``ambient`` / ``intensity``: ranges of the ambient term and of the directional light
      (linear, relative to white); the light comes from ``light_elevation_deg`` above the
      horizon, from any azimuth;
    - ``camera_sigma``: the colour noise at mid-grey (8-bit levels, as ``camera_1394_sigma``);
    - ``margin_px``: background pixels around the object's projection.
    """

    instances_per_object: int = 32
    seed: int = 0
    elevation_deg: tuple[float, float] = (10.0, 60.0)
    distance_m: tuple[float, float] = (0.6, 1.4)
    focal_px: tuple[float, float] = (800.0, 1200.0)
    roll_deg: float = 10.0
    ambient: tuple[float, float] = (0.2, 0.55)
    intensity: tuple[float, float] = (0.35, 0.9)
    light_elevation_deg: tuple[float, float] = (30.0, 90.0)
    camera_sigma: float = 1.0
    margin_px: int = 12

    def __post_init__(self) -> None:
        n = self.instances_per_object
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SceneError(f"instances_per_object must be an integer >= 1, got {n!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SceneError(f"seed must be an integer >= 0, got {self.seed!r}")
        for name in ("elevation_deg", "distance_m", "focal_px", "ambient", "intensity",
                     "light_elevation_deg"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise SceneError(f"learning {name} must be a range (low <= high), got "
                                 f"{(lo, hi)}")
        lo, hi = self.elevation_deg
        if lo < 0.0 or hi >= 90.0:
            raise SceneError(f"learning elevation_deg must lie in [0, 90), got "
                             f"{self.elevation_deg}")
        if self.distance_m[0] <= 0 or self.focal_px[0] <= 0:
            raise SceneError("learning distance_m and focal_px must be positive")


@dataclass(frozen=True, slots=True, eq=False)
class LearningInstance:
    """One rendered view: ``image`` ``(H, W, 3)`` uint8 RGB, ``mask`` ``(H, W)`` bool (the
    object's pixels), ``object_points`` ``(H, W, 3)`` float32 (the surface point seen at
    each pixel in the object's frame: origin at the centre of its box, axes its own x, y, z;
    metres, NaN off the object), the object's catalogue entry fields and the view's
    parameters; ``camera`` is ``(fx, fy, cx, cy)`` of the image in pixels."""

    name: str
    categories: tuple[str, ...]
    shape: str
    size_m: tuple[float, float, float]
    index: int
    image: np.ndarray
    mask: np.ndarray
    azimuth_deg: float
    elevation_deg: float
    distance_m: float
    focal_px: float
    object_points: np.ndarray | None = None
    camera: tuple[float, float, float, float] | None = None


def _scene_of(model: ObjectModel) -> SceneSpec:
    obj = ObjectSpec.from_model(model, 1, (0.8, 0.0))
    return SceneSpec(name=f"learning-{model.name}", objects=(obj,))


def render_view(model: ObjectModel, azimuth_deg: float, elevation_deg: float,
                distance_m: float, focal_px: float, lighting: Lighting, *,
                roll_deg: float = 0.0, margin_px: int = 12,
                renderer: Renderer | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Noise-free render of ``model`` on the table: ``(colour float32 [0, 255], mask)``
    (:func:`render_view_points` adds the object-frame points and the intrinsics).

    The camera looks at the object's centre from ``azimuth_deg`` (0: from the robot's side,
    -x; counter-clockwise seen from above), ``elevation_deg`` above the horizon and
    ``distance_m`` away. ``renderer`` (one built by :func:`_renderer`) saves rebuilding the
    world; its lighting is replaced by ``lighting``.
    """
    color, mask, _, _ = _render(model, azimuth_deg, elevation_deg, distance_m, focal_px,
                                lighting, roll_deg, margin_px, renderer, with_points=False)
    return color, mask


def render_view_points(model: ObjectModel, azimuth_deg: float, elevation_deg: float,
                       distance_m: float, focal_px: float, lighting: Lighting, *,
                       roll_deg: float = 0.0, margin_px: int = 12,
                       renderer: Renderer | None = None,
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                  tuple[float, float, float, float]]:
    """:func:`render_view` plus the object-frame point of every pixel (``(H, W, 3)``
    float32 metres, NaN off the object) and the image's ``(fx, fy, cx, cy)``."""
    color, mask, pts, cam = _render(model, azimuth_deg, elevation_deg, distance_m, focal_px,
                                    lighting, roll_deg, margin_px, renderer, with_points=True)
    assert pts is not None and cam is not None
    return color, mask, pts, cam


def _render(model: ObjectModel, azimuth_deg: float, elevation_deg: float, distance_m: float,
            focal_px: float, lighting: Lighting, roll_deg: float, margin_px: int,
            renderer: Renderer | None, *, with_points: bool,
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None,
                       tuple[float, float, float, float] | None]:
    scene = _scene_of(model)
    r = renderer if renderer is not None else _renderer(scene, lighting)
    if renderer is not None:
        r = Renderer(r.primitives, lighting)
    ((centre, rotation),) = ((ro.position, ro.rotation) for ro in scene.resolved_objects())
    c = np.asarray(centre, dtype=float)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    eye = c + distance_m * np.array([-math.cos(el) * math.cos(az),
                                     -math.cos(el) * math.sin(az), math.sin(el)])
    look = Pose.look_at(eye, c).matrix()
    if roll_deg:
        cr, sr = math.cos(math.radians(roll_deg)), math.sin(math.radians(roll_deg))
        look[:3, :3] = look[:3, :3] @ np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0, 0, 1.0]])
    pose = Pose.from_matrix(look)
    # Project the object's box corners to size the image around it.
    sx, sy, sz = model.size
    corners = np.array([[x, y, z] for x in (-sx / 2, sx / 2) for y in (-sy / 2, sy / 2)
                        for z in (-sz / 2, sz / 2)]) + c
    cam = np.linalg.inv(look)
    pc = corners @ cam[:3, :3].T + cam[:3, 3]
    u = focal_px * pc[:, 0] / pc[:, 2]
    v = focal_px * pc[:, 1] / pc[:, 2]
    u0, u1 = math.floor(u.min()) - margin_px, math.ceil(u.max()) + margin_px
    v0, v1 = math.floor(v.min()) - margin_px, math.ceil(v.max()) + margin_px
    camera = PinholeCamera(u1 - u0, v1 - v0, focal_px, focal_px, float(-u0), float(-v0))
    out = r.render_camera(camera, pose, supersample=1)
    mask = (out.instance == 1) & np.isfinite(out.depth)
    if not with_points:
        return out.color, mask, None, None
    # hit points (base_link) into the object's frame: its box centre, its yaw about z
    rot = np.asarray(Pose(centre, rotation).matrix())[:3, :3] if rotation is not None \
        else np.eye(3)
    pts = ((np.asarray(out.points, np.float64) - c) @ rot).astype(np.float32)
    pts[~mask] = np.nan
    return out.color, mask, pts, (focal_px, focal_px, float(-u0), float(-v0))


def _renderer(scene: SceneSpec, lighting: Lighting) -> Renderer:
    table_top = room_primitives(scene)[0]
    return Renderer([table_top, *object_primitives(scene)], lighting)


def _draw_lighting(p: LearningParams, rng: np.random.Generator) -> Lighting:
    light_az = rng.uniform(0.0, 2 * math.pi)
    light_el = math.radians(rng.uniform(*p.light_elevation_deg))
    direction = (-math.cos(light_el) * math.cos(light_az),
                 -math.cos(light_el) * math.sin(light_az), -math.sin(light_el))
    grey = int(rng.integers(20, 200))
    return Lighting(ambient=float(rng.uniform(*p.ambient)),
                    lights=(Light(intensity=float(rng.uniform(*p.intensity)),
                                  direction=direction),),
                    background=(grey, grey, grey))


def learning_instances(names: Sequence[str] | None = None,
                       params: LearningParams | None = None) -> Iterator[LearningInstance]:
    """The learning instances of ``names`` (default: the whole catalogue, in catalogue
    order), ``params.instances_per_object`` per object, object by object."""
    p = params or LearningParams()
    chosen = [find_model(n) for n in (names if names is not None else list(CATALOGUE))]
    index = {name: i for i, name in enumerate(CATALOGUE)}
    n = p.instances_per_object
    for model in chosen:
        scene = _scene_of(model)
        base = _renderer(scene, Lighting())
        for k in range(n):
            rng = np.random.default_rng([p.seed, index[model.name], k])
            azimuth = (360.0 * (k + rng.uniform(0.0, 1.0)) / n) % 360.0
            elevation = float(rng.uniform(*p.elevation_deg))
            distance = float(rng.uniform(*p.distance_m))
            focal = float(rng.uniform(*p.focal_px))
            roll = float(rng.uniform(-p.roll_deg, p.roll_deg))
            lighting = _draw_lighting(p, rng)
            color, mask, pts, cam = render_view_points(
                model, azimuth, elevation, distance, focal, lighting, roll_deg=roll,
                margin_px=p.margin_px, renderer=base)
            noisy = nz.color_noise(nz.prepare_color(color, p.camera_sigma,
                                                    nz.CAMERA1394_BLUR_PX), rng)
            yield LearningInstance(model.name, model.categories, model.shape.value,
                                   model.size, k, noisy, mask, azimuth, elevation, distance,
                                   focal, pts, cam)
