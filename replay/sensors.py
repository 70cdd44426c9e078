"""From recorded sensor samples to perception's input, and perception of a recording.

The replay is the only place that turns log samples into pipeline records:

- :func:`bundle_from_samples` builds a :class:`~pipeline.perception.frame.SensorBundle`
  from a Kinect colour + depth pair, the Kinect calibration, the transforms and
  optionally the 1394 image with its calibration (depth millimetres -> metres, ``K`` ->
  :class:`~pipeline.perception.frame.PinholeCamera`, the TF chain ``base_link -> frame``
  -> a 4x4 pose);
- :class:`TfBuffer` holds the latest transform of every (parent, child) edge and looks
  up chains of them in either direction (``base_link -> head -> kinect_rgb``);
- :func:`perceive_recording` runs perception (with tracking) over a recording's Kinect
  frames up to a time and returns the :class:`~pipeline.perception.frame.PerceptionFrame`
  of the frame at that time. It never reads ``/sim/ground_truth``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pipeline.errors import PipelineError
from pipeline.perception.frame import PerceptionConfig, PinholeCamera, SensorBundle
from recorder.samples import CameraInfo, ColorImage, DepthImage, Transform, Transforms
from recorder.topics import (
    BASE_LINK,
    CAMERA1394_CALIBRATION,
    CAMERA1394_IMAGE,
    KINECT_CALIBRATION,
    KINECT_DEPTH,
    KINECT_RGB,
    TF,
)
from replay.errors import ReplayError

if TYPE_CHECKING:
    from pipeline.perception.frame import PerceptionFrame
    from replay.reader import Recording

__all__ = [
    "CloudFile",
    "SensorError",
    "TfBuffer",
    "bundle_from_cloud",
    "bundle_from_files",
    "bundle_from_samples",
    "camera_from_info",
    "perceive_recording",
    "read_cloud",
    "read_intrinsics",
    "read_pcd",
    "recording_bundles",
    "transform_matrix",
]

DEPTH_SCALE_M = 1e-3
"""Metres per unit of a recorded depth image (``/kinect/depth`` is in millimetres)."""


class SensorError(ReplayError):
    """Recorded sensor data cannot be turned into perception input (missing calibration or
    transform, sizes that do not match)."""


def transform_matrix(t: Transform) -> np.ndarray:
    """The 4x4 pose of ``t.child_frame_id`` in ``t.parent_frame_id``."""
    x, y, z, w = (float(v) for v in t.rotation)
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    if not np.isfinite(norm) or norm < 1e-9:
        raise SensorError(f"transform {t.parent_frame_id} -> {t.child_frame_id}: rotation "
                          f"{t.rotation} is not a unit quaternion")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = [float(v) for v in t.translation]
    if not np.all(np.isfinite(m)):
        raise SensorError(f"transform {t.parent_frame_id} -> {t.child_frame_id} is not finite")
    return m


@dataclass(slots=True)
class TfBuffer:
    """The latest transform of every (parent, child) edge; :meth:`lookup` walks chains.

    Static rigs (the KeJia's sensors) need nothing more; a moving head would need the
    transforms interpolated at the capture time, which the recordings do not have yet.
    """

    _edges: dict[tuple[str, str], np.ndarray] = field(default_factory=dict)

    def add(self, transforms: Transforms | Iterable[Transform]) -> None:
        items = transforms.transforms if isinstance(transforms, Transforms) else transforms
        for t in items:
            self._edges[(t.parent_frame_id, t.child_frame_id)] = transform_matrix(t)

    @property
    def frames(self) -> frozenset[str]:
        return frozenset(f for edge in self._edges for f in edge)

    def lookup(self, parent: str, child: str) -> np.ndarray:
        """The 4x4 pose of ``child`` in ``parent`` through any chain of edges (an edge may
        be walked backwards, inverted). :class:`SensorError` names the known frames."""
        if parent == child:
            return np.eye(4)
        neighbours: dict[str, list[tuple[str, np.ndarray]]] = {}
        for (p, c), m in self._edges.items():
            neighbours.setdefault(p, []).append((c, m))
            neighbours.setdefault(c, []).append((p, _inverse(m)))
        # breadth-first from parent; pose[f] = pose of f in parent
        pose = {parent: np.eye(4)}
        queue = deque([parent])
        while queue:
            f = queue.popleft()
            for g, m in sorted(neighbours.get(f, ()), key=lambda e: e[0]):
                if g not in pose:
                    pose[g] = pose[f] @ m
                    if g == child:
                        return pose[g]
                    queue.append(g)
        known = ", ".join(sorted(self.frames)) or "none"
        raise SensorError(f"no transform chain from {parent} to {child} (frames with "
                          f"transforms: {known})")


def _inverse(m: np.ndarray) -> np.ndarray:
    inv = np.eye(4)
    inv[:3, :3] = m[:3, :3].T
    inv[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return inv


def camera_from_info(info: CameraInfo) -> PinholeCamera:
    """The intrinsics of a recorded calibration."""
    try:
        return PinholeCamera.from_k(info.k, info.width, info.height, tuple(info.d[:5]))
    except PipelineError as err:
        raise SensorError(f"calibration of {info.frame_id}: {err}") from err


def _pose(transforms: Transforms | TfBuffer | None, frame_id: str) -> np.ndarray | None:
    if transforms is None:
        return None
    if isinstance(transforms, Transforms):
        buf = TfBuffer()
        buf.add(transforms)
        transforms = buf
    return transforms.lookup(BASE_LINK, frame_id)


def bundle_from_samples(rgb: ColorImage, depth: DepthImage, kinect_info: CameraInfo,
                        transforms: Transforms | TfBuffer | None,
                        hires: ColorImage | None = None, hires_info: CameraInfo | None = None,
                        *, depth_scale_m: float = DEPTH_SCALE_M) -> SensorBundle:
    """The perception input of one Kinect frame (see the module docstring).

    ``transforms`` ``None`` leaves the camera pose unknown (perception then derives the
    frame from the table plane); a 1394 image without its calibration or transform is
    left out (recognition then uses the Kinect colour image).
    """
    camera = camera_from_info(kinect_info)
    if rgb.data.ndim != 3 or rgb.data.shape[2] != 3:
        raise SensorError(f"Kinect colour image must be (H, W, 3), got {rgb.data.shape}")
    if depth.data.ndim != 2:
        raise SensorError(f"Kinect depth image must be (H, W), got {depth.data.shape}")
    if rgb.data.shape[:2] != depth.data.shape or depth.data.shape != camera.shape:
        raise SensorError(
            f"Kinect image sizes do not match: colour {rgb.data.shape[1]}x{rgb.data.shape[0]}, "
            f"depth {depth.data.shape[1]}x{depth.data.shape[0]}, calibration "
            f"{camera.width}x{camera.height}")
    depth_m = (depth.data.astype(np.float64) * depth_scale_m).astype(np.float32)
    pose = _pose(transforms, depth.frame_id or kinect_info.frame_id)
    hi_img = hi_cam = hi_pose = None
    if hires is not None and hires_info is not None:
        cam2 = camera_from_info(hires_info)
        if hires.data.shape[:2] != cam2.shape:
            raise SensorError(
                f"1394 image is {hires.data.shape[1]}x{hires.data.shape[0]} but its "
                f"calibration says {cam2.width}x{cam2.height}")
        try:
            p2 = _pose(transforms, hires.frame_id or hires_info.frame_id)
        except SensorError:
            p2 = None
        if p2 is not None and pose is not None:
            hi_img, hi_cam, hi_pose = hires.data, cam2, p2
    return SensorBundle(stamp_ns=int(depth.capture_ns), rgb=rgb.data, depth_m=depth_m,
                        camera=camera, camera_to_base=pose, hires=hi_img,
                        hires_camera=hi_cam, hires_to_base=hi_pose)


def recording_bundles(recording: Recording, until_ns: int | None = None,
                      ) -> Iterable[SensorBundle]:
    """The sensor bundles of a recording's Kinect frames (capture time <= ``until_ns``),
    in capture order, each with the latest calibrations and transforms received before it
    (or the first ones, for frames recorded before any) and the 1394 image nearest in
    capture time."""
    topics = [KINECT_RGB, KINECT_DEPTH, KINECT_CALIBRATION, CAMERA1394_IMAGE,
              CAMERA1394_CALIBRATION, TF]
    rgbs: dict[int, ColorImage] = {}
    depths: dict[int, DepthImage] = {}
    hires: list[ColorImage] = []
    events: list[tuple[int, str, object]] = []
    for m in recording.messages(topics):
        s = m.sample
        if m.topic == KINECT_RGB and isinstance(s, ColorImage):
            rgbs[s.capture_ns] = s
        elif m.topic == KINECT_DEPTH and isinstance(s, DepthImage):
            depths[s.capture_ns] = s
        elif m.topic == CAMERA1394_IMAGE and isinstance(s, ColorImage):
            hires.append(s)
        else:
            events.append((m.log_ns, m.topic, s))
    stamps = sorted(set(rgbs) & set(depths))
    if until_ns is not None:
        stamps = [t for t in stamps if t <= until_ns]
    hires_times = np.array([h.capture_ns for h in hires], dtype=np.int64)
    for t in stamps:
        kinfo = _latest(events, KINECT_CALIBRATION, t)
        if not isinstance(kinfo, CameraInfo):
            raise SensorError(f"the recording has no {KINECT_CALIBRATION} (Kinect "
                              "intrinsics are needed to back-project the depth)")
        buf = TfBuffer()
        for log_ns, topic, tf in events:
            if topic == TF and isinstance(tf, Transforms) and log_ns <= t:
                buf.add(tf)
        if not buf.frames:
            first = next((tf for _, topic, tf in events if topic == TF), None)
            if isinstance(first, Transforms):
                buf.add(first)
        hi = hinfo = None
        if hires:
            hi = hires[int(np.argmin(np.abs(hires_times - t)))]
            info = _latest(events, CAMERA1394_CALIBRATION, t)
            hinfo = info if isinstance(info, CameraInfo) else None
        yield bundle_from_samples(rgbs[t], depths[t], kinfo, buf if buf.frames else None,
                                  hi, hinfo)


def _latest(events: list[tuple[int, str, object]], topic: str, t: int) -> object | None:
    before = [s for log_ns, tp, s in events if tp == topic and log_ns <= t]
    if before:
        return before[-1]
    return next((s for _, tp, s in events if tp == topic), None)


def perceive_recording(recording: Recording, at_s: float | None = None,
                       config: PerceptionConfig | None = None, library: object | None = None,
                       ) -> PerceptionFrame:
    """Perceive the recording's Kinect frames up to ``at_s`` seconds after its first frame
    (``None``: all of them), with tracking, and return the last frame's result."""
    from pipeline.perception.perceiver import Perceiver

    first = next((m.sample.capture_ns for m in recording.messages([KINECT_DEPTH])
                  if isinstance(m.sample, DepthImage)), None)
    if first is None:
        raise SensorError(f"the recording has no {KINECT_DEPTH} frames to perceive")
    if at_s is not None and (not np.isfinite(at_s) or at_s < 0):
        raise SensorError(f"--at must be a time >= 0 s after the first frame, got {at_s}")
    until = None if at_s is None else first + round(at_s * 1e9)
    perceiver = Perceiver(config or PerceptionConfig(), library)  # type: ignore[arg-type]
    result = None
    for bundle in recording_bundles(recording, until):
        result = perceiver.step(bundle)
    if result is None:  # pragma: no cover - the first frame is always <= until
        raise SensorError(f"no Kinect frame at or before {at_s} s")
    return result


# ---------------------------------------------------------------------------- files
@dataclass(frozen=True, slots=True, eq=False)
class CloudFile:
    """A point cloud read from a file: ``points`` (N, 3) float32 metres (NaN rows: no
    reading), ``colours`` (N, 3) uint8 RGB or ``None``, ``shape`` (H, W) for an organised
    cloud (row-major), else ``None``, and every other field by name (e.g. ``label``)."""

    points: np.ndarray
    colours: np.ndarray | None
    shape: tuple[int, int] | None
    fields: dict[str, np.ndarray]


_PCD_TYPES = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "<u1", ("U", 2): "<u2",
              ("U", 4): "<u4", ("I", 1): "<i1", ("I", 2): "<i2", ("I", 4): "<i4",
              ("U", 8): "<u8", ("I", 8): "<i8"}


def _lzf_decompress(data: bytes, size: int) -> bytes:
    """LZF (liblzf's format, used by PCD ``binary_compressed``)."""
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        ctrl = data[i]
        i += 1
        if ctrl < 32:  # a literal run of ctrl + 1 bytes
            out += data[i:i + ctrl + 1]
            i += ctrl + 1
            continue
        length = ctrl >> 5
        if length == 7:
            length += data[i]
            i += 1
        ref = len(out) - ((ctrl & 0x1F) << 8) - data[i] - 1
        i += 1
        if ref < 0:
            raise SensorError("corrupt LZF data in the PCD file")
        length += 2
        if ref + length <= len(out):
            out += out[ref:ref + length]
        else:  # overlapping back-reference: byte by byte
            for k in range(length):
                out.append(out[ref + k])
    if len(out) != size:
        raise SensorError(f"LZF data decompressed to {len(out)} bytes, expected {size}")
    return bytes(out)


def read_pcd(path: str | Path) -> CloudFile:
    """A PCD file (``ascii``, ``binary`` or ``binary_compressed``), every field kept."""
    p = Path(path)
    raw = p.read_bytes()
    header: dict[str, list[str]] = {}
    pos = 0
    while True:
        end = raw.find(b"\n", pos)
        if end < 0:
            raise SensorError(f"{p}: not a PCD file (no DATA line in the header)")
        line = raw[pos:end].decode("ascii", "replace").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *vals = line.split()
        header[key.upper()] = vals
        if key.upper() == "DATA":
            break
    try:
        names = header["FIELDS"]
        sizes = [int(v) for v in header["SIZE"]]
        types = header["TYPE"]
        counts = [int(v) for v in header.get("COUNT", ["1"] * len(names))]
        width, height = int(header["WIDTH"][0]), int(header.get("HEIGHT", ["1"])[0])
        npts = int(header.get("POINTS", [str(width * height)])[0])
        kind = header["DATA"][0].lower()
        dtypes = [np.dtype(_PCD_TYPES[(t.upper(), s)]) for t, s in zip(types, sizes,
                                                                       strict=True)]
    except (KeyError, ValueError, IndexError) as err:
        raise SensorError(f"{p}: malformed PCD header ({err!r})") from err
    cols: dict[str, np.ndarray] = {}
    if kind == "ascii":
        table = np.loadtxt(raw[pos:].decode("ascii").splitlines(), dtype=np.float64, ndmin=2)
        k = 0
        for name, c, dt in zip(names, counts, dtypes, strict=True):
            cols[name] = table[:, k:k + c].astype(dt).reshape(-1) if c == 1 else \
                table[:, k:k + c].astype(dt)
            k += c
    elif kind == "binary":
        rec = np.dtype([(f"{n}_{i}", dt, (c,)) for i, (n, c, dt) in
                        enumerate(zip(names, counts, dtypes, strict=True))])
        arr = np.frombuffer(raw, dtype=rec, count=npts, offset=pos)
        for i, (n, c) in enumerate(zip(names, counts, strict=True)):
            v = arr[f"{n}_{i}"]
            cols[n] = v.reshape(-1) if c == 1 else v
    elif kind == "binary_compressed":
        csize, usize = np.frombuffer(raw, dtype="<u4", count=2, offset=pos)
        data = _lzf_decompress(raw[pos + 8:pos + 8 + int(csize)], int(usize))
        off = 0
        for n, c, dt in zip(names, counts, dtypes, strict=True):
            nbytes = npts * c * dt.itemsize
            v = np.frombuffer(data, dtype=dt, count=npts * c, offset=off)
            cols[n] = v if c == 1 else v.reshape(npts, c)
            off += nbytes
    else:
        raise SensorError(f"{p}: unsupported PCD DATA kind {kind!r}")
    for axis in "xyz":
        if axis not in cols:
            raise SensorError(f"{p}: the PCD file has no {axis!r} field (fields: {names})")
    pts = np.stack([cols[a].astype(np.float32) for a in "xyz"], axis=1)
    colours = None
    for key in ("rgba", "rgb"):
        if key in cols:
            v = np.ascontiguousarray(cols[key])
            packed = v.view(np.uint32) if v.dtype.itemsize == 4 else v.astype(np.uint32)
            colours = np.stack([(packed >> 16) & 255, (packed >> 8) & 255, packed & 255],
                               axis=1).astype(np.uint8)
            break
    shape = (height, width) if height > 1 and height * width == npts else None
    extra = {k: v for k, v in cols.items() if k not in ("x", "y", "z", "rgb", "rgba")}
    return CloudFile(pts, colours, shape, extra)


def read_cloud(path: str | Path) -> CloudFile:
    """A ``.pcd`` (own reader: organisation and every field kept) or ``.ply`` (open3d)
    point cloud."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".pcd":
        return read_pcd(p)
    if suffix == ".ply":
        import open3d as o3d

        if not p.is_file():
            raise SensorError(f"cannot read {p}: no such file")
        pcd = o3d.io.read_point_cloud(p, remove_nan_points=False,
                                      remove_infinite_points=False)
        pts = np.asarray(pcd.points, dtype=np.float32)
        if len(pts) == 0:
            raise SensorError(f"{p}: no points (is it a PLY point cloud?)")
        colours = (np.clip(np.asarray(pcd.colors) * 255 + 0.5, 0, 255).astype(np.uint8)
                   if pcd.has_colors() else None)
        return CloudFile(pts, colours, None, {})
    raise SensorError(f"{p}: unsupported point cloud format {suffix!r} (use .pcd or .ply)")


def read_intrinsics(path: str | Path) -> tuple[float, float, float, float, float | None]:
    """``(fx, fy, cx, cy, depth_scale)`` of an intrinsics file: PCL's XML
    (``<depth><focal_length_x>...<z_multiplication_factor>``), JSON (``fx, fy, cx, cy``
    or a 9-value ``K``, optional ``depth_scale``) or a ROS ``camera_info`` YAML
    (``camera_matrix: data``). ``depth_scale`` (metres per unit) is ``None`` when the
    file does not say."""
    import json
    import re

    p = Path(path)
    text = p.read_text(encoding="utf-8", errors="replace")
    try:
        if p.suffix.lower() == ".xml" or text.lstrip().startswith("<"):
            part = re.search(r"<depth>(.*?)</depth>", text, re.S)
            body = part.group(1) if part else text

            def tag(name: str) -> float | None:
                m = re.search(rf"<{name}>\s*([-+0-9.eE]+)\s*</{name}>", body)
                return float(m.group(1)) if m else None

            vals = [tag(n) for n in ("focal_length_x", "focal_length_y",
                                     "principal_point_x", "principal_point_y")]
            if any(v is None for v in vals):
                raise SensorError("needs focal_length_x/y and principal_point_x/y")
            fx, fy, cx, cy = (float(v) for v in vals if v is not None)
            return fx, fy, cx, cy, tag("z_multiplication_factor")
        if p.suffix.lower() == ".json" or text.lstrip().startswith("{"):
            d = json.loads(text)
        else:
            import yaml

            d = yaml.safe_load(text)
        if not isinstance(d, dict):
            raise SensorError("expected a mapping")
        k = d.get("K") or d.get("k") or (d.get("camera_matrix") or {}).get("data")
        scale = d.get("depth_scale")
        if k is not None:
            kk = [float(v) for v in k]
            if len(kk) != 9:
                raise SensorError("K needs 9 values")
            return kk[0], kk[4], kk[2], kk[5], None if scale is None else float(scale)
        return (float(d["fx"]), float(d["fy"]), float(d["cx"]), float(d["cy"]),
                None if scale is None else float(scale))
    except SensorError as err:
        raise SensorError(f"{p}: bad intrinsics ({err})") from err
    except (KeyError, TypeError, ValueError) as err:
        raise SensorError(f"{p}: bad intrinsics ({err!r}; expected PCL XML, JSON with fx, "
                          "fy, cx, cy or K, or a ROS camera_info YAML)") from err


def bundle_from_cloud(cloud: CloudFile, stamp_ns: int = 0,
                      pose: np.ndarray | None = None) -> SensorBundle:
    """A sensor bundle from an organised cloud in an optical camera frame: the depth image
    is the points' z, the intrinsics are fitted to the cloud (``u = fx x / z + cx`` and
    ``v = fy y / z + cy`` by least squares over the valid points), the colours (grey
    when the cloud has none) are the image. :class:`SensorError` when the cloud is not
    organised or not a pinhole projection (fit residual over 1 pixel)."""
    if cloud.shape is None:
        raise SensorError("the point cloud is not organised (no image structure)")
    h, w = cloud.shape
    pts = cloud.points.reshape(h, w, 3)
    with np.errstate(invalid="ignore"):
        ok = np.all(np.isfinite(pts), axis=2) & (pts[..., 2] > 0)
    if ok.sum() < 10:
        raise SensorError(f"the organised cloud has {int(ok.sum())} valid points")
    vv, uu = np.nonzero(ok)
    p = pts[ok].astype(np.float64)
    params = []
    for coord, pix in ((p[:, 0] / p[:, 2], uu), (p[:, 1] / p[:, 2], vv)):
        a = np.stack([coord, np.ones_like(coord)], axis=1)
        sol, *_ = np.linalg.lstsq(a, pix.astype(np.float64), rcond=None)
        resid = float(np.sqrt(np.mean((a @ sol - pix) ** 2)))
        if not np.isfinite(resid) or resid > 1.0 or sol[0] <= 0:
            raise SensorError(f"the organised cloud is not a pinhole projection (fit "
                              f"residual {resid:.2f} px)")
        params.append(sol)
    (fx, cx), (fy, cy) = params
    camera = PinholeCamera(float(fx), float(fy), float(cx), float(cy), w, h)
    depth = np.where(ok, pts[..., 2], np.float32(np.nan)).astype(np.float32)
    rgb = (cloud.colours.reshape(h, w, 3) if cloud.colours is not None
           else np.full((h, w, 3), 128, np.uint8))
    return SensorBundle(stamp_ns, np.ascontiguousarray(rgb), depth, camera, pose)


def bundle_from_files(rgb_path: str | Path, depth_path: str | Path,
                      intrinsics_path: str | Path, depth_scale: float | None = None,
                      ) -> SensorBundle:
    """A sensor bundle from an RGB-D pair of image files (any format OpenCV reads; depth
    as 16-bit integers times ``depth_scale`` metres, or float metres) and an intrinsics
    file (:func:`read_intrinsics`). ``depth_scale`` ``None``: the intrinsics file's, else
    0.001 (millimetres) for integer depth and 1 for float depth. No transforms: the frame
    is derived from the table plane."""
    import cv2

    fx, fy, cx, cy, file_scale = read_intrinsics(intrinsics_path)
    rgb = cv2.imread(str(rgb_path), cv2.IMREAD_COLOR)
    if rgb is None:
        raise SensorError(f"cannot read the colour image {rgb_path}")
    depth = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
    if depth is None:
        raise SensorError(f"cannot read the depth image {depth_path}")
    if depth.ndim == 3:
        raise SensorError(f"{depth_path}: a depth image has one channel, this one has "
                          f"{depth.shape[2]}")
    if rgb.shape[:2] != depth.shape:
        raise SensorError(
            f"image sizes do not match: {rgb_path} is {rgb.shape[1]}x{rgb.shape[0]}, "
            f"{depth_path} is {depth.shape[1]}x{depth.shape[0]}")
    floating = np.issubdtype(depth.dtype, np.floating)
    scale = depth_scale if depth_scale is not None else (
        file_scale if file_scale is not None else (1.0 if floating else DEPTH_SCALE_M))
    if not np.isfinite(scale) or scale <= 0:
        raise SensorError(f"the depth scale must be > 0 metres per unit, got {scale}")
    h, w = depth.shape
    try:
        camera = PinholeCamera(fx, fy, cx, cy, w, h)
    except PipelineError as err:
        raise SensorError(f"{intrinsics_path}: {err}") from err
    return SensorBundle(0, np.ascontiguousarray(rgb[:, :, ::-1]),
                        (depth.astype(np.float64) * scale).astype(np.float32), camera, None)
