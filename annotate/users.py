"""Simulated users of the architecture test: phrasing styles and a noisy speech recogniser.

The paper's architecture test (Sect. 5, Table 5) had three members of the lab talk to the
robot, 10 dialogues each. Here each user is a :class:`UserProfile`:

- a **phrasing style**: the template families (:class:`annotate.phrasings.Family`) of the
  opening request and of the follow-up constraints, the weights of the description shapes
  (:class:`annotate.generate.Shape`), and how often a category is said with a synonym
  ("beverage" for drink). The sentences come from the WEG generator
  (:func:`annotate.generate.generate_scene_examples`) on the scene's ground-truth KB, so
  every sentence carries its gold logical form and grounding: what the user *meant*;
- a **speech recogniser** (:class:`AsrModel`): each word is misheard with probability
  ``word_error_rate``, dropped (a share ``drop_share`` of the errors) or replaced by
  another word of the user's own vocabulary (the words of every sentence the user could
  say in the scene: an in-domain recogniser confuses in-domain words); the recogniser's
  confidence is drawn around ``confidence_mean`` (standard deviation ``confidence_sd``)
  and falls by ``error_penalty`` times the share of misheard words, clipped to [0, 1].

:func:`hear` applies the recogniser with an explicit ``random.Random``; nothing here reads
the clock or global state, so a seed gives the same dialogues.
"""

from __future__ import annotations

import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

from annotate.errors import AnnotateError
from annotate.generate import GeneratorConfig, Shape
from annotate.phrasings import NOUN_SYNONYMS, Family

__all__ = [
    "DEFAULT_USERS",
    "AsrModel",
    "Heard",
    "UserError",
    "UserProfile",
    "hear",
    "synonym_category",
]


class UserError(AnnotateError):
    """A simulated user's profile is out of range (names the field and the limit)."""


@dataclass(frozen=True, slots=True)
class AsrModel:
    """The simulated speech recogniser (see the module docstring); rates are per word,
    confidences in [0, 1]."""

    word_error_rate: float = 0.05
    drop_share: float = 0.3
    confidence_mean: float = 0.85
    confidence_sd: float = 0.08
    error_penalty: float = 1.0

    def __post_init__(self) -> None:
        for name in ("word_error_rate", "drop_share", "confidence_mean"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise UserError(f"asr {name} must be in [0, 1], got {value}")
        if self.confidence_sd < 0 or self.error_penalty < 0:
            raise UserError(f"asr confidence_sd and error_penalty must be >= 0, got "
                            f"{self.confidence_sd} and {self.error_penalty}")


@dataclass(frozen=True, slots=True)
class UserProfile:
    """One simulated user: ``opening`` families start a request, ``narrowing`` families
    add a constraint after the robot asks which one; ``shapes`` weigh the description
    shapes the user thinks of (``(shape, weight)`` pairs); ``synonym_rate`` as in
    :class:`GeneratorConfig`."""

    name: str
    style: str
    opening: tuple[Family, ...]
    narrowing: tuple[Family, ...]
    shapes: tuple[tuple[str, float], ...]
    synonym_rate: float = 0.2
    asr: AsrModel = field(default_factory=AsrModel)

    def __post_init__(self) -> None:
        if not self.opening or not self.narrowing:
            raise UserError(f"user {self.name!r}: opening and narrowing families must not "
                            "be empty")

    def generator_config(self, descriptions_per_object: int = 4,
                         paraphrases: int = 2) -> GeneratorConfig:
        """The WEG generator's configuration for the sentences this user can say."""
        families = tuple(dict.fromkeys((*self.opening, *self.narrowing)))
        return GeneratorConfig(descriptions_per_object=descriptions_per_object,
                               paraphrases=paraphrases, shapes=dict(self.shapes),
                               synonym_rate=self.synonym_rate, families=families,
                               holdout=None, annotator=f"simulated-user:{self.name}")


def _shapes(bare: float, one: float, conj: float, nested: float
            ) -> tuple[tuple[str, float], ...]:
    return ((Shape.BARE, bare), (Shape.ONE, one), (Shape.CONJ, conj), (Shape.NESTED, nested))


DEFAULT_USERS: tuple[UserProfile, ...] = (
    UserProfile("User 1", "incremental: a bare request, then informs (the paper's Table 3)",
                opening=(Family.BARE,), narrowing=(Family.INFORM,),
                shapes=_shapes(2.0, 5.0, 0.5, 0.5), synonym_rate=0.1,
                asr=AsrModel(word_error_rate=0.03, confidence_mean=0.9)),
    UserProfile("User 2", "direct: one request with relations, relative clauses",
                opening=(Family.REDUCED, Family.RELATIVE_WHICH, Family.RELATIVE_THAT),
                narrowing=(Family.REDUCED, Family.RELATIVE_WHICH, Family.INFORM),
                shapes=_shapes(0.5, 5.0, 1.0, 1.0), synonym_rate=0.2,
                asr=AsrModel(word_error_rate=0.05, confidence_mean=0.85)),
    UserProfile("User 3", "questions and verbs: 'which drink is ...?', 'the can standing ...'",
                opening=(Family.QUERY, Family.RELATIVE_VERB, Family.BARE),
                narrowing=(Family.INFORM, Family.RELATIVE_VERB, Family.QUERY),
                shapes=_shapes(1.0, 5.0, 1.0, 1.0), synonym_rate=0.3,
                asr=AsrModel(word_error_rate=0.08, confidence_mean=0.8, confidence_sd=0.1)),
)
"""The three users of ``kejia eval architecture`` / ``kejia eval tables``."""


@dataclass(frozen=True, slots=True)
class Heard:
    """What the recogniser made of a sentence: the text, its confidence, and how many
    words were dropped or replaced."""

    text: str
    confidence: float
    errors: int


def hear(text: str, asr: AsrModel, vocabulary: Sequence[str], rng: random.Random) -> Heard:
    """``text`` as the simulated recogniser hears it (see the module docstring)."""
    words = text.split()
    out: list[str] = []
    errors = 0
    for word in words:
        if rng.random() >= asr.word_error_rate:
            out.append(word)
            continue
        errors += 1
        if rng.random() < asr.drop_share or not vocabulary:
            continue
        others = [v for v in vocabulary if v != word.lower().strip(",.?!")]
        out.append(rng.choice(others) if others else word)
    if not out and words:  # a recogniser returns something
        out, errors = [words[0]], max(errors, len(words) - 1)
    share = errors / len(words) if words else 0.0
    confidence = rng.gauss(asr.confidence_mean, asr.confidence_sd) - asr.error_penalty * share
    return Heard(" ".join(out), min(1.0, max(0.0, confidence)), errors)


_SYNONYM_OF: Mapping[str, str] = MappingProxyType({
    word: category for category, forms in NOUN_SYNONYMS.items()
    for pair in forms for form in pair for word in (form, form.split()[-1])})


def synonym_category(word: str) -> str | None:
    """The KB category a synonym stands for (``beverage`` -> ``drink``), else ``None``."""
    return _SYNONYM_OF.get(word.lower())
