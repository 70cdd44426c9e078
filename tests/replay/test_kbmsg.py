"""KnowledgeBase <-> kejia.KnowledgeBase message: lossless, through a file too."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.kb import KBObject, KnowledgeBase, Relation
from recorder.logformat import parse_message
from recorder.topics import KB
from recorder.writer import FixedLatency, Recorder, RecorderOptions
from replay.kbmsg import KBMessageError, kb_from_message, kb_to_message

NS = 1_700_000_000_123_456_789


def test_table1_round_trips_through_a_recording(table1_kb: KnowledgeBase,
                                                tmp_path: Path) -> None:
    path = tmp_path / "kb.mcap"
    with Recorder(path, options=RecorderOptions(clock=FixedLatency())) as rec:
        rec.write(KB, kb_to_message(table1_kb, NS), capture_ns=NS)
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        (schema, channel, message), = make_reader(f).iter_messages()
    assert channel.topic == KB and schema.name == "kejia.KnowledgeBase"
    kb, stamp = kb_from_message(parse_message(schema.name, message.data))
    assert kb == table1_kb and stamp == NS
    assert kb.related(3, Relation.BELOW) == {2}


def test_geometry_presence_is_kept() -> None:
    kb = KnowledgeBase.create([
        KBObject(1, "water", ("drink", "bottle"), (0.8, 0.1, 0.85), (0.07, 0.07, 0.2), 0.9),
        KBObject(2, "pretz", ("snack", "box")),
    ], {Relation.LEFT: [(1, 2)]})
    back, _ = kb_from_message(kb_to_message(kb))
    assert back == kb
    assert back.object(2).position is None and back.object(1).size == (0.07, 0.07, 0.2)


def test_an_invalid_message_is_reported() -> None:
    kb = KnowledgeBase.create([KBObject(1, "a", ("x",))])
    msg = kb_to_message(kb)
    msg.left.add(subject=1, object=9)
    with pytest.raises(KBMessageError, match="unknown object 9"):
        kb_from_message(msg)


_names = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12)


@st.composite
def knowledge_bases(draw: st.DrawFn) -> KnowledgeBase:
    ids = draw(st.lists(st.integers(-5, 10**12), min_size=0, max_size=6, unique=True))
    floats = st.floats(-10, 10, allow_nan=False)
    objects = []
    for i in ids:
        geometry = draw(st.booleans())
        pos = (draw(floats), draw(floats), draw(floats)) if geometry else None
        size = (draw(floats), draw(floats), draw(floats)) if geometry else None
        objects.append(KBObject(i, draw(_names), tuple(draw(st.lists(_names, max_size=3))),
                                pos, size, draw(st.floats(0, 1))))
    rels: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
    for a in ids:
        for b in ids:
            if a < b:
                choice = draw(st.sampled_from([None, *Relation]))
                if choice is not None:
                    rels[choice].append((a, b))
    return KnowledgeBase.create(objects, rels)


@settings(max_examples=60, deadline=None)
@given(knowledge_bases(), st.integers(0, 2**62))
def test_any_knowledge_base_round_trips(kb: KnowledgeBase, stamp: int) -> None:
    msg = kb_to_message(kb, stamp)
    again = type(msg)()
    again.ParseFromString(msg.SerializeToString())
    assert kb_from_message(again) == (kb, stamp)
