"""Language: logical forms, the CCG lexicon and semantic parser, learning from examples.

The public surface (everything below is importable from ``pipeline.language``):

- logical forms: the terms (:mod:`~pipeline.language.terms`), free variables and
  substitution (:mod:`~pipeline.language.variables`), beta reduction
  (:mod:`~pipeline.language.reduction`), alpha and canonical equality
  (:mod:`~pipeline.language.equality`), types (:mod:`~pipeline.language.lf_types`) and
  the text form (:mod:`~pipeline.language.lf_text`: ``parse_lf``, ``format_lf``);
- words: :func:`tokenize` (:mod:`~pipeline.language.tokens`); content and function
  words, when a reading is complete (:mod:`~pipeline.language.content`);
- the grammar: categories and combinators (:mod:`~pipeline.language.ccg`), the lexicon
  and its text format (:mod:`~pipeline.language.lexicon`);
- parsing: :class:`SemanticParser` and its records (:mod:`~pipeline.language.parser`),
  the user's dialogue act :class:`UserAct` (:mod:`~pipeline.language.acts`), readable
  LF text (:func:`display_lf`, :mod:`~pipeline.language.display`);
- learning: GENLEX and perceptron training, exact-match evaluation
  (:mod:`~pipeline.language.learn`).

Nothing here reads or writes files: models and lexicons come in and go out as text
(``SemanticParser.loads``/``dumps``, ``Lexicon.loads``/``dumps``); the seed lexicon is
the package's own data.
"""

from pipeline.language.acts import UserAct, act_of
from pipeline.language.ccg import Category, format_category, parse_category
from pipeline.language.content import (
    ALWAYS_CONTENT,
    FUNCTION_WORDS,
    WordKind,
    content_words,
    is_content_word,
    word_kind,
)
from pipeline.language.display import display_lf
from pipeline.language.equality import alpha_equal, alpha_normal, canonical, lf_equal
from pipeline.language.errors import (
    LanguageError,
    LexiconError,
    ModelError,
    SentenceTooLongError,
)
from pipeline.language.learn import (
    Evaluation,
    SentenceLF,
    TrainConfig,
    TrainReport,
    evaluate,
    genlex,
    train,
)
from pipeline.language.lexicon import LexEntry, Lexicon, seed_lexicon, seed_lexicon_text
from pipeline.language.lf_text import format_lf, parse_lf
from pipeline.language.lf_types import FnType, Type, binder_types, type_of
from pipeline.language.parser import (
    MODEL_FORMAT,
    ChartStats,
    Derivation,
    Parse,
    ParserConfig,
    ParseResult,
    SemanticParser,
)
from pipeline.language.reduction import beta_reduce
from pipeline.language.terms import (
    And,
    App,
    Const,
    Exists,
    Lambda,
    Pred,
    Term,
    Var,
    children,
    conj,
    predicate_name,
    predicates,
)
from pipeline.language.tokens import tokenize
from pipeline.language.variables import free_vars, substitute

__all__ = [
    "ALWAYS_CONTENT",
    "FUNCTION_WORDS",
    "MODEL_FORMAT",
    "And",
    "App",
    "Category",
    "ChartStats",
    "Const",
    "Derivation",
    "Evaluation",
    "Exists",
    "FnType",
    "Lambda",
    "LanguageError",
    "LexEntry",
    "Lexicon",
    "LexiconError",
    "ModelError",
    "Parse",
    "ParseResult",
    "ParserConfig",
    "Pred",
    "SemanticParser",
    "SentenceLF",
    "SentenceTooLongError",
    "Term",
    "TrainConfig",
    "TrainReport",
    "Type",
    "UserAct",
    "Var",
    "WordKind",
    "act_of",
    "alpha_equal",
    "alpha_normal",
    "beta_reduce",
    "binder_types",
    "canonical",
    "children",
    "conj",
    "content_words",
    "display_lf",
    "evaluate",
    "format_category",
    "format_lf",
    "free_vars",
    "genlex",
    "is_content_word",
    "lf_equal",
    "parse_category",
    "parse_lf",
    "predicate_name",
    "predicates",
    "seed_lexicon",
    "seed_lexicon_text",
    "substitute",
    "tokenize",
    "train",
    "type_of",
    "word_kind",
]
