"""WEG-style examples generated from knowledge bases and their ground truth.

For each scene (a :class:`~pipeline.kb.KnowledgeBase`) the generator picks, for every
object, a few descriptions that denote it (preferring ones that identify it alone),
writes each as English sentences from varied templates and paraphrases, and records the
gold logical form and the gold grounding.

A description is a typed value (:class:`Description`: a head noun and spatial
constraints whose landmarks are descriptions again). Its logical form is built from it
(:func:`description_lf`), and its grounding is computed twice: by evaluating that logical
form on the KB with :func:`pipeline.grounding.ground` (the gold grounding), and by an
independent set computation on the description (:func:`denotation`); the generator
refuses to emit an example on which the two disagree. The grounding is therefore correct
by construction.

Sentences come from template *families* (the clause structure: ``bare``, ``reduced``,
``relative-which``, ``relative-that``, ``relative-verb``, ``inform``, ``query``), with
request frames ("I want", "bring me", "could you get me", ...), several English forms of
each relation, determiners, plurals, capitalisation and punctuation chosen at random.
Every choice is recorded in the example's ``tags`` (``family=...``, ``frame=...``,
``rel=...``, ``shape=...``, ``head=...``, ``number=...``) so that training can hold out
whole families or phrasings (:attr:`GeneratorConfig.holdout`). The generator is
deterministic: the same KBs, configuration and seed give the same examples.
"""

from __future__ import annotations

import fnmatch
import random
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from types import MappingProxyType

from annotate.dataset import Example
from annotate.errors import AnnotateError
from annotate.phrasings import (
    CONSTRUCT_FAMILIES,
    DEFAULT_HOLDOUT,
    FAMILIES,
    FRAMES,
    NOUN_SYNONYMS,
    NP_FAMILIES,
    RELATION_PHRASES,
    VERBS,
    Family,
    article,
    plural_form,
)
from pipeline.kb import KnowledgeBase, Relation
from pipeline.language import (
    Exists,
    Lambda,
    Pred,
    Term,
    UserAct,
    Var,
    conj,
    format_lf,
    predicate_name,
)

__all__ = [
    "CONSTRUCT_FAMILIES",
    "DEFAULT_HOLDOUT",
    "FAMILIES",
    "FRAMES",
    "GENERATOR_ID",
    "NOUN_SYNONYMS",
    "RELATION_PHRASES",
    "Constraint",
    "Description",
    "Family",
    "GeneratorConfig",
    "GeneratorError",
    "GroundInKB",
    "Noun",
    "Shape",
    "denotation",
    "description_lf",
    "generate_examples",
    "generate_scene_examples",
]

GENERATOR_ID = "kejia.weg-templates/1"
"""The ``annotator`` of generated examples (``generator:`` + this)."""


class GeneratorError(AnnotateError):
    """The generator was misconfigured or its two grounding computations disagree."""


# ---------------------------------------------------------------------- descriptions
class Shape(StrEnum):
    """The shape of a description (tag ``shape=``)."""

    BARE = "bare"  # a head noun alone: "the drinks"
    ONE = "one"  # one relation: "the drink to the left of a food"
    CONJ = "conj"  # several relations: "the water right of a snack and in front of a drink"
    NESTED = "nested"  # a landmark with its own relation


@dataclass(frozen=True, slots=True)
class Noun:
    """A head noun: a KB category (``drink``), ``object`` (every object) or an object name."""

    word: str
    is_name: bool = False

    @property
    def predicate(self) -> str:
        return predicate_name(self.word)

    @property
    def text(self) -> str:
        """The noun as written in a sentence (``soft_drink`` -> ``soft drink``)."""
        return " ".join(self.word.replace("_", " ").split())


@dataclass(frozen=True, slots=True)
class Constraint:
    """``relation(x, y)`` for some ``y`` that the ``landmark`` description denotes."""

    relation: Relation
    landmark: Description


@dataclass(frozen=True, slots=True)
class Description:
    """A head noun and conjoined spatial constraints: "the drink left of a food"."""

    head: Noun
    constraints: tuple[Constraint, ...] = ()

    @property
    def shape(self) -> Shape:
        """:class:`Shape`: bare, one relation, conjoined relations or nested."""
        if not self.constraints:
            return Shape.BARE
        if any(c.landmark.constraints for c in self.constraints):
            return Shape.NESTED
        return Shape.ONE if len(self.constraints) == 1 else Shape.CONJ

    def relations(self) -> Iterator[Relation]:
        for c in self.constraints:
            yield c.relation
            yield from c.landmark.relations()


_OBJECT_WORDS = ("object", "thing")


def _extension(noun: Noun, kb: KnowledgeBase) -> frozenset[int]:
    if noun.is_name:
        return frozenset(o.id for o in kb.objects if predicate_name(o.name) == noun.predicate)
    return kb.with_category(noun.word)


def denotation(description: Description, kb: KnowledgeBase) -> frozenset[int]:
    """The objects ``description`` denotes in ``kb``, by set operations on the KB."""
    out = set(_extension(description.head, kb))
    for c in description.constraints:
        landmarks = denotation(c.landmark, kb)
        out &= {x for x, y in kb.pairs(c.relation) if y in landmarks}
    return frozenset(out)


def description_lf(description: Description) -> Term:
    """The logical form: ``lambda x. exists y. drink(x) & left_rel(x, y) & food(y)``."""
    names = iter(_VAR_NAMES)
    binders: list[str] = []

    def atoms(d: Description, var: str) -> list[Term]:
        out: list[Term] = [Pred(d.head.predicate, (Var(var),))]
        for c in d.constraints:
            other = next(names)
            binders.append(other)
            out.append(Pred(c.relation.predicate, (Var(var), Var(other))))
            out.extend(atoms(c.landmark, other))
        return out

    top = next(names)
    body: Term = conj(atoms(description, top))
    for var in reversed(binders):
        body = Exists(var, body)
    return Lambda(top, body)


_VAR_NAMES = ("x", "y", "z", "w", "v", "u", *(f"x{i}" for i in range(6, 64)))



# ---------------------------------------------------------------------- configuration
@dataclass(frozen=True, slots=True)
class GeneratorConfig:
    """What and how much to generate.

    ``descriptions_per_object``: descriptions picked per object of a scene;
    ``paraphrases``: sentences written per description (distinct templates);
    ``shapes``: relative weights of description shapes (``bare``, ``one``, ``conj``,
    ``nested``; weight 0 turns a shape off); ``unique_bias``: probability of preferring a
    description that identifies the object alone; ``synonym_rate``: probability of
    writing a category with one of its :data:`NOUN_SYNONYMS`; ``families``: the template families in
    use; ``holdout``: ``fnmatch`` patterns over tags whose examples get split ``test``
    (all others ``train``), ``None`` for no split; ``constructs``: the families of
    constructs beyond the paper to generate too (:data:`CONSTRUCT_FAMILIES`:
    negation, superlatives, between, gaps, counting, ...; default none), at most
    ``per_construct`` examples of each per scene (:mod:`annotate.generate_constructs`).
    """

    descriptions_per_object: int = 3
    paraphrases: int = 2
    shapes: Mapping[str, float] = field(default_factory=lambda: MappingProxyType(
        {Shape.BARE: 1.0, Shape.ONE: 5.0, Shape.CONJ: 1.0, Shape.NESTED: 1.0}))
    unique_bias: float = 0.7
    synonym_rate: float = 0.2
    families: tuple[str, ...] = FAMILIES  # Family values (plain strings are accepted)
    holdout: tuple[str, ...] | None = DEFAULT_HOLDOUT
    annotator: str = f"generator:{GENERATOR_ID}"
    constructs: tuple[str, ...] = ()
    per_construct: int = 2

    def __post_init__(self) -> None:
        if self.descriptions_per_object < 1 or self.paraphrases < 1:
            raise GeneratorError("descriptions_per_object and paraphrases must be at least 1")
        if not 0.0 <= self.synonym_rate <= 1.0 or not 0.0 <= self.unique_bias <= 1.0:
            raise GeneratorError("synonym_rate and unique_bias must be in [0, 1]")
        unknown = sorted(set(self.shapes) - set(Shape))
        if unknown:
            raise GeneratorError(f"unknown description shape(s) {unknown} (known: "
                                 f"{', '.join(Shape)})")
        if any(w < 0 for w in self.shapes.values()) or not any(self.shapes.values()):
            raise GeneratorError("shape weights must be >= 0 and not all 0")
        bad = sorted(set(self.families) - set(FAMILIES))
        if bad or not self.families:
            raise GeneratorError(f"unknown template families {bad} (known: {list(FAMILIES)})")
        bad = sorted(set(self.constructs) - set(CONSTRUCT_FAMILIES))
        if bad or self.per_construct < 1:
            raise GeneratorError(f"unknown construct families {bad} (known: "
                                 f"{list(CONSTRUCT_FAMILIES)}) or per_construct < 1")


GroundInKB = Callable[[Term, KnowledgeBase], frozenset[int]]
"""A logical form and a KB to the ids it denotes (:func:`pipeline.grounding.ground`)."""


def _default_grounder() -> GroundInKB:
    from pipeline.grounding import ground

    return ground


# ---------------------------------------------------------------------- choosing descriptions
class _Scene:
    """Pre-computed extensions of a KB, for fast candidate enumeration."""

    def __init__(self, kb: KnowledgeBase) -> None:
        self.kb = kb
        cats = sorted(kb.categories)
        names = sorted({o.name for o in kb.objects})
        self.nouns: list[Noun] = [Noun(c) for c in cats] + [Noun(n, True) for n in names]
        self.object_noun = Noun("object")
        self.ext: dict[Noun, frozenset[int]] = {
            n: _extension(n, kb) for n in [*self.nouns, self.object_noun]}
        self.rel_to: dict[tuple[Relation, Noun], frozenset[int]] = {}
        for rel in Relation:
            pairs = kb.pairs(rel)
            for n in self.nouns:
                members = self.ext[n]
                self.rel_to[rel, n] = frozenset(x for x, y in pairs if y in members)
        # one-constraint descriptions by the objects they denote
        self.one: dict[int, list[tuple[Description, frozenset[int]]]] = {i: [] for i in kb.ids}
        for head in [*self.nouns, self.object_noun]:
            for rel in Relation:
                for lm in self.nouns:
                    if lm.is_name and lm == head:
                        continue
                    den = self.ext[head] & self.rel_to[rel, lm]
                    if not den:
                        continue
                    d = Description(head, (Constraint(rel, Description(lm)),))
                    for i in den:
                        self.one[i].append((d, den))

    def heads_of(self, object_id: int) -> list[Noun]:
        return [n for n in self.nouns if object_id in self.ext[n]]


def _pick(rng: random.Random, items: Sequence[tuple[Description, frozenset[int]]],
          object_id: int, unique_bias: float) -> Description | None:
    if not items:
        return None
    unique = [d for d, den in items if den == {object_id}]
    if unique and rng.random() < unique_bias:
        return rng.choice(unique)
    return rng.choice(items)[0]


def _choose(scene: _Scene, object_id: int, shape: str, rng: random.Random,
            unique_bias: float) -> Description | None:
    if shape == Shape.BARE:
        heads = scene.heads_of(object_id)
        return Description(rng.choice(heads)) if heads else None
    if shape == Shape.ONE:
        return _pick(rng, scene.one[object_id], object_id, unique_bias)
    if shape == Shape.CONJ:
        items = [(d, den) for d, den in scene.one[object_id] if d.head != scene.object_noun]
        if not items:
            return None
        first = _pick(rng, items, object_id, 0.0)
        assert first is not None
        others = [d for d, _ in items if d.head == first.head and d != first
                  and d.constraints[0].relation != first.constraints[0].relation]
        if not others:
            return None
        second = rng.choice(others)
        return Description(first.head, (*first.constraints, *second.constraints))
    # nested: object_id REL (a landmark described by a one-constraint description)
    heads = scene.heads_of(object_id)
    options: list[tuple[Relation, Description]] = []
    for rel in Relation:
        landmarks = scene.kb.related(object_id, rel)
        for y in sorted(landmarks):
            options.extend((rel, d) for d, _ in scene.one[y] if d.head != scene.object_noun)
    if not options or not heads:
        return None
    rel, landmark = rng.choice(options)
    return Description(rng.choice(heads), (Constraint(rel, landmark),))


# ---------------------------------------------------------------------- realisation
@dataclass(slots=True)
class _Words:
    """The choices of one realisation, collected as tags."""

    rng: random.Random
    synonym_rate: float = 0.0
    tags: list[str] = field(default_factory=list)

    def noun(self, noun: Noun, plural: bool) -> str:
        """The noun as written, sometimes a synonym (tagged ``noun=<synonym>``)."""
        if not noun.is_name:
            options = NOUN_SYNONYMS.get(noun.word, ())
            if options and self.rng.random() < self.synonym_rate:
                one, many = self.rng.choice(options)
                self.tags.append(f"noun={one.replace(' ', '-')}")
                return many if plural else one
        return plural_form(noun.text) if plural else noun.text

    def choose(self, items: Sequence[tuple[str, str]], key: str) -> str:
        tag, text = self.rng.choice(list(items))
        self.tags.append(f"{key}={tag}")
        return text


def _noun_phrase(noun: Noun, plural: bool, w: _Words, landmark: bool) -> str:
    if noun.is_name:
        return f"the {noun.text}"
    word = w.noun(noun, plural)
    if plural:
        dets: list[tuple[str, str]] = [("the", "the"), ("bare", "")]
        if not landmark:
            dets.append(("all-the", "all the"))
        det = w.choose(dets, "det")
        return f"{det} {word}".strip()
    det = w.choose([("the", "the"), ("a", article(word))], "det")
    return f"{det} {word}"


def _modifiers(d: Description, w: _Words) -> str:
    parts = []
    for c in d.constraints:
        rel = w.choose(RELATION_PHRASES[c.relation], "rel")
        parts.append(f"{rel} {_landmark(c.landmark, w)}")
    return " and ".join(parts)


def _landmark(d: Description, w: _Words) -> str:
    np = _noun_phrase(d.head, False, w, landmark=True)
    if not d.constraints:
        return np
    rel = w.choose([("which", "which is"), ("that", "that is")], "nested-rel")
    return f"{np} {rel} {_modifiers(d, w)}"


def _realise(d: Description, family: Family, plural: bool, w: _Words
             ) -> tuple[str, UserAct]:
    """Sentence text and dialogue act for ``d`` in ``family``."""
    be = "are" if plural else "is"
    if family is Family.BARE:
        np = _noun_phrase(d.head, plural, w, landmark=False)
        return w.choose(FRAMES, "frame").format(np=np), UserAct.REQUEST
    if family is Family.INFORM:
        return f"the {w.noun(d.head, plural)} {be} {_modifiers(d, w)}", UserAct.INFORM
    if family is Family.QUERY:
        if d.head.word in _OBJECT_WORDS and not plural:
            return f"what is {_modifiers(d, w)}", UserAct.QUERY
        head = w.noun(d.head, plural)
        form = w.choose([("which", "which {h} {be}"), ("tell-me", "tell me which {h} {be}")],
                        "query")
        return f"{form.format(h=head, be=be)} {_modifiers(d, w)}", UserAct.QUERY
    np = _noun_phrase(d.head, plural, w, landmark=False)
    if family is Family.REDUCED:
        clause = f"{np} {_modifiers(d, w)}"
    elif family in (Family.RELATIVE_WHICH, Family.RELATIVE_THAT):
        clause = f"{np} {family.removeprefix('relative-')} {be} {_modifiers(d, w)}"
    else:  # relative-verb
        verb = w.rng.choice(VERBS)
        w.tags.append(f"verb={verb[0]}")
        clause = f"{np} {verb[2] if plural else verb[1]} {_modifiers(d, w)}"
    return w.choose(FRAMES, "frame").format(np=clause), UserAct.REQUEST


def _surface(text: str, act: UserAct, w: _Words) -> str:
    if act is UserAct.REQUEST and "please" not in text and w.rng.random() < 0.15:
        text = f"{text}, please"
    if w.rng.random() < 0.5:
        text = text[:1].upper() + text[1:]
    end = {UserAct.QUERY: ("?", "?", ""), UserAct.INFORM: (".", "")}.get(act, (".", "", "", "!"))
    return text + w.rng.choice(end)


def _families_for(d: Description, allowed: Sequence[str]) -> list[Family]:
    if d.shape is Shape.BARE:
        fams = [Family.BARE]
    else:
        fams = [*NP_FAMILIES, Family.INFORM]
        if not d.head.is_name:  # "which porridge is ..." is not English
            fams.append(Family.QUERY)
    return [f for f in fams if f in allowed]


def _split(tags: Sequence[str], holdout: tuple[str, ...] | None) -> str | None:
    if holdout is None:
        return None
    held = any(fnmatch.fnmatchcase(t, p) for t in tags for p in holdout)
    return "test" if held else "train"


# ---------------------------------------------------------------------- entry points
def generate_scene_examples(kb: KnowledgeBase, scene_id: str, seed: int = 0,
                            config: GeneratorConfig | None = None,
                            grounder: GroundInKB | None = None,
                            inline_kb: bool = True) -> list[Example]:
    """Examples for one scene; deterministic in ``(kb, scene_id, seed, config)``.

    ``grounder`` computes the gold grounding of a logical form (default:
    :func:`pipeline.grounding.ground`); it must agree with :func:`denotation`.
    With ``inline_kb`` false the examples carry no KB (they refer to the scene by id).
    """
    config = config or GeneratorConfig()
    grounder = grounder or _default_grounder()
    rng = random.Random(f"{GENERATOR_ID}/{seed}/{scene_id}")
    scene = _Scene(kb)
    shapes = [s for s, wgt in config.shapes.items() if wgt > 0]
    weights = [config.shapes[s] for s in shapes]
    chosen: list[Description] = []
    seen: set[Description] = set()
    for object_id in kb.ids:
        for _ in range(config.descriptions_per_object):
            for _attempt in range(4):
                shape = rng.choices(shapes, weights)[0]
                d = _choose(scene, object_id, shape, rng, config.unique_bias)
                if d is not None and d not in seen:
                    seen.add(d)
                    chosen.append(d)
                    break

    examples: list[Example] = []
    sentences: set[str] = set()
    for d in chosen:
        lf_term = description_lf(d)
        lf_text = format_lf(lf_term)
        gold = frozenset(grounder(lf_term, kb))
        check = denotation(d, kb)
        if gold != check:
            raise GeneratorError(
                f"scene {scene_id!r}: grounding of {lf_text!r} is {sorted(gold)} but the "
                f"description denotes {sorted(check)}; the grounder and the generator disagree")
        families = _families_for(d, config.families)
        if not families:
            continue
        rng.shuffle(families)
        plural = len(gold) > 1 and not d.head.is_name
        for k in range(config.paraphrases):
            family = families[k % len(families)]
            text = ""
            for _attempt in range(4):  # avoid writing the same sentence twice
                w = _Words(rng, config.synonym_rate)
                pl = plural and rng.random() < 0.5
                text, act = _realise(d, family, pl, w)
                text = _surface(text, act, w)
                if text.lower() not in sentences:
                    break
            if text.lower() in sentences:
                continue
            sentences.add(text.lower())
            tags = [f"family={family}", f"shape={d.shape}",
                    f"head={'name' if d.head.is_name else 'category'}",
                    f"number={'plural' if pl else 'singular'}",
                    *sorted({f"relation={r.value}" for r in d.relations()}),
                    *w.tags]
            tags = list(dict.fromkeys(tags))
            examples.append(Example.create(
                id=f"{scene_id}-{len(examples):04d}", scene_id=scene_id, sentence=text,
                lf=lf_text, grounding=gold, kb=kb if inline_kb else None,
                annotator=config.annotator, split=_split(tags, config.holdout),
                family=family.value,
                template="|".join(t for t in tags if t.split("=")[0] in
                                  ("family", "frame", "rel", "verb", "query", "det", "noun")),
                act=act, tags=tuple(tags)))
    if config.constructs:
        examples.extend(_construct_examples(kb, scene_id, seed, config, inline_kb, sentences,
                                            len(examples)))
    return examples


def _construct_examples(kb: KnowledgeBase, scene_id: str, seed: int, config: GeneratorConfig,
                        inline_kb: bool, sentences: set[str], start: int) -> list[Example]:
    """The examples of :attr:`GeneratorConfig.constructs`, from their own random stream;
    grounded by :func:`pipeline.grounding.ground` and checked against the independent
    computation of :mod:`annotate.generate_constructs`."""
    from annotate.generate_constructs import construct_examples
    from pipeline.grounding import ground
    from pipeline.language import parse_lf

    rng = random.Random(f"{GENERATOR_ID}/constructs/{seed}/{scene_id}")
    out: list[Example] = []
    for text, lf_text, check, act, family, ctags in construct_examples(
            kb, rng, config.constructs, config.per_construct):
        gold = frozenset(ground(parse_lf(lf_text), kb))
        if gold != check:
            raise GeneratorError(
                f"scene {scene_id!r}: grounding of {lf_text!r} is {sorted(gold)} but the "
                f"construct denotes {sorted(check)}; the grounder and the generator disagree")
        if act is UserAct.REQUEST:
            text = _surface(text, act, _Words(rng))
        if text.lower() in sentences:
            continue
        sentences.add(text.lower())
        tags = list(dict.fromkeys([f"family={family}", *ctags]))
        out.append(Example.create(
            id=f"{scene_id}-{start + len(out):04d}", scene_id=scene_id, sentence=text,
            lf=lf_text, grounding=gold, kb=kb if inline_kb else None,
            annotator=config.annotator, split=_split(tags, config.holdout),
            family=family.value, template="|".join(tags), act=act, tags=tuple(tags)))
    return out


def generate_examples(scenes: Iterable[tuple[str, KnowledgeBase]], seed: int = 0,
                      config: GeneratorConfig | None = None,
                      grounder: GroundInKB | None = None,
                      inline_kb: bool = True) -> Iterator[Example]:
    """Examples for every ``(scene_id, kb)``, scene after scene."""
    for scene_id, kb in scenes:
        yield from generate_scene_examples(kb, scene_id, seed, config, grounder, inline_kb)
