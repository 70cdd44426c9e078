"""How fast a recording grows: an estimate from its first second, before it is written.

:class:`SizeProbe` watches the samples of the first ``window_s`` seconds of capture
time: it counts them per topic and encodes and compresses the first sample of each
topic exactly as the recorder will (codecs, mirrors, chunk compression). When the
window has passed it gives a :class:`SizeEstimate`: bytes per second of capture time,
per topic. The estimate depends only on the samples and the options, not on the
machine. Messages compress together in a chunk a little better than one by one, so it
errs on the high side.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from recorder import logformat
from recorder.damage import plural
from recorder.mcapfile import Compression
from recorder.options import RecorderOptions

__all__ = ["SizeEstimate", "SizeProbe"]

_RECORD_OVERHEAD = 9 + 22 + 16  # record header, message fields, message index entry


@dataclass(frozen=True, slots=True)
class SizeEstimate:
    """Expected file bytes per second of capture time, in total and per topic."""

    bytes_per_s: float
    per_topic: Mapping[str, float]
    window_s: float
    samples: int

    def describe(self, options: RecorderOptions | None = None) -> str:
        rate = self.bytes_per_s
        text = (f"expected size: about {rate / 1e6:.1f} MB/s ({rate * 60 / 1e9:.2f} GB per "
                f"minute), from the first {plural(self.samples, 'sample')}")
        if options is not None:
            text += (f"; rgb {options.codecs.rgb.value}, depth {options.codecs.depth.value}, "
                     f"{options.compression.value} chunks")
        return text


def _compressed_size(data: bytes, compression: Compression, level: int) -> int:
    if compression is Compression.ZSTD:
        import zstandard

        return len(zstandard.ZstdCompressor(level=level).compress(data))
    if compression is Compression.LZ4:
        import lz4.frame

        return len(lz4.frame.compress(data))
    return len(data)


class SizeProbe:
    """Feed it every sample (:meth:`add`); :attr:`estimate` is set once the window passed."""

    def __init__(self, options: RecorderOptions, window_s: float = 1.0) -> None:
        self.options = options
        self.window_ns = int(window_s * 1e9)
        self._first_ns: int | None = None
        self._counts: dict[str, int] = {}
        self._sizes: dict[str, int] = {}
        self.estimate: SizeEstimate | None = None

    def message_bytes(self, sample: Any) -> int:
        """Bytes ``sample`` takes in the file (its messages and mirrors, compressed alone)."""
        opts = self.options
        _cls, parts = logformat.serialize(sample, opts.codecs)
        data = b"".join(bytes(p) for p in parts)
        size = _compressed_size(data, opts.compression, opts.zstd_level) + _RECORD_OVERHEAD
        for _t, msg in logformat.mirrors(sample, opts.mirrors, opts.codecs):
            size += _compressed_size(msg.SerializeToString(), opts.compression,
                                     opts.zstd_level) + _RECORD_OVERHEAD
        return size

    def add(self, topic: str, sample: Any, capture_ns: int) -> SizeEstimate | None:
        """Count ``sample``; returns the estimate the first time the window is over."""
        if self.estimate is not None:
            return None
        if self._first_ns is None:
            self._first_ns = capture_ns
        if capture_ns - self._first_ns >= self.window_ns:
            return self.finish()
        if self.options.topics is not None and topic not in self.options.topics:
            return None
        self._counts[topic] = self._counts.get(topic, 0) + 1
        if topic not in self._sizes:
            self._sizes[topic] = self.message_bytes(sample)
        return None

    def finish(self) -> SizeEstimate | None:
        """The estimate from what was seen (also for recordings shorter than the window)."""
        if self.estimate is not None or not self._counts:
            return None
        window = self.window_ns / 1e9
        per_topic = {t: n * self._sizes[t] / window for t, n in sorted(self._counts.items())}
        self.estimate = SizeEstimate(sum(per_topic.values()), MappingProxyType(per_topic),
                                     window, sum(self._counts.values()))
        return self.estimate
