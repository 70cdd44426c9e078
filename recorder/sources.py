"""Sources of recordings: one Protocol, one registry.

A source yields ``(topic, sample)`` pairs in capture-time order. The simulated KeJia is
one; device drivers on the robot and importers of existing ROS bags implement the same
Protocol and register themselves under a name, so that ``kejia record --source NAME``
can open them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping
from typing import Any, Protocol, runtime_checkable

from recorder.errors import SourceError
from recorder.samples import Sample

__all__ = [
    "SOURCES",
    "Source",
    "SourceFactory",
    "open_source",
    "register_source",
    "resolve_source",
    "source_names",
]


@runtime_checkable
class Source(Protocol):
    """Produces samples for a recording.

    ``metadata`` becomes the MCAP ``recording`` metadata record (robot, session, scene,
    ...). ``samples`` yields ``(topic, sample)`` pairs, ordered by ``capture_ns``, until
    ``duration_s`` of capture time has passed (or the source is exhausted); a source
    does not sleep: the recorder paces it when real-time pacing is asked for.
    """

    @property
    def metadata(self) -> Mapping[str, str]: ...

    def samples(self, duration_s: float) -> Iterator[tuple[str, Sample]]: ...


SourceFactory = Callable[..., Source]

SOURCES: dict[str, SourceFactory | str] = {
    # Built-in sources, imported only when opened: name -> "module:factory".
    "sim": "sim.source:open_sim_source",
    # live devices of the robot (recorder.live; kejia record --robot robots/kejia.yaml)
    "zenoh": "recorder.live.zenoh_source:open_zenoh_source",
    "scip": "recorder.live.scip:open_scip_source",
    "camera": "recorder.live.capture:open_camera_source",
    "dialogue": "recorder.live.dialogue_source:open_dialogue_source",
}
"""The registry: a factory, or a lazy ``"module:factory"`` reference to one."""


def register_source(name: str, factory: SourceFactory | str) -> None:
    """Make ``factory`` (or ``"module:factory"``) available as ``open_source(name, ...)``."""
    SOURCES[name] = factory


def source_names() -> list[str]:
    """The registered sources' names, sorted."""
    return sorted(SOURCES)


def resolve_source(name: str) -> SourceFactory:
    """The factory registered as ``name``, importing its module if it is a lazy entry."""
    try:
        entry = SOURCES[name]
    except KeyError as err:
        known = ", ".join(source_names()) or "none"
        raise SourceError(f"unknown source {name!r} (registered: {known})") from err
    if not isinstance(entry, str):
        return entry
    module_name, _, attr = entry.partition(":")
    try:
        factory: SourceFactory = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise SourceError(f"source {name!r}: cannot load {entry!r}: {err}") from err
    SOURCES[name] = factory
    return factory


def open_source(name: str, /, **options: Any) -> Source:
    """Open the registered source ``name`` with its keyword options."""
    return resolve_source(name)(**options)
