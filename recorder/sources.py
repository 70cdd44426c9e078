"""Sources of recordings: one Protocol, one registry.

A source yields ``(topic, sample)`` pairs in capture-time order. The simulated KeJia is
one; device drivers on the robot and importers of existing ROS bags implement the same
Protocol and register themselves under a name, so that ``kejia record --source NAME``
can open them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Any, Protocol, runtime_checkable

from recorder.errors import SourceError
from recorder.samples import Sample

__all__ = ["SOURCES", "Source", "SourceFactory", "open_source", "register_source"]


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

SOURCES: dict[str, SourceFactory] = {}


def register_source(name: str, factory: SourceFactory) -> None:
    """Make ``factory`` available as ``open_source(name, ...)``."""
    SOURCES[name] = factory


def open_source(name: str, /, **options: Any) -> Source:
    """Open the registered source ``name`` with its keyword options."""
    _load_builtin_sources()
    try:
        factory = SOURCES[name]
    except KeyError as err:
        known = ", ".join(sorted(SOURCES)) or "none"
        raise SourceError(f"unknown source {name!r} (registered: {known})") from err
    return factory(**options)


def _load_builtin_sources() -> None:
    # Importing the simulator registers it under "sim".
    import recorder.sim  # noqa: F401
