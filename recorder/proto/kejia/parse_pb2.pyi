import datetime

from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Parse(_message.Message):
    __slots__ = ("timestamp", "utterance", "logical_form", "derivation", "score", "ok")
    TIMESTAMP_FIELD_NUMBER: _ClassVar[int]
    UTTERANCE_FIELD_NUMBER: _ClassVar[int]
    LOGICAL_FORM_FIELD_NUMBER: _ClassVar[int]
    DERIVATION_FIELD_NUMBER: _ClassVar[int]
    SCORE_FIELD_NUMBER: _ClassVar[int]
    OK_FIELD_NUMBER: _ClassVar[int]
    timestamp: _timestamp_pb2.Timestamp
    utterance: str
    logical_form: str
    derivation: str
    score: float
    ok: bool
    def __init__(self, timestamp: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., utterance: _Optional[str] = ..., logical_form: _Optional[str] = ..., derivation: _Optional[str] = ..., score: _Optional[float] = ..., ok: _Optional[bool] = ...) -> None: ...
