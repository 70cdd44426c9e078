"""Conversion between :class:`pipeline.kb.KnowledgeBase` and the ``kejia.KnowledgeBase``
message of the log format (topic ``/kb``).

The recorder knows nothing of the pipeline and the pipeline nothing of logs; the replay
is where the two meet. Both directions are lossless for every KB that
:meth:`KnowledgeBase.create` accepts: ids, names, categories (in order), geometry
(present or absent), confidence and the six relation sets (both directions stored).
"""

from __future__ import annotations

from typing import Any

from pipeline.errors import KBError
from pipeline.kb import KBObject, KnowledgeBase, Relation
from recorder.logformat import from_timestamp, to_timestamp
from recorder.proto.kejia import knowledge_base_pb2
from replay.errors import ReplayError

__all__ = ["KBMessageError", "kb_from_message", "kb_to_message"]


class KBMessageError(ReplayError):
    """A ``kejia.KnowledgeBase`` message that is not a valid knowledge base."""


def kb_to_message(kb: KnowledgeBase, stamp_ns: int = 0) -> Any:
    """The ``kejia.KnowledgeBase`` message of ``kb`` stamped ``stamp_ns``."""
    msg: Any = knowledge_base_pb2.KnowledgeBase(timestamp=to_timestamp(stamp_ns),
                                                frame_id="base_link")
    for o in kb.objects:
        entry = msg.objects.add(id=o.id, name=o.name, categories=list(o.categories),
                                confidence=o.confidence)
        if o.position is not None:
            entry.position.x, entry.position.y, entry.position.z = o.position
        if o.size is not None:
            entry.size.x, entry.size.y, entry.size.z = o.size
    for rel in Relation:
        field = getattr(msg, rel.value)
        for x, y in sorted(kb.pairs(rel)):
            field.add(subject=x, object=y)
    return msg


def kb_from_message(msg: Any) -> tuple[KnowledgeBase, int]:
    """The knowledge base of a ``kejia.KnowledgeBase`` message and its stamp (ns)."""
    objects = []
    for o in msg.objects:
        pos = (o.position.x, o.position.y, o.position.z) if o.HasField("position") else None
        size = (o.size.x, o.size.y, o.size.z) if o.HasField("size") else None
        objects.append(KBObject(int(o.id), o.name, tuple(o.categories), pos, size,
                                float(o.confidence)))
    relations = {rel: [(int(p.subject), int(p.object)) for p in getattr(msg, rel.value)]
                 for rel in Relation}
    try:
        kb = KnowledgeBase.create(objects, relations)
    except KBError as err:
        raise KBMessageError(f"the /kb message is not a valid knowledge base: {err}") from err
    return kb, from_timestamp(msg.timestamp)
