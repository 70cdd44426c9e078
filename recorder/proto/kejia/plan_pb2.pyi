import datetime

from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class PlanStep(_message.Message):
    __slots__ = ("action", "object", "step")
    ACTION_FIELD_NUMBER: _ClassVar[int]
    OBJECT_FIELD_NUMBER: _ClassVar[int]
    STEP_FIELD_NUMBER: _ClassVar[int]
    action: str
    object: int
    step: int
    def __init__(self, action: _Optional[str] = ..., object: _Optional[int] = ..., step: _Optional[int] = ...) -> None: ...

class SolverStatistics(_message.Message):
    __slots__ = ("satisfiable", "horizon", "models", "choices", "conflicts", "atoms", "rules")
    SATISFIABLE_FIELD_NUMBER: _ClassVar[int]
    HORIZON_FIELD_NUMBER: _ClassVar[int]
    MODELS_FIELD_NUMBER: _ClassVar[int]
    CHOICES_FIELD_NUMBER: _ClassVar[int]
    CONFLICTS_FIELD_NUMBER: _ClassVar[int]
    ATOMS_FIELD_NUMBER: _ClassVar[int]
    RULES_FIELD_NUMBER: _ClassVar[int]
    satisfiable: bool
    horizon: int
    models: int
    choices: int
    conflicts: int
    atoms: int
    rules: int
    def __init__(self, satisfiable: _Optional[bool] = ..., horizon: _Optional[int] = ..., models: _Optional[int] = ..., choices: _Optional[int] = ..., conflicts: _Optional[int] = ..., atoms: _Optional[int] = ..., rules: _Optional[int] = ...) -> None: ...

class Plan(_message.Message):
    __slots__ = ("timestamp", "target", "steps", "statistics")
    TIMESTAMP_FIELD_NUMBER: _ClassVar[int]
    TARGET_FIELD_NUMBER: _ClassVar[int]
    STEPS_FIELD_NUMBER: _ClassVar[int]
    STATISTICS_FIELD_NUMBER: _ClassVar[int]
    timestamp: _timestamp_pb2.Timestamp
    target: int
    steps: _containers.RepeatedCompositeFieldContainer[PlanStep]
    statistics: SolverStatistics
    def __init__(self, timestamp: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., target: _Optional[int] = ..., steps: _Optional[_Iterable[_Union[PlanStep, _Mapping]]] = ..., statistics: _Optional[_Union[SolverStatistics, _Mapping]] = ...) -> None: ...
