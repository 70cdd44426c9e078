"""Evaluation of the whole perception pipeline on random simulated scenes.

For each scene (``sim.random_scene``, 3 to 15 objects by default), the simulated KeJia's
first Kinect frame, 1394 image and transforms are perceived
(``pipeline.perception.perceiver.perceive`` with the shipped library) and compared with the
simulation's ground truth:

- **segmentation**: a ground-truth object is *visible* when at least ``min_visible_px``
  Kinect pixels show it; perceived objects (their pixels in ``PerceptionFrame.labels``) and
  visible objects are paired one-to-one, greedily by decreasing mask IoU, when the IoU is at
  least ``iou`` (0.5). Recall = paired / visible, precision = paired / perceived; a
  *phantom* is a perceived object most of whose pixels show no object at all. Recall is also
  given for the *isolated* visible objects (not stacked and not within ``touch_m`` of
  another object's box), which the issue's bar (>= 0.95) is about;
- **recognition**: over the visible objects, TP = paired and given the right name, FP = a
  perceived object given a name that is not its paired object's (or unpaired and named),
  total = visible objects (so segmentation misses count against recall), as in Table 4;
- **relations**: the ground-truth KB (``replay.groundtruth.kb_from_ground_truth``)
  restricted to the visible objects against the perceived KB, whose ids are mapped through
  the pairing: TP = perceived relation pairs ``(rel, a, b)`` that the ground truth holds,
  FP = the others, total = the ground truth's pairs.

:func:`sweep` repeats this as noise (a factor on every noise parameter of ``NoiseSpec``),
clutter (objects per scene) and occlusion (the generator's ``occlusion_probability``)
grow; :func:`plot_sweep` draws the F1 figures of each sweep as a PNG (OpenCV drawing).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import cv2
import numpy as np

from annotate.perception_eval import Counts

__all__ = ["PerceivedScene", "SceneEvalParams", "SceneEvalResult", "evaluate_scenes",
           "format_scene_table", "perceive_scene", "plot_sweep", "sweep"]

_NOISE_FIELDS = ("depth_sigma_coeff", "edge_dropout", "dark_dropout", "specular_dropout",
                 "grazing_dropout", "random_dropout", "rgb_sigma", "camera_1394_sigma")


@dataclass(frozen=True, slots=True)
class SceneEvalParams:
    """What to evaluate: ``scenes`` scenes, scene ``k`` from seed ``seed + k`` with a number
    of objects drawn in ``[min_objects, max_objects]``; ``noise_scale`` multiplies every
    noise parameter (1: the simulator's defaults; probabilities are capped at 1);
    ``occlusion_probability`` / ``stack_probability`` override the generator's (None: its
    defaults 0.35 / 0.2); matching thresholds as in the module docstring."""

    scenes: int = 20
    seed: int = 0
    min_objects: int = 3
    max_objects: int = 15
    noise_scale: float = 1.0
    occlusion_probability: float | None = None
    stack_probability: float | None = None
    min_visible_px: int = 100
    iou: float = 0.5
    touch_m: float = 0.005


@dataclass(frozen=True, slots=True)
class SceneEvalResult:
    """Counts over the scenes (see the module docstring)."""

    scenes: int = 0
    visible: int = 0
    paired: int = 0
    isolated: int = 0
    isolated_paired: int = 0
    perceived: int = 0
    phantoms: int = 0
    recognition: Counts = field(default_factory=Counts)
    relations: Counts = field(default_factory=Counts)

    @property
    def seg_recall(self) -> float:
        return self.paired / self.visible if self.visible else 1.0

    @property
    def seg_precision(self) -> float:
        return self.paired / self.perceived if self.perceived else 1.0

    @property
    def isolated_recall(self) -> float:
        return self.isolated_paired / self.isolated if self.isolated else 1.0

    def __add__(self, o: SceneEvalResult) -> SceneEvalResult:
        return SceneEvalResult(
            self.scenes + o.scenes, self.visible + o.visible, self.paired + o.paired,
            self.isolated + o.isolated, self.isolated_paired + o.isolated_paired,
            self.perceived + o.perceived, self.phantoms + o.phantoms,
            self.recognition + o.recognition, self.relations + o.relations)


def _scene(p: SceneEvalParams, k: int):  # type: ignore[no-untyped-def]
    from sim.generate import GeneratorParams, random_scene

    rng = np.random.default_rng([p.seed, k])
    n = int(rng.integers(p.min_objects, p.max_objects + 1))
    gen = GeneratorParams()
    if p.occlusion_probability is not None:
        gen = replace(gen, occlusion_probability=p.occlusion_probability)
    if p.stack_probability is not None:
        gen = replace(gen, stack_probability=p.stack_probability)
    scene = random_scene(p.seed + k, n, params=gen)
    if p.noise_scale != 1.0:
        noise = scene.noise
        changes = {}
        for name in _NOISE_FIELDS:
            v = getattr(noise, name) * p.noise_scale
            changes[name] = min(v, 1.0) if name.endswith("dropout") else v
        scene = replace(scene, noise=replace(noise, **changes))
    return scene


def _isolated(objects: Sequence, touch_m: float) -> set[int]:  # type: ignore[type-arg]
    from replay.groundtruth import aabb_size

    boxes = {}
    for o in objects:
        c, s = np.asarray(o.position, float), np.asarray(aabb_size(o), float)
        boxes[o.id] = (c - s / 2, c + s / 2)
    stacked = {o.id for o in objects if o.supported_by is not None} | {
        o.supported_by for o in objects if o.supported_by is not None}
    out = set()
    for a, (lo, hi) in boxes.items():
        if a in stacked:
            continue
        near = False
        for b, (lo2, hi2) in boxes.items():
            if b == a:
                continue
            gap = np.maximum(np.maximum(lo2 - hi, lo - hi2), 0.0)
            if float(np.linalg.norm(gap)) <= touch_m:
                near = True
                break
        if not near:
            out.add(a)
    return out


@dataclass(frozen=True, slots=True)
class PerceivedScene:
    """One simulated scene perceived: the perception ``frame`` (its ``kb``, ``objects``,
    ``labels``), the ground truth ``gt`` of the same Kinect frame, the ``visible``
    ground-truth ids, and ``to_gt``: perceived id -> the visible ground-truth id it is paired
    with (see the module docstring; unpaired perceived objects are absent)."""

    frame: Any
    gt: Any
    visible: frozenset[int]
    to_gt: Mapping[int, int]
    joint: Mapping[tuple[int, int], int]
    area: Mapping[int, int]


def perceive_scene(scene: Any, library: object = None, min_visible_px: int = 100,
                   iou: float = 0.5) -> PerceivedScene:
    """Perceive the first frame of ``scene`` (a ``sim.SceneSpec``) and pair the perceived
    objects with the visible ground-truth ones (greedily by decreasing mask IoU >= ``iou``)."""
    from pipeline.perception.perceiver import perceive
    from pipeline.perception.recognition import default_library
    from replay.sensors import bundle_from_samples
    from sim.source import SimSource

    src = SimSource(scene)
    rgb, depth, gt = src.kinect_frame(0)
    bundle = bundle_from_samples(rgb, depth, src.kinect_calibration(0), src.transforms(0),
                                 src.camera1394_frame(0), src.camera1394_calibration(0))
    frame = perceive(bundle, None, library if library is not None else default_library())
    inst = np.asarray(gt.instance_mask)
    labels = np.asarray(frame.labels)
    gt_ids, gt_px = np.unique(inst[inst > 0], return_counts=True)
    visible = {int(i) for i, n in zip(gt_ids, gt_px, strict=True) if n >= min_visible_px}
    pred = {o.id: o for o in frame.objects}
    # pixel counts of every (perceived, true) pair
    codes, counts = np.unique(labels.astype(np.int64) * 65536 + inst, return_counts=True)
    joint: dict[tuple[int, int], int] = {}
    area_p: dict[int, int] = {}
    area_g: dict[int, int] = {}
    for c, n in zip(codes, counts, strict=True):
        a, b = int(c) // 65536, int(c) % 65536
        joint[(a, b)] = int(n)
        area_p[a] = area_p.get(a, 0) + int(n)
        area_g[b] = area_g.get(b, 0) + int(n)
    pairs = []
    for (a, b), n in joint.items():
        if a in pred and b in visible:
            overlap = n / (area_p[a] + area_g[b] - n)
            if overlap >= iou:
                pairs.append((overlap, a, b))
    pairs.sort(key=lambda t: (-t[0], t[1], t[2]))
    to_gt: dict[int, int] = {}
    used: set[int] = set()
    for _, a, b in pairs:
        if a not in to_gt and b not in used:
            to_gt[a] = b
            used.add(b)
    return PerceivedScene(frame, gt, frozenset(visible), MappingProxyType(to_gt),
                          MappingProxyType(joint), MappingProxyType(area_p))


def evaluate_scene(p: SceneEvalParams, k: int, library: object = None) -> SceneEvalResult:
    """Scene ``k`` of ``p`` (see the module docstring)."""
    from pipeline.perception.perceiver import UNKNOWN
    from replay.groundtruth import kb_from_ground_truth

    seen = perceive_scene(_scene(p, k), library, p.min_visible_px, p.iou)
    frame, gt, visible, to_gt = seen.frame, seen.gt, set(seen.visible), dict(seen.to_gt)
    joint, area_p = seen.joint, seen.area
    pred = {o.id: o for o in frame.objects}
    phantoms = sum(1 for a in pred if joint.get((a, 0), 0) > area_p.get(a, 0) / 2)
    names = {o.id: o.name for o in gt.objects}
    tp = sum(1 for a, b in to_gt.items() if pred[a].name == names[b])
    fp = sum(1 for a, o in pred.items()
             if o.name not in (UNKNOWN, "", None) and (a not in to_gt or o.name != names[to_gt[a]]))
    iso = _isolated(gt.objects, p.touch_m) & visible
    truth = kb_from_ground_truth(gt)
    rel_true = {(r, a, b) for r, prs in truth.relations.items() for a, b in prs
                if a in visible and b in visible}
    rel_pred = {(r, to_gt.get(a, -a), to_gt.get(b, -b))
                for r, prs in frame.kb.relations.items() for a, b in prs}
    rtp = len(rel_pred & rel_true)
    return SceneEvalResult(1, len(visible), len(to_gt), len(iso),
                           sum(1 for b in to_gt.values() if b in iso), len(pred), phantoms,
                           Counts(tp, fp, len(visible)),
                           Counts(rtp, len(rel_pred) - rtp, len(rel_true)))


def evaluate_scenes(p: SceneEvalParams, library: object = None,
                    tick: Callable[[int], None] | None = None) -> SceneEvalResult:
    """The counts over the ``p.scenes`` scenes of ``p``."""
    total = SceneEvalResult()
    for k in range(p.scenes):
        total = total + evaluate_scene(p, k, library)
        if tick is not None:
            tick(1)
    return total


SWEEPS: dict[str, tuple[str, tuple[float, ...]]] = {
    "noise": ("noise_scale", (0.0, 1.0, 2.0, 4.0)),
    "clutter": ("max_objects", (3, 6, 10, 15)),
    "occlusion": ("occlusion_probability", (0.0, 0.35, 0.7, 1.0)),
}
"""Each sweep: the parameter of :class:`SceneEvalParams` it varies, and its values."""


def sweep(p: SceneEvalParams, library: object = None,
          tick: Callable[[int], None] | None = None) -> list[tuple[str, SceneEvalResult]]:
    """:func:`evaluate_scenes` along every sweep of :data:`SWEEPS` (rows ``"noise x2"``,
    ``"clutter <=10"``, ``"occlusion 0.7"``, ...)."""
    rows = []
    for label, (name, values) in SWEEPS.items():
        for v in values:
            q = replace(p, **{name: v})  # type: ignore[arg-type]
            if name == "max_objects":
                q = replace(q, min_objects=int(v), max_objects=int(v))
                text = f"clutter {int(v)}"
            elif name == "noise_scale":
                text = f"noise x{v:g}"
            else:
                text = f"{label} {v:g}"
            rows.append((text, evaluate_scenes(q, library, tick)))
    return rows


def format_scene_table(rows: Sequence[tuple[str, SceneEvalResult]]) -> str:
    """One line per condition: scenes, segmentation, recognition and relation figures."""
    head = (f"{'condition':<14} {'scenes':>6} {'visible':>7} {'seg R':>6} {'seg P':>6} "
            f"{'iso R':>6} {'phantom':>7}  {'rec P':>5} {'rec R':>5} {'rec F1':>6}  "
            f"{'rel P':>5} {'rel R':>5} {'rel F1':>6}")
    lines = [head]
    for name, r in rows:
        c, e = r.recognition, r.relations
        lines.append(
            f"{name:<14} {r.scenes:>6} {r.visible:>7} {r.seg_recall:>6.3f} "
            f"{r.seg_precision:>6.3f} {r.isolated_recall:>6.3f} {r.phantoms:>7}  "
            f"{c.precision:>5.3f} {c.recall:>5.3f} {c.f1:>6.3f}  {e.precision:>5.3f} "
            f"{e.recall:>5.3f} {e.f1:>6.3f}")
    return "\n".join(lines)


def plot_sweep(rows: Sequence[tuple[str, SceneEvalResult]]) -> bytes:
    """A PNG: one panel per sweep, segmentation recall, recognition F1 and relation F1
    against the swept value."""
    panels = [(label, [r for r in rows if r[0].startswith(label)]) for label in SWEEPS]
    w, h, pad = 360, 300, 50
    img = np.full((h, w * len(panels), 3), 255, np.uint8)
    series = (("seg R", (200, 60, 40), lambda r: r.seg_recall),
              ("rec F1", (40, 140, 40), lambda r: r.recognition.f1),
              ("rel F1", (40, 60, 200), lambda r: r.relations.f1))
    for i, (label, sub) in enumerate(panels):
        x0 = i * w
        cv2.rectangle(img, (x0 + pad, 30), (x0 + w - 20, h - pad), (0, 0, 0), 1)
        cv2.putText(img, label, (x0 + pad, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1,
                    cv2.LINE_AA)
        for frac in (0.0, 0.5, 1.0):
            y = int(h - pad - frac * (h - pad - 30))
            cv2.putText(img, f"{frac:.1f}", (x0 + 12, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                        (0, 0, 0), 1, cv2.LINE_AA)
        n = max(1, len(sub) - 1)
        for j, (name, _) in enumerate(sub):
            x = int(x0 + pad + j * (w - pad - 20) / n)
            cv2.putText(img, name.split()[-1], (x - 12, h - pad + 18),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        for k, (sname, color, get) in enumerate(series):
            pts = [(int(x0 + pad + j * (w - pad - 20) / n),
                    int(h - pad - get(r) * (h - pad - 30))) for j, (_, r) in enumerate(sub)]
            bgr = color  # the canvas is RGB (converted to BGR once, for the encoder)
            for a, b in itertools.pairwise(pts):
                cv2.line(img, a, b, bgr, 2, cv2.LINE_AA)
            for q in pts:
                cv2.circle(img, q, 3, bgr, -1, cv2.LINE_AA)
            cv2.putText(img, sname, (x0 + pad + 8 + 90 * k, h - 12), cv2.FONT_HERSHEY_SIMPLEX,
                        0.45, bgr, 1, cv2.LINE_AA)
    ok, buf = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()
