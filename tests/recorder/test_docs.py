"""docs/log-format.md and docs/knowledge-base.md agree with the code."""

from __future__ import annotations

import json
import re
from pathlib import Path

from pipeline.kb import KnowledgeBase
from recorder.topics import TOPICS

DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_log_format_lists_every_topic_with_its_schemas() -> None:
    text = (DOCS / "log-format.md").read_text()
    rows = {m.group(1): m.group(0) for m in re.finditer(r"^\| `(/[^`]+)` \|.*$", text, re.M)}
    assert set(rows) == set(TOPICS)
    for name, spec in TOPICS.items():
        assert f"`{spec.schema}`" in rows[name], name
        if spec.compressed_schema:
            assert f"`{spec.compressed_schema}`" in rows[name], name
        if spec.frame_id:
            assert f"`{spec.frame_id}`" in rows[name], name


def test_log_format_documents_every_project_message() -> None:
    text = (DOCS / "log-format.md").read_text()
    protos = sorted((DOCS.parent / "recorder" / "proto" / "kejia").glob("*.proto"))
    for proto in protos:
        for message in re.findall(r"^message (\w+)", proto.read_text(), re.M):
            assert f"kejia.{message}" in text, message


def test_knowledge_base_example_is_the_table1_file(table1_kb: KnowledgeBase,
                                                   table1_kb_path: Path) -> None:
    text = (DOCS / "knowledge-base.md").read_text()
    block = re.search(r"Object 2 in the file:\n\n```json\n(.*?)```", text, re.S)
    assert block is not None
    entry = json.loads(block.group(1))
    assert entry == json.loads(table1_kb_path.read_text())["objects"][1]
    for o in table1_kb.objects:
        assert re.search(rf"^\| {o.id} \| {o.name} \| {', '.join(o.categories)} \|", text,
                         re.M), o.name
