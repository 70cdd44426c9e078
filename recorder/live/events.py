"""The records a live recording adds to the file: events and clock estimates.

Both are written as messages of their own topics, in the same chunks as the samples (a
crash keeps them like any message): ``/recorder/events`` (``kejia.RecorderEvent``: gaps,
connections, clock jumps) and ``/recorder/clock`` (``kejia.ClockEstimate``: every device
clock's offset, drift and error bound, about once a second). :data:`LIVE_TOPICS` extends
the topic table with them (``RecorderOptions.topic_table``); readers that do not know
the schemas pass them over (the replay does).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from recorder.live.clocks import ClockEstimate
from recorder.logformat import from_timestamp, to_timestamp
from recorder.proto.kejia import live_pb2
from recorder.topics import TOPICS, TopicSpec

__all__ = [
    "CLOCK_TOPIC",
    "EVENTS_TOPIC",
    "LIVE_TOPICS",
    "LiveEvent",
    "clock_message",
    "event_from_message",
    "live_topic_table",
]

EVENTS_TOPIC = "/recorder/events"
CLOCK_TOPIC = "/recorder/clock"

LIVE_TOPICS: Mapping[str, TopicSpec] = MappingProxyType({
    EVENTS_TOPIC: TopicSpec(EVENTS_TOPIC, "kejia.RecorderEvent",
                            "live recording events: gaps per topic, connections, clock jumps"),
    CLOCK_TOPIC: TopicSpec(CLOCK_TOPIC, "kejia.ClockEstimate",
                           "offset, drift and error bound of every device clock", None, 1.0,
                           None, "ns, ppm"),
})
"""The topics of a live recording's own records."""


def live_topic_table(base: Mapping[str, TopicSpec] = TOPICS) -> Mapping[str, TopicSpec]:
    """``base`` with :data:`LIVE_TOPICS` added."""
    return MappingProxyType({**base, **LIVE_TOPICS})


@dataclass(frozen=True, slots=True)
class LiveEvent:
    """One event (see ``recorder/proto/kejia/live.proto`` for the fields)."""

    at_ns: int
    kind: str
    source: str
    topic: str = ""
    reason: str = ""
    since_ns: int = 0
    until_ns: int = 0
    step_ns: int = 0

    def message(self) -> live_pb2.RecorderEvent:
        return live_pb2.RecorderEvent(
            timestamp=to_timestamp(self.at_ns), kind=self.kind, source=self.source,
            topic=self.topic, reason=self.reason, since_ns=self.since_ns,
            until_ns=self.until_ns, step_ns=self.step_ns)

    @property
    def gap_s(self) -> float:
        """A ``gap_end``'s length in seconds (0 for other events)."""
        return (self.until_ns - self.since_ns) / 1e9 if self.kind == "gap_end" else 0.0

    def line(self) -> str:
        """The event in one line for the terminal."""
        where = f"{self.source}{' ' + self.topic if self.topic else ''}"
        if self.kind == "gap_start":
            return f"gap on {where}: {self.reason}"
        if self.kind == "gap_end":
            return f"gap on {where} ended after {self.gap_s:.2f} s"
        if self.kind == "clock_jump":
            return (f"clock of {self.source} jumped by {self.step_ns / 1e9:+.3f} s "
                    f"({self.reason})")
        return f"{self.source} {self.kind}{': ' + self.reason if self.reason else ''}"


def event_from_message(msg: live_pb2.RecorderEvent) -> LiveEvent:
    """The event a ``kejia.RecorderEvent`` message holds."""
    return LiveEvent(from_timestamp(msg.timestamp), msg.kind, msg.source, msg.topic,
                     msg.reason, msg.since_ns, msg.until_ns, msg.step_ns)


def clock_message(at_ns: int, source: str, est: ClockEstimate) -> live_pb2.ClockEstimate:
    """A ``kejia.ClockEstimate`` message of ``est``."""
    return live_pb2.ClockEstimate(
        timestamp=to_timestamp(at_ns), source=source, device_ns=est.device_ns,
        offset_ns=est.offset_ns, drift_ppm=est.drift_ppm, error_bound_ns=est.error_bound_ns,
        samples=est.samples, span_s=est.span_s, jumps=est.jumps, warm=est.warm)
