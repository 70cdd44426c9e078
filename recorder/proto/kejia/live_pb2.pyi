import datetime

from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class RecorderEvent(_message.Message):
    __slots__ = ("timestamp", "kind", "source", "topic", "reason", "since_ns", "until_ns", "step_ns")
    TIMESTAMP_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    TOPIC_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    SINCE_NS_FIELD_NUMBER: _ClassVar[int]
    UNTIL_NS_FIELD_NUMBER: _ClassVar[int]
    STEP_NS_FIELD_NUMBER: _ClassVar[int]
    timestamp: _timestamp_pb2.Timestamp
    kind: str
    source: str
    topic: str
    reason: str
    since_ns: int
    until_ns: int
    step_ns: int
    def __init__(self, timestamp: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., kind: _Optional[str] = ..., source: _Optional[str] = ..., topic: _Optional[str] = ..., reason: _Optional[str] = ..., since_ns: _Optional[int] = ..., until_ns: _Optional[int] = ..., step_ns: _Optional[int] = ...) -> None: ...

class ClockEstimate(_message.Message):
    __slots__ = ("timestamp", "source", "device_ns", "offset_ns", "drift_ppm", "error_bound_ns", "samples", "span_s", "jumps", "warm")
    TIMESTAMP_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    DEVICE_NS_FIELD_NUMBER: _ClassVar[int]
    OFFSET_NS_FIELD_NUMBER: _ClassVar[int]
    DRIFT_PPM_FIELD_NUMBER: _ClassVar[int]
    ERROR_BOUND_NS_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_FIELD_NUMBER: _ClassVar[int]
    SPAN_S_FIELD_NUMBER: _ClassVar[int]
    JUMPS_FIELD_NUMBER: _ClassVar[int]
    WARM_FIELD_NUMBER: _ClassVar[int]
    timestamp: _timestamp_pb2.Timestamp
    source: str
    device_ns: int
    offset_ns: int
    drift_ppm: float
    error_bound_ns: int
    samples: int
    span_s: float
    jumps: int
    warm: bool
    def __init__(self, timestamp: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., source: _Optional[str] = ..., device_ns: _Optional[int] = ..., offset_ns: _Optional[int] = ..., drift_ppm: _Optional[float] = ..., error_bound_ns: _Optional[int] = ..., samples: _Optional[int] = ..., span_s: _Optional[float] = ..., jumps: _Optional[int] = ..., warm: _Optional[bool] = ...) -> None: ...
