"""Where the replay's knowledge base comes from, and when it is computed.

A :class:`KBSource` turns *observations* of a recording into knowledge bases; two are
registered in :data:`KB_SOURCES`:

- ``perception``: every synchronised Kinect frame (:class:`~replay.sync.SyncedFrame`)
  goes through :class:`pipeline.perception.perceiver.Perceiver` (stateful: tracking keeps
  the object ids of earlier frames);
- ``ground-truth``: every ``/sim/ground_truth`` frame of a simulated recording becomes
  the KB that a perfect perception would build (:func:`replay.groundtruth.kb_from_ground_truth`).

A :class:`Schedule` (registry :data:`SCHEDULES`) says which observations are turned into
KBs: ``turn`` (the default) the latest observation before each user turn, ``every`` every
N-th observation, ``change`` an observation that differs from the last one used.
``turn`` is the default because a KB is only ever read when the user speaks (grounding,
the dialogue, the plan): perceiving then gives the KB of the scene as it was when the
user spoke, costs one perception per turn instead of 30 per second, and makes the
outputs independent of the sensor rates of the recording.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from pipeline.kb import KnowledgeBase
from recorder.samples import GroundTruth
from recorder.topics import KINECT_DEPTH, KINECT_RGB, SIM_GROUND_TRUTH
from replay.errors import ReplayError
from replay.names import DEFAULT_KB_SOURCE, DEFAULT_SCHEDULE
from replay.sync import SYNC_TOPICS, SyncedFrame

__all__ = [
    "DEFAULT_KB_SOURCE",
    "DEFAULT_SCHEDULE",
    "KB_SOURCES",
    "SCHEDULES",
    "ChangeSchedule",
    "EverySchedule",
    "GroundTruthSource",
    "KBSource",
    "KBSourceError",
    "Observation",
    "PerceptionSource",
    "Schedule",
    "TurnSchedule",
    "make_kb_source",
    "make_schedule",
]



class KBSourceError(ReplayError):
    """A KB source or schedule that is unknown, unavailable or misconfigured."""


@dataclass(frozen=True, slots=True, eq=False)
class Observation:
    """One input of a KB source: its log time, capture time and data."""

    log_ns: int
    stamp_ns: int
    data: Any


class KBSource(Protocol):
    """Turns observations (in log order) into knowledge bases."""

    name: str

    @property
    def topics(self) -> frozenset[str]:
        """The recording topics it needs."""
        ...

    @property
    def synchronised(self) -> bool:
        """Whether its observations are synchronised Kinect frames."""
        ...

    def observation(self, topic: str, sample: Any, log_ns: int) -> Observation | None:
        """The observation a raw message is (``None``: not one); unused when synchronised."""
        ...

    def compute(self, obs: Observation) -> KnowledgeBase:
        """The KB of ``obs`` (called in log order)."""
        ...

    def changed(self, before: Observation, after: Observation) -> bool:
        """Whether ``after`` shows a different scene than ``before``."""
        ...

    def missing(self, topic_counts: dict[str, int]) -> str | None:
        """Why the source cannot run on a recording with these message counts, or None."""
        ...


class GroundTruthSource:
    """The KB of the simulation's ground truth (simulated recordings only)."""

    name = "ground-truth"
    topics = frozenset({SIM_GROUND_TRUTH})
    synchronised = False

    def observation(self, topic: str, sample: Any, log_ns: int) -> Observation | None:
        if topic == SIM_GROUND_TRUTH and isinstance(sample, GroundTruth):
            return Observation(log_ns, sample.capture_ns, sample)
        return None

    def compute(self, obs: Observation) -> KnowledgeBase:
        from replay.groundtruth import kb_from_ground_truth

        return kb_from_ground_truth(obs.data)

    def changed(self, before: Observation, after: Observation) -> bool:
        return bool(before.data.objects != after.data.objects)

    def kb_at(self, recording: Any, stamp_ns: int) -> KnowledgeBase | None:
        """The ground-truth KB of the frame nearest ``stamp_ns`` (capture time), or None
        when the recording has no ground truth (the reference perception is compared to)."""
        best: Observation | None = None
        for msg in recording.messages([SIM_GROUND_TRUTH]):
            obs = self.observation(msg.topic, msg.sample, msg.log_ns)
            if obs is not None and (best is None or abs(obs.stamp_ns - stamp_ns)
                                    < abs(best.stamp_ns - stamp_ns)):
                best = obs
        return None if best is None else self.compute(best)

    def missing(self, topic_counts: dict[str, int]) -> str | None:
        if topic_counts.get(SIM_GROUND_TRUTH):
            return None
        return (f"the recording has no {SIM_GROUND_TRUTH} messages (ground truth exists only "
                "in simulated recordings: use --kb-source perception)")


class PerceptionSource:
    """The KB perception builds from the synchronised Kinect frames.

    ``library`` ``None`` is the shipped object library
    (:func:`pipeline.perception.recognition.default_library`). A scene has changed
    (schedules ``turn`` and ``change``) when more than ``change_fraction`` of the pixels
    valid in both depth images moved by more than ``change_depth_m`` plus three times the
    Kinect's axial noise at that depth (sigma(z) = 1.2 mm + 1.9 mm (z - 0.4 m)^2, Nguyen et
    al. 2012), counting only solid regions (a 3x3 erosion drops the one-pixel flicker at
    depth edges). Defaults 0.02 m and 0.001 (0.1 % of the image: an object of about 4.5 cm
    at 1.4 m that moved).
    """

    name = "perception"
    topics = SYNC_TOPICS
    synchronised = True

    def __init__(self, config: Any = None, library: Any = None, *,
                 change_depth_m: float = 0.02, change_fraction: float = 0.001) -> None:
        try:
            from pipeline.perception.perceiver import Perceiver
        except ImportError as err:
            raise KBSourceError("perception is not part of this build "
                                "(pipeline.perception.perceiver is missing)") from err
        from pipeline.perception.frame import PerceptionConfig

        self.library_note: str | None = None
        if library is None:
            library = self._shipped_library()
        self._perceiver: Any = Perceiver(config or PerceptionConfig(), library)
        self.change_depth_m = change_depth_m
        self.change_fraction = change_fraction

    def _shipped_library(self) -> Any:
        """The shipped object library, or None (objects stay unknown) when it is missing."""
        from pipeline.errors import PipelineError

        try:
            from pipeline.perception.recognition import default_library

            return default_library()
        except (ImportError, PipelineError) as err:
            self.library_note = f"no object library ({err}): objects stay unknown"
            return None

    def observation(self, topic: str, sample: Any, log_ns: int) -> Observation | None:
        return None

    def compute(self, obs: Observation) -> KnowledgeBase:
        frame: SyncedFrame = obs.data
        return self._perceiver.step(frame.bundle()).kb  # type: ignore[no-any-return]

    def changed(self, before: Observation, after: Observation) -> bool:
        import cv2

        a = before.data.depth.data.astype(np.float32) / np.float32(1000.0)
        b = after.data.depth.data.astype(np.float32) / np.float32(1000.0)
        if a.shape != b.shape:
            return True
        valid = (a > 0) & (b > 0)
        n = int(valid.sum())
        if n == 0:
            return True
        sigma = 0.0012 + 0.0019 * (a - 0.4) ** 2  # Kinect axial noise (Nguyen et al. 2012)
        moved = (np.abs(a - b) > self.change_depth_m + 3.0 * sigma) & valid
        # one-pixel flicker at depth edges is not a change: keep solid regions only
        solid = cv2.erode(moved.astype(np.uint8), np.ones((3, 3), np.uint8))
        return bool(int(solid.sum()) > self.change_fraction * n)

    def missing(self, topic_counts: dict[str, int]) -> str | None:
        for topic in (KINECT_DEPTH, KINECT_RGB):
            if not topic_counts.get(topic):
                return f"the recording has no {topic} messages: perception needs RGB-D frames"
        return None


KBSourceFactory = Callable[..., KBSource]

KB_SOURCES: dict[str, KBSourceFactory] = {"perception": PerceptionSource,
                                          "ground-truth": GroundTruthSource}
"""KB source name -> factory (keyword options of the source)."""


def make_kb_source(name: str, **options: Any) -> KBSource:
    try:
        factory = KB_SOURCES[name]
    except KeyError as err:
        raise KBSourceError(f"unknown KB source {name!r} (known: {', '.join(KB_SOURCES)})"
                            ) from err
    return factory(**options)


# ---------------------------------------------------------------------- schedules
class Schedule(Protocol):
    """Decides which observations become knowledge bases."""

    name: str

    def on_observation(self, index: int, obs: Observation, last_used: Observation | None,
                       source: KBSource) -> bool:
        """Compute the KB of ``obs`` now? (``index`` counts observations from 0)."""
        ...

    def at_turn(self, latest: Observation, last_used: Observation | None,
                source: KBSource) -> bool:
        """Compute the KB of ``latest`` (not used yet) at a user turn?"""
        ...


@dataclass(frozen=True, slots=True)
class TurnSchedule:
    """The latest observation before each user turn (the default; see the module doc),
    unless the scene has not changed since the observation last used (``source.changed``):
    then the KB of that one still holds, and the noise of a new perception of the same
    scene does not make it a new KB."""

    name = "turn"

    def on_observation(self, index: int, obs: Observation, last_used: Observation | None,
                       source: KBSource) -> bool:
        return False

    def at_turn(self, latest: Observation, last_used: Observation | None,
                source: KBSource) -> bool:
        return last_used is None or source.changed(last_used, latest)


@dataclass(frozen=True, slots=True)
class EverySchedule:
    """Every ``n``-th observation (``n = 1``: every Kinect frame), from the first."""

    n: int = 1
    name = "every"

    def __post_init__(self) -> None:
        if self.n < 1:
            raise KBSourceError(f"the 'every' schedule needs n >= 1, not {self.n}")

    def on_observation(self, index: int, obs: Observation, last_used: Observation | None,
                       source: KBSource) -> bool:
        return index % self.n == 0

    def at_turn(self, latest: Observation, last_used: Observation | None,
                source: KBSource) -> bool:
        return False


@dataclass(frozen=True, slots=True)
class ChangeSchedule:
    """The first observation and every one that differs from the last one used."""

    name = "change"

    def on_observation(self, index: int, obs: Observation, last_used: Observation | None,
                       source: KBSource) -> bool:
        return last_used is None or source.changed(last_used, obs)

    def at_turn(self, latest: Observation, last_used: Observation | None,
                source: KBSource) -> bool:
        return False


SCHEDULES: dict[str, Callable[..., Schedule]] = {"turn": TurnSchedule, "every": EverySchedule,
                                                 "change": ChangeSchedule}
"""Schedule name -> factory."""


def make_schedule(name: str, every_n: int = 1) -> Schedule:
    try:
        factory = SCHEDULES[name]
    except KeyError as err:
        raise KBSourceError(f"unknown schedule {name!r} (known: {', '.join(SCHEDULES)})"
                            ) from err
    return factory(every_n) if factory is EverySchedule else factory()
