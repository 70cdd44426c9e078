"""Synthetic organised depth images of boxes on a table, rendered analytically (ray-box
intersection), for the perception tests: no simulator, exact geometry."""

from __future__ import annotations

import numpy as np

from pipeline.perception.frame import PinholeCamera, SensorBundle

CAMERA = PinholeCamera(525.0, 525.0, 319.5, 239.5, 640, 480)


def camera_pose(height: float = 1.35, pitch_deg: float = 38.0) -> np.ndarray:
    """A camera at (0, 0, height) in base_link looking forward (+x) and down by pitch."""
    p = np.radians(pitch_deg)
    forward = np.array([np.cos(p), 0.0, -np.sin(p)])
    right = np.array([0.0, -1.0, 0.0])
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = right, down, forward
    pose[:3, 3] = (0.0, 0.0, height)
    return pose


def render(boxes: list[tuple[tuple[float, float, float], tuple[float, float, float]]],
           table_height: float = 0.75, table_x: tuple[float, float] = (0.45, 1.2),
           table_y: tuple[float, float] = (-0.5, 0.5), pose: np.ndarray | None = None,
           camera: PinholeCamera = CAMERA) -> tuple[SensorBundle, np.ndarray]:
    """``(bundle, instance mask)``: axis-aligned ``boxes`` (centre, size) on a table top
    (a thin box) over a floor; instance ids 1..n in the given order."""
    pose = camera_pose() if pose is None else pose
    h, w = camera.shape
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    d_cam = np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy,
                      np.ones_like(u, dtype=float)], axis=-1).reshape(-1, 3)
    d = d_cam @ pose[:3, :3].T
    o = pose[:3, 3]
    best = np.full(len(d), np.inf)
    inst = np.zeros(len(d), dtype=np.uint16)
    table = ((np.mean(table_x), np.mean(table_y), table_height - 0.01),
             (table_x[1] - table_x[0], table_y[1] - table_y[0], 0.02))
    floor = ((0.0, 0.0, -0.01), (20.0, 20.0, 0.02))
    for k, (c, s) in enumerate([floor, table, *boxes]):
        lo = np.asarray(c) - np.asarray(s) / 2
        hi = np.asarray(c) + np.asarray(s) / 2
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo - o) / d, (hi - o) / d
        tn = np.nanmax(np.minimum(t1, t2), axis=1)
        tf = np.nanmin(np.maximum(t1, t2), axis=1)
        hit = (tn <= tf) & (tn > 0) & (tn < best)
        best[hit] = tn[hit]
        inst[hit] = max(0, k - 1)
    depth = np.where(np.isfinite(best), best, 0).reshape(h, w).astype(np.float32)
    rgb = np.full((h, w, 3), 120, np.uint8)
    rgb[inst.reshape(h, w) > 0] = (200, 60, 40)
    return SensorBundle(0, rgb, depth, camera, pose), inst.reshape(h, w)
