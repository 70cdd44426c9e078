import datetime

from google.protobuf import timestamp_pb2 as _timestamp_pb2
from recorder.proto.kejia import common_pb2 as _common_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class SimObject(_message.Message):
    __slots__ = ("id", "name", "categories", "shape", "position", "rotation", "size", "supported_by")
    ID_FIELD_NUMBER: _ClassVar[int]
    NAME_FIELD_NUMBER: _ClassVar[int]
    CATEGORIES_FIELD_NUMBER: _ClassVar[int]
    SHAPE_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    ROTATION_FIELD_NUMBER: _ClassVar[int]
    SIZE_FIELD_NUMBER: _ClassVar[int]
    SUPPORTED_BY_FIELD_NUMBER: _ClassVar[int]
    id: int
    name: str
    categories: _containers.RepeatedScalarFieldContainer[str]
    shape: str
    position: _common_pb2.Vector3
    rotation: _common_pb2.Quaternion
    size: _common_pb2.Vector3
    supported_by: int
    def __init__(self, id: _Optional[int] = ..., name: _Optional[str] = ..., categories: _Optional[_Iterable[str]] = ..., shape: _Optional[str] = ..., position: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., rotation: _Optional[_Union[_common_pb2.Quaternion, _Mapping]] = ..., size: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., supported_by: _Optional[int] = ...) -> None: ...

class SimGroundTruth(_message.Message):
    __slots__ = ("timestamp", "frame_id", "objects", "instance_mask_png", "mask_width", "mask_height")
    TIMESTAMP_FIELD_NUMBER: _ClassVar[int]
    FRAME_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    INSTANCE_MASK_PNG_FIELD_NUMBER: _ClassVar[int]
    MASK_WIDTH_FIELD_NUMBER: _ClassVar[int]
    MASK_HEIGHT_FIELD_NUMBER: _ClassVar[int]
    timestamp: _timestamp_pb2.Timestamp
    frame_id: str
    objects: _containers.RepeatedCompositeFieldContainer[SimObject]
    instance_mask_png: bytes
    mask_width: int
    mask_height: int
    def __init__(self, timestamp: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., frame_id: _Optional[str] = ..., objects: _Optional[_Iterable[_Union[SimObject, _Mapping]]] = ..., instance_mask_png: _Optional[bytes] = ..., mask_width: _Optional[int] = ..., mask_height: _Optional[int] = ...) -> None: ...
