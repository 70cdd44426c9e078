"""Inputs shared by the sub-commands: knowledge-base files and parser models."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pipeline.kb import KnowledgeBase
    from pipeline.language import SemanticParser

__all__ = ["load_kb", "load_parser", "save_parser"]


def load_kb(path: str | Path) -> KnowledgeBase:
    """The knowledge base in ``path`` (``kejia.kb/1`` JSON); errors are one line naming the
    file: a missing or unreadable file, an MCAP recording or other binary, a file over the
    size limit, and every error of the strict reader (:mod:`pipeline.kb_format`)."""
    from pipeline.errors import KBError
    from pipeline.kb import KnowledgeBase
    from pipeline.kb_format import MAX_KB_CHARS
    from recorder.mcapfile import MAGIC

    path = Path(path)
    limit = 4 * MAX_KB_CHARS  # UTF-8 takes at most 4 bytes a character
    try:
        with path.open("rb") as f:
            data = f.read(limit + 1)
    except OSError as err:
        raise KBError(f"cannot read knowledge base {path}: {err.strerror or err}") from err
    if data.startswith(MAGIC[:5]):
        raise KBError(f"{path}: an MCAP recording, not a knowledge base (kejia.kb/1 JSON); "
                      "a recording's KB is derived by `kejia demo` / the replay")
    if len(data) > limit:
        raise KBError(f"{path}: larger than a knowledge base may be ({limit // 2**20} MiB)")
    try:
        return KnowledgeBase.loads(data)
    except KBError as err:
        raise KBError(f"{path}: {err}") from err


def load_parser(model: str | Path | None) -> SemanticParser:
    """The parser of ``model`` (a trained ``.json`` model or a ``.ccg`` lexicon), or the
    seed-lexicon parser when ``model`` is ``None``; errors name the file."""
    from pipeline.language import Lexicon, ModelError, SemanticParser

    if not model:
        return SemanticParser.default()
    path = Path(model)
    what = "lexicon" if path.suffix == ".ccg" else "parser model"
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ModelError(f"cannot read {what} {path}: not UTF-8 text ({err.reason})") from err
    except OSError as err:
        raise ModelError(f"cannot read {what} {path}: {err.strerror or err}") from err
    if path.suffix == ".ccg":
        return SemanticParser(Lexicon.loads(text, source=path.stem, name=str(path)))
    return SemanticParser.loads(text, name=str(path))


def save_parser(parser: SemanticParser, path: str | Path) -> None:
    """Write ``parser`` as a model file (``kejia.parser/1`` JSON); a failure leaves an
    existing file as it was."""
    from recorder.atomic import atomic_output

    with atomic_output(path) as out:
        out.write(parser.dumps().encode("utf-8"))
