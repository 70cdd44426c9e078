import datetime

from google.protobuf import timestamp_pb2 as _timestamp_pb2
from recorder.proto.kejia import common_pb2 as _common_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class KBObject(_message.Message):
    __slots__ = ("id", "name", "categories", "position", "size", "confidence")
    ID_FIELD_NUMBER: _ClassVar[int]
    NAME_FIELD_NUMBER: _ClassVar[int]
    CATEGORIES_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    SIZE_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    id: int
    name: str
    categories: _containers.RepeatedScalarFieldContainer[str]
    position: _common_pb2.Vector3
    size: _common_pb2.Vector3
    confidence: float
    def __init__(self, id: _Optional[int] = ..., name: _Optional[str] = ..., categories: _Optional[_Iterable[str]] = ..., position: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., size: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., confidence: _Optional[float] = ...) -> None: ...

class RelationPair(_message.Message):
    __slots__ = ("subject", "object")
    SUBJECT_FIELD_NUMBER: _ClassVar[int]
    OBJECT_FIELD_NUMBER: _ClassVar[int]
    subject: int
    object: int
    def __init__(self, subject: _Optional[int] = ..., object: _Optional[int] = ...) -> None: ...

class KnowledgeBase(_message.Message):
    __slots__ = ("timestamp", "frame_id", "objects", "front", "behind", "left", "right", "above", "below")
    TIMESTAMP_FIELD_NUMBER: _ClassVar[int]
    FRAME_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    FRONT_FIELD_NUMBER: _ClassVar[int]
    BEHIND_FIELD_NUMBER: _ClassVar[int]
    LEFT_FIELD_NUMBER: _ClassVar[int]
    RIGHT_FIELD_NUMBER: _ClassVar[int]
    ABOVE_FIELD_NUMBER: _ClassVar[int]
    BELOW_FIELD_NUMBER: _ClassVar[int]
    timestamp: _timestamp_pb2.Timestamp
    frame_id: str
    objects: _containers.RepeatedCompositeFieldContainer[KBObject]
    front: _containers.RepeatedCompositeFieldContainer[RelationPair]
    behind: _containers.RepeatedCompositeFieldContainer[RelationPair]
    left: _containers.RepeatedCompositeFieldContainer[RelationPair]
    right: _containers.RepeatedCompositeFieldContainer[RelationPair]
    above: _containers.RepeatedCompositeFieldContainer[RelationPair]
    below: _containers.RepeatedCompositeFieldContainer[RelationPair]
    def __init__(self, timestamp: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., frame_id: _Optional[str] = ..., objects: _Optional[_Iterable[_Union[KBObject, _Mapping]]] = ..., front: _Optional[_Iterable[_Union[RelationPair, _Mapping]]] = ..., behind: _Optional[_Iterable[_Union[RelationPair, _Mapping]]] = ..., left: _Optional[_Iterable[_Union[RelationPair, _Mapping]]] = ..., right: _Optional[_Iterable[_Union[RelationPair, _Mapping]]] = ..., above: _Optional[_Iterable[_Union[RelationPair, _Mapping]]] = ..., below: _Optional[_Iterable[_Union[RelationPair, _Mapping]]] = ...) -> None: ...
