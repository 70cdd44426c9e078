"""Tokenising: the lowercase words of a sentence, in any script.

A word is a maximal run of letters, digits and combining marks (Unicode categories
``L*``, ``N*`` and ``M*``), so that "drínk" (precomposed or with a combining accent),
"Müller", "牛奶" and "हिन्दी" are one word each; everything else (spaces, punctuation,
symbols, control characters) separates words. Words joined by a hyphen are split
("ice-tea" -> "ice", "tea"). Text is NFKC-normalised and lowercased first and English
contractions are expanded ("I'd" -> "i would", "don't" -> "do not").
"""

from __future__ import annotations

import re
import unicodedata

__all__ = ["MAX_TOKEN_CHARS", "tokenize"]

MAX_TOKEN_CHARS = 40
"""Words longer than this are cut to this many characters."""

_CONTRACTIONS = (
    (r"\bi'd\b", "i would"), (r"\bi'm\b", "i am"), (r"\bi'll\b", "i will"),
    (r"\bwhat's\b", "what is"), (r"\bthat's\b", "that is"), (r"\bit's\b", "it is"),
    (r"\bthere's\b", "there is"), (r"\bwhere's\b", "where is"), (r"\bwho's\b", "who is"),
    (r"\bhere's\b", "here is"), (r"\blet's\b", "let us"), (r"n't\b", " not"),
    (r"'re\b", " are"), (r"'ve\b", " have"), (r"'ll\b", " will"), (r"'d\b", " would"),
    (r"'s\b", " is"),
)
_CONTRACTION_RES = tuple((re.compile(p), r) for p, r in _CONTRACTIONS)
_WORD_CATEGORIES = ("L", "N", "M")


def _is_word_char(ch: str) -> bool:
    return unicodedata.category(ch)[0] in _WORD_CATEGORIES


def tokenize(text: str, limit: int | None = None) -> list[str]:
    """Lowercase words of ``text``; contractions expanded, punctuation and symbols dropped.

    ``limit`` bounds the characters examined, so that any input is tokenised in time
    linear in ``limit``. Words longer than :data:`MAX_TOKEN_CHARS` are cut.
    """
    if limit is not None:
        text = text[:limit]
    text = unicodedata.normalize("NFKC", text).lower()
    text = text.replace("\u2019", "'").replace("`", "'")
    for pat, rep in _CONTRACTION_RES:
        text = pat.sub(rep, text)
    out: list[str] = []
    word: list[str] = []
    for ch in text:
        if _is_word_char(ch):
            word.append(ch)
            continue
        if word:
            out.append("".join(word)[:MAX_TOKEN_CHARS])
            word.clear()
    if word:
        out.append("".join(word)[:MAX_TOKEN_CHARS])
    return out
