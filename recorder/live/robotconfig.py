"""One configuration file for a robot (``robots/kejia.yaml``): its devices, topics,
frames, rates, codecs, clock and fault settings; what ``kejia record --robot`` opens.

::

    robot: kejia
    recording: {rgb: jpeg, depth: raw, compression: zstd}
    clock: {window_s: 30, warmup_s: 5}
    faults: {stall_s: 2, backoff_s: 0.1, backoff_max_s: 5}
    devices:
      laser: {type: scip, host: 192.168.0.10, rate_hz: 40}
      ros:   {type: zenoh, connect: [tcp/127.0.0.1:7447], topics: {/tf: /tf}}
      sim:   {type: sim, scene: table1, topics: [/tf, /laser/scan]}

Every device is a source of the registry (:mod:`recorder.sources`) by its ``type``;
its other keys are the factory's options, and its key in ``devices`` is its name. A
registered source that is not a live device (the simulator) is played at its capture
pace (:class:`~recorder.live.sourcedevice.SourceDevice`; ``topics`` and ``rates``
say what it produces). Unknown keys are errors naming the file and the field.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

from recorder.errors import RecorderError
from recorder.live.device import Device, makes_device
from recorder.live.session import LiveOptions
from recorder.live.sourcedevice import SourceDevice
from recorder.topics import TOPICS

__all__ = ["RobotConfig", "RobotConfigError", "load_robot"]

_RECORDING_KEYS = ("rgb", "depth", "jpeg_quality", "compression", "zstd_level",
                   "chunk_duration_s", "queue")
_CLOCK_KEYS = {"window_s": "clock_window_s", "warmup_s": "clock_warmup_s",
               "young_s": "clock_young_s"}
_FAULT_KEYS = ("stall_s", "stall_periods", "backoff_s", "backoff_max_s", "read_timeout_s",
               "clock_every_s", "status_every_s", "rate_window_s", "queue_readings")


class RobotConfigError(RecorderError):
    """A robot configuration that cannot be read or used (names the file and field)."""


@dataclass(frozen=True, slots=True)
class RobotConfig:
    """A loaded robot configuration."""

    path: Path
    robot: str
    devices: tuple[Device, ...]
    live: LiveOptions
    recording: Mapping[str, Any]
    description: str = ""

    @property
    def metadata(self) -> dict[str, str]:
        return {"robot": self.robot, "robot_config": self.path.name,
                **({"description": self.description} if self.description else {})}


def _mapping(value: Any, where: str) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise RobotConfigError(f"{where} must be a mapping, not {type(value).__name__}")
    return value


def _device(name: str, spec: Any, where: str) -> Device:
    from recorder.sources import resolve_source

    spec = dict(_mapping(spec, where))
    kind = spec.pop("type", None)
    if not isinstance(kind, str):
        raise RobotConfigError(f"{where}.type is missing (a source name: kejia sources)")
    try:
        factory = resolve_source(kind)
    except RecorderError as err:
        raise RobotConfigError(f"{where}.type: {err}") from err
    params = inspect.signature(factory).parameters
    if "name" in params:
        spec.setdefault("name", name)
    topics = spec.pop("topics", None) if "topics" not in params else spec.get("topics")
    rates = spec.pop("rates", None) if "rates" not in params else spec.get("rates")
    if not any(p.kind is p.VAR_KEYWORD for p in params.values()):
        unknown = sorted(set(spec) - set(params))
        if unknown:
            raise RobotConfigError(f"{where}: unknown option{'s' if len(unknown) > 1 else ''} "
                                   f"{', '.join(unknown)} of {kind} (options: "
                                   f"{', '.join(params)})")
    if makes_device(factory):
        try:
            made = factory(**spec)
        except (TypeError, ValueError, RecorderError) as err:
            raise RobotConfigError(f"{where}: {err}") from err
        if isinstance(made, Device):
            return made
        raise RobotConfigError(f"{where}: {kind} did not make a live device")
    # a plain source (the simulator): played at its capture pace
    if topics is None:  # a factory may say what its source produces (the simulator does)
        topic_list = [str(t) for t in getattr(factory, "default_topics", ())]
    else:
        topic_list = [t.strip() for t in topics.split(",")] if isinstance(topics, str) \
            else [str(t) for t in topics]
    if not topic_list:
        raise RobotConfigError(f"{where}.topics: list the topics {kind} produces")
    for t in topic_list:
        if t not in TOPICS:
            raise RobotConfigError(f"{where}.topics: unknown topic {t!r}")
    if kind == "sim" and topics is not None:
        spec["topics"] = topic_list
    return SourceDevice(name, kind, tuple(topic_list), {k: v for k, v in spec.items()
                                                        if k != "name"},
                        {str(k): float(v) for k, v in _mapping(rates, f"{where}.rates").items()})


def load_robot(path: str | os.PathLike[str]) -> RobotConfig:
    """Read and check the robot configuration at ``path`` (see the module)."""
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except OSError as err:
        raise RobotConfigError(f"cannot read robot configuration {p}: "
                               f"{err.strerror or err}") from err
    except yaml.YAMLError as err:
        raise RobotConfigError(f"{p} is not valid YAML: {err}") from err
    top = dict(_mapping(data, str(p)))
    known = {"robot", "description", "devices", "recording", "clock", "faults"}
    unknown = sorted(set(top) - known)
    if unknown:
        raise RobotConfigError(f"{p}: unknown key{'s' if len(unknown) > 1 else ''} "
                               f"{', '.join(unknown)} (known: {', '.join(sorted(known))})")
    devices_spec = _mapping(top.get("devices"), f"{p}: devices")
    if not devices_spec:
        raise RobotConfigError(f"{p}: devices is empty (at least one device)")
    devices = tuple(_device(str(n), s, f"{p}: devices.{n}") for n, s in devices_spec.items())
    live_kw: dict[str, Any] = {}
    for key, value in _mapping(top.get("clock"), f"{p}: clock").items():
        if key not in _CLOCK_KEYS:
            raise RobotConfigError(f"{p}: clock.{key} is unknown (known: "
                                   f"{', '.join(_CLOCK_KEYS)})")
        live_kw[_CLOCK_KEYS[key]] = value
    for key, value in _mapping(top.get("faults"), f"{p}: faults").items():
        if key not in _FAULT_KEYS:
            raise RobotConfigError(f"{p}: faults.{key} is unknown (known: "
                                   f"{', '.join(_FAULT_KEYS)})")
        live_kw[key] = value
    types = {f.name: f.type for f in fields(LiveOptions)}
    try:
        typed: dict[str, Any] = {k: (int(v) if types[k] == "int" else float(v))
                                 for k, v in live_kw.items()}
        live = LiveOptions(**typed)
    except (TypeError, ValueError, RecorderError) as err:
        raise RobotConfigError(f"{p}: {err}") from err
    recording = dict(_mapping(top.get("recording"), f"{p}: recording"))
    bad = sorted(set(recording) - set(_RECORDING_KEYS))
    if bad:
        raise RobotConfigError(f"{p}: recording.{bad[0]} is unknown (known: "
                               f"{', '.join(_RECORDING_KEYS)})")
    return RobotConfig(p, str(top.get("robot", p.stem)), devices, live, recording,
                       str(top.get("description", "")))
