"""Language: logical forms, the CCG lexicon and semantic parser, learning from examples.

The public surface is in the submodules: :mod:`pipeline.language.logic` (terms, text
form, equality), :mod:`pipeline.language.ccg` (categories, combinators),
:mod:`pipeline.language.lexicon` (entries, the lexicon file format),
:mod:`pipeline.language.parser` (``SemanticParser``, ``Parse``) and
:mod:`pipeline.language.learn` (GENLEX induction and perceptron training).
"""

from pipeline.language.errors import LanguageError, LexiconError, ModelError

__all__ = ["LanguageError", "LexiconError", "ModelError"]
