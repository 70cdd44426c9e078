"""``kejia record``: record a session from a source (the simulated KeJia) into MCAP."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

NAME = "record"
HELP = "record a session (the simulated KeJia, or the robot's live devices) into an MCAP file"

_SIZE_UNITS = {"": 1, "k": 1024, "m": 1024**2, "g": 1024**3}


def _size(text: str) -> int:
    t = text.strip().lower().removesuffix("b").removesuffix("i")
    unit = t[-1] if t and t[-1] in "kmg" else ""
    try:
        value = float(t[: len(t) - len(unit)])
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"not a size: {text!r} (e.g. 500M, 2G)") from err
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive and finite: {text!r}")
    return int(value * _SIZE_UNITS[unit])


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from err
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive finite number: {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--sim", metavar="SCENE",
                     help="record the simulated KeJia in SCENE (a scene spec file or a "
                          "built-in scene name such as table1)")
    src.add_argument("--source", metavar="NAME",
                     help="record from the registered source NAME (kejia sources lists them)")
    src.add_argument("--robot", metavar="ROBOT.yaml",
                     help="record the live devices of a robot configuration (e.g. "
                          "robots/kejia.yaml: sources, topics, frames, rates, codecs; "
                          "docs/recording.md), each on its own clock, synchronised, with "
                          "gaps instead of failures; its recording: section gives the "
                          "defaults of the codec and chunk options")
    parser.add_argument("--source-option", metavar="KEY=VALUE", action="append", default=[],
                        help="an option of --source (repeatable; default: the source's own)")
    parser.add_argument("--duration", type=_positive, required=True, metavar="S",
                        help="seconds of capture time to record")
    parser.add_argument("-o", "--output", required=True, metavar="FILE.mcap",
                        help="output file (with splitting: FILE_000.mcap, FILE_001.mcap, ...); "
                             "missing folders are created; locked while it is written")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing output file (default: refuse)")
    parser.add_argument("--seed", type=int, default=None,
                        help="random seed of the simulator (default: the scene's)")
    from recorder.mcapfile import Compression

    parser.add_argument("--compression", choices=[c.value for c in Compression],
                        default=None,
                        help="chunk compression (default zstd)")
    parser.add_argument("--zstd-level", type=int, default=None, choices=range(1, 20),
                        metavar="1-19", help="zstd level (default 1: fast)")
    parser.add_argument("--rgb", choices=("raw", "jpeg"), default=None,
                        help="colour image codec (default jpeg: about 15x smaller than raw; "
                             "raw keeps the exact pixels)")
    parser.add_argument("--jpeg-quality", type=int, default=None, metavar="1-100",
                        help="JPEG quality (default 90)")
    parser.add_argument("--depth", choices=("raw", "png"), default=None,
                        help="depth image codec, both lossless (default raw: in zstd chunks "
                             "smaller than png and cheaper to encode)")
    parser.add_argument("--split-size", type=_size, metavar="SIZE",
                        help="start a new file after SIZE bytes (e.g. 2G; default: no split)")
    parser.add_argument("--split-duration", type=_positive, metavar="S",
                        help="start a new file every S seconds of log time (default: no split)")
    parser.add_argument("--chunk-duration", type=_positive, default=None, metavar="S",
                        help="close a chunk at least every S seconds (bounds crash loss; "
                             "default 1)")
    parser.add_argument("--fsync", action="store_true",
                        help="force every chunk to the disk (survives a power loss)")
    parser.add_argument("--topics", metavar="T1,T2,...",
                        help="record only these topics (default: all)")
    parser.add_argument("--mirror", action="append", default=None, metavar="TOPIC",
                        help="mirror topics to write (repeatable; default /dialogue/log; "
                             "also /sim/instance_mask)")
    parser.add_argument("--log-clock", choices=("capture", "wall"), default=None,
                        help="log_time source: capture (capture time + 1 ms, deterministic; "
                             "the default for --sim) or wall (reception time; the default for "
                             "--source)")
    parser.add_argument("--realtime", action="store_true",
                        help="pace the source to the wall clock; the achieved real-time factor "
                             "is reported and stored in the file")
    parser.add_argument("--queue", type=int, default=None, metavar="N",
                        help="writer queue length in messages (default 512)")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress display and no size estimate (live recordings "
                             "still print their gap events)")


def _source_options(pairs: list[str]) -> dict[str, Any]:
    from recorder.errors import SourceError

    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise SourceError(f"--source-option needs KEY=VALUE, got {pair!r}")
        out[key] = value
    return out


class _ProgressLine:
    """One updating line on a terminal; a line every 5 s (and the last) otherwise."""

    def __init__(self) -> None:
        self._tty = sys.stderr.isatty()
        self._printed = -1e9
        self._line = ""

    def __call__(self, p: Any) -> None:
        self._line = (f"recording {p.elapsed_s:7.2f} / {p.duration_s:.2f} s  "
                      f"{p.received:7d} sample{'s' if p.received != 1 else ' '}  "
                      f"{p.dropped} dropped  "
                      f"{p.bytes_written / 1e6:8.1f} MB"
                      + (f"  {p.realtime_factor:.2f}x real time"
                         if p.realtime_factor is not None else ""))
        if self._tty:
            print("\r" + self._line, end="", file=sys.stderr, flush=True)
        elif p.elapsed_s - self._printed >= 5.0:
            self._printed = p.elapsed_s
            print(self._line, file=sys.stderr, flush=True)
            self._line = ""

    def note(self, text: str) -> None:
        """A line of its own (the size estimate), above the updating line."""
        print(("\r\033[K" if self._tty else "") + text, file=sys.stderr, flush=True)

    def done(self) -> None:
        if self._tty:
            print(file=sys.stderr)
        elif self._line:
            print(self._line, file=sys.stderr, flush=True)


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    import contextlib
    import signal

    # SIGTERM ends a recording like Ctrl-C: the file is closed with its summary.
    previous: Any = None
    with contextlib.suppress(ValueError):  # ValueError: not the main thread
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        return _record(args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


_DEFAULTS = {"compression": "zstd", "zstd_level": 1, "rgb": "jpeg", "jpeg_quality": 90,
             "depth": "raw", "chunk_duration": 1.0, "queue": 512}
_ROBOT_KEYS = {"chunk_duration": "chunk_duration_s"}


def _option(args: argparse.Namespace, key: str, robot: Any) -> Any:
    """A recorder option: the command line's, else the robot configuration's, else the
    default."""
    value = getattr(args, key)
    if value is None and robot is not None:
        value = robot.recording.get(_ROBOT_KEYS.get(key, key))
    return _DEFAULTS[key] if value is None else value


def _record(args: argparse.Namespace) -> int:
    from recorder.logformat import CodecOptions
    from recorder.sources import open_source
    from recorder.topics import DIALOGUE_LOG
    from recorder.writer import FixedLatency, RecorderOptions, SystemClock

    robot = None
    options: dict[str, Any] = _source_options(args.source_option)
    if args.robot is not None:
        from recorder.live.robotconfig import load_robot

        robot = load_robot(args.robot)
        name = "robot"
    elif args.sim is not None:
        name = "sim"
        options["scene"] = args.sim
    else:
        name = args.source
    log_clock = args.log_clock or ("capture" if args.sim is not None else "wall")
    clock: Any = FixedLatency() if log_clock == "capture" else SystemClock()
    if args.seed is not None:
        options["seed"] = args.seed
    topics = (frozenset(t.strip() for t in args.topics.split(",") if t.strip())
              if args.topics else None)
    rec_options = RecorderOptions(
        compression=_option(args, "compression", robot),
        zstd_level=int(_option(args, "zstd_level", robot)),
        chunk_duration_s=float(_option(args, "chunk_duration", robot)),
        codecs=CodecOptions(rgb=_option(args, "rgb", robot), depth=_option(args, "depth", robot),
                            jpeg_quality=int(_option(args, "jpeg_quality", robot))),
        split_size=args.split_size, split_duration_s=args.split_duration, topics=topics,
        mirrors=frozenset(args.mirror if args.mirror is not None else [DIALOGUE_LOG]),
        queue_messages=int(_option(args, "queue", robot)), clock=clock, fsync=args.fsync)
    if robot is not None:
        meta = {"source": "robot", **robot.metadata}
        return _record_live(args, list(robot.devices), rec_options, robot.live, meta)
    source = open_source(name, **options)
    meta = {"source": name, **{f"source.{k}": str(v) for k, v in sorted(options.items())}}
    from recorder.live.device import Device

    if isinstance(source, Device):  # a live device alone
        from recorder.live.session import LiveOptions

        return _record_live(args, [source], rec_options, LiveOptions(), meta)
    return _record_source(args, source, rec_options, meta)


def _record_source(args: argparse.Namespace, source: Any, rec_options: Any,
                   meta: dict[str, str]) -> int:
    from recorder.damage import plural
    from recorder.recording import REALTIME_TOLERANCE, realtime_note, record

    progress = None if args.quiet else _ProgressLine()

    def estimate(e: Any) -> None:
        if progress is not None:
            progress.note(e.describe(rec_options))

    try:
        stats = record(source, args.output, args.duration, rec_options, metadata=meta,
                       realtime=args.realtime, progress=progress, overwrite=args.overwrite,
                       make_parents=True, on_size_estimate=None if args.quiet else estimate)
    finally:
        if progress is not None:
            progress.done()
    _print_written(stats, plural)
    if stats.realtime_factor is not None:
        line = realtime_note(stats.realtime_factor)
        print(line, file=sys.stderr if stats.realtime_factor < 1 - REALTIME_TOLERANCE
              else sys.stdout)
    return 0


def _print_written(stats: Any, plural: Any) -> None:
    files = ", ".join(str(f) for f in stats.files)
    print(f"wrote {plural(stats.total_written, 'message')}, "
          f"{stats.bytes_written / 1e6:.1f} MB in {plural(stats.chunks, 'chunk')} to {files}")
    if stats.total_dropped:
        per_topic = ", ".join(f"{t}: {n}" for t, n in sorted(stats.dropped.items()))
        print(f"dropped {plural(stats.total_dropped, 'sample')} (writer too slow): "
              f"{per_topic}", file=sys.stderr)


class _StatusBlock:
    """The live status as a block of lines rewritten in place on a terminal; nothing in
    pipes (events are printed as lines either way)."""

    def __init__(self, quiet: bool) -> None:
        self._tty = sys.stderr.isatty() and not quiet
        self._shown = 0

    def _clear(self) -> None:
        if self._shown:
            print(f"\033[{self._shown}F\033[J", end="", file=sys.stderr)
            self._shown = 0

    def status(self, st: Any) -> None:
        if not self._tty:
            return
        self._clear()
        lines = st.lines()
        print("\n".join(lines), file=sys.stderr, flush=True)
        self._shown = len(lines)

    def event(self, ev: Any) -> None:
        self._clear()
        print(f"kejia record: {ev.line()}", file=sys.stderr, flush=True)

    def done(self) -> None:
        self._shown = 0


def _record_live(args: argparse.Namespace, devices: list[Any], rec_options: Any, live: Any,
                 meta: dict[str, str]) -> int:
    from recorder.damage import plural
    from recorder.live.session import record_live

    view = _StatusBlock(args.quiet)
    try:
        result = record_live(devices, args.output, args.duration, rec_options, live,
                             metadata=meta, on_event=view.event, on_status=view.status,
                             overwrite=args.overwrite, make_parents=True)
    finally:
        view.done()
    _print_written(result.stats, plural)
    print("\n".join(result.summary_lines()))
    return 0
