"""Errors of the language stage (logical forms, lexicon, parser, learning)."""

from __future__ import annotations

from pipeline.errors import PipelineError

__all__ = ["LanguageError", "LexiconError", "ModelError", "SentenceTooLongError"]


class LanguageError(PipelineError):
    """Bad logical-form text, an ill-typed term or a malformed CCG category."""


class LexiconError(LanguageError):
    """A lexicon file or entry is malformed (names the line and what is wrong)."""


class ModelError(LanguageError):
    """A parser model file (lexicon + weights) cannot be read or has the wrong format."""


class SentenceTooLongError(LanguageError):
    """A sentence beyond the parser's bounds (characters or known words): it is rejected,
    never cut (names the length and the limit)."""
