"""Inputs shared by the sub-commands: knowledge-base files and parser models."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pipeline.kb import KnowledgeBase
    from pipeline.language.parser import SemanticParser

__all__ = ["load_kb", "load_parser"]


def load_kb(path: str | Path) -> KnowledgeBase:
    """The knowledge base in ``path`` (``kejia.kb/1`` JSON); errors name the file."""
    from pipeline.errors import KBError
    from pipeline.kb import KnowledgeBase

    path = Path(path)
    try:
        return KnowledgeBase.loads(path.read_text(encoding="utf-8"))
    except KBError as err:
        raise KBError(f"{path}: {err}") from err


def load_parser(model: str | Path | None) -> SemanticParser:
    """The parser of ``model`` (a trained ``.json`` model or a ``.ccg`` lexicon), or the
    seed-lexicon parser when ``model`` is ``None``."""
    from pipeline.language.parser import SemanticParser

    return SemanticParser.load(model) if model else SemanticParser.default()
