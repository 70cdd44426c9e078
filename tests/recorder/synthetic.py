"""A small source of synthetic sensor samples for the recorder tests.

It yields every sample type on its topic, at the nominal rates, from seeded random
arrays: a legitimate test source (the data is arbitrary, the recorder's behaviour is
what the tests check), independent of the simulator.
"""

from __future__ import annotations

import functools
import heapq
from collections.abc import Iterator, Mapping

import numpy as np

from recorder import topics as T
from recorder.samples import (
    CameraInfo,
    ColorImage,
    DepthImage,
    DialogueTurn,
    GroundTruth,
    GroundTruthObject,
    LaserScan,
    Sample,
    Transform,
    Transforms,
)

START_NS = 1_700_000_000_000_000_000


@functools.cache
def _gradient(h: int, w: int) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([(x * 247 // w), (y * 247 // h), ((x + y) * 247 // (w + h))],
                    axis=-1).astype(np.uint8)


def color(ns: int, rng: np.random.Generator, h: int = 480, w: int = 640,
          frame: str = T.KINECT_FRAME) -> ColorImage:
    # smooth gradients plus noise: compresses like a camera image, not like white noise
    noise = rng.integers(0, 8, size=(h, w, 3), dtype=np.uint8)
    return ColorImage(ns, frame, _gradient(h, w) + noise)


def depth(ns: int, rng: np.random.Generator) -> DepthImage:
    d = rng.integers(500, 4000, size=(480, 640), dtype=np.uint16)
    d[:10] = 0
    return DepthImage(ns, T.KINECT_FRAME, d)


def laser(ns: int, rng: np.random.Generator) -> LaserScan:
    r = rng.uniform(0.1, 10.0, 1081).astype(np.float32)
    r[::97] = np.inf
    return LaserScan(ns, T.LASER_FRAME, -2.356194490192345, 0.004363323129985824, r,
                     rng.uniform(0, 1000, 1081).astype(np.float32))


def calibration(ns: int, frame: str = T.KINECT_FRAME, w: int = 640, h: int = 480) -> CameraInfo:
    return CameraInfo(ns, frame, w, h, (525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0),
                      (0.01, -0.02, 0.0, 0.0, 0.001))


def transforms(ns: int) -> Transforms:
    return Transforms(ns, (
        Transform(T.BASE_LINK, T.KINECT_FRAME, (0.1, 0.0, 1.2), (-0.6, 0.6, -0.37, 0.37)),
        Transform(T.BASE_LINK, T.LASER_FRAME, (0.2, 0.0, 0.3), (0.0, 0.0, 0.0, 1.0)),
    ))


def ground_truth(ns: int, rng: np.random.Generator) -> GroundTruth:
    mask = np.zeros((480, 640), np.uint16)
    mask[100:200, 100:180] = 3
    mask[220:300, 300:360] = 12
    objs = (
        GroundTruthObject(3, "porridge", ("food", "can"), "can", (0.8, 0.1, 0.8),
                          (0.0, 0.0, 0.0, 1.0), (0.07, 0.07, 0.1), None),
        GroundTruthObject(12, "ice tea", ("drink", "box"), "box", (0.8, 0.1, 0.9),
                          (0.0, 0.0, 0.38268343, 0.92387953), (0.06, 0.09, 0.1), 3),
    )
    return GroundTruth(ns, T.KINECT_FRAME, objs, mask)


def dialogue(ns: int, i: int) -> DialogueTurn:
    if i % 2 == 0:
        return DialogueTurn(ns, "user", "I want the drink to the left of a food", 0.87)
    return DialogueTurn(ns, "robot", "Do you mean the ice tea?", 1.0)


class SyntheticSource:
    """Kinect RGB + depth + ground truth at ``kinect_hz``, laser at 40 Hz, 1394 at 15 Hz,
    calibrations and tf at 1 Hz, a dialogue turn every 2 s."""

    def __init__(self, seed: int = 0, kinect_hz: float = 30.0, camera1394: bool = True,
                 ground_truth: bool = True) -> None:
        self.seed = seed
        self.kinect_hz = kinect_hz
        self.camera1394 = camera1394
        self.ground_truth = ground_truth

    @property
    def metadata(self) -> Mapping[str, str]:
        return {"robot": "kejia", "source": "synthetic", "seed": str(self.seed)}

    def samples(self, duration_s: float) -> Iterator[tuple[str, Sample]]:
        rng = np.random.default_rng(self.seed)
        streams: list[tuple[float, str]] = [(self.kinect_hz, "kinect"), (40.0, "laser"),
                                            (1.0, "slow"), (0.5, "dialogue")]
        if self.camera1394:
            streams.append((15.0, "1394"))
        heap = [(START_NS, k, name, 0, rate) for k, (rate, name) in enumerate(streams)]
        heapq.heapify(heap)
        end = START_NS + int(duration_s * 1e9)
        while heap:
            ns, k, name, i, rate = heapq.heappop(heap)
            if ns >= end:
                continue
            heapq.heappush(heap, (START_NS + int((i + 1) * 1e9 / rate), k, name, i + 1, rate))
            if name == "kinect":
                yield T.KINECT_RGB, color(ns, rng)
                yield T.KINECT_DEPTH, depth(ns, rng)
                if self.ground_truth:
                    yield T.SIM_GROUND_TRUTH, ground_truth(ns, rng)
            elif name == "laser":
                yield T.LASER_SCAN, laser(ns, rng)
            elif name == "slow":
                yield T.TF, transforms(ns)
                yield T.KINECT_CALIBRATION, calibration(ns)
                yield T.CAMERA1394_CALIBRATION, calibration(ns, T.CAMERA1394_FRAME, 1280, 960)
            elif name == "dialogue":
                yield T.DIALOGUE, dialogue(ns, i)
            else:
                yield T.CAMERA1394_IMAGE, color(ns, rng, 960, 1280, T.CAMERA1394_FRAME)
