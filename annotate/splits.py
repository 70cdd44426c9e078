"""Honest train/test splits of a WEG dataset, and a checker that rejects leaky ones.

Two guarantees, made together by :func:`make_split` and verified by :func:`check_split`
(which :func:`make_split` runs before returning, so that a split that does not hold what
it claims is never written):

- **by scene**: no scene has an example in both parts, and no logical form either
  (canonical LF equality, :func:`pipeline.language.canonical`): a test example whose
  LF occurs in training is dropped from the test part (counted in ``dropped_lf``);
- **by phrase family**: the examples of the held-out families (tag patterns such as
  ``rel=underneath`` or ``family=relative-verb``, ``fnmatch`` over an example's tags)
  are test only. A held-out family counts as **unseen** only if none of its words occurs
  in the seed lexicon or in a training sentence; since the entries a family needs
  contain its words, none of them is then in the seed or learnable from training. Its
  words are the words of its phrasing (:data:`annotate.phrasings.RELATION_PHRASES`,
  ``FRAMES``, ``VERBS``, ``NOUN_SYNONYMS``) that no other phrasing in use shares; a
  training example that would leak one of them goes to neither part (``dropped_leak``).
  Held-out families with a word the seed knows are only ``held_out`` (a new combination
  of known words), and the split says which is which.

The split and its guarantees are written into every example (``split`` and the tag
``splitting=<name>``) and into a manifest (:class:`SplitManifest`, ``kejia.split/1``),
which a dataset carries beside it (``<dataset>.split.json``).
"""

from __future__ import annotations

import fnmatch
import hashlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from annotate.dataset import Example
from annotate.errors import AnnotateError
from annotate.phrasings import FRAMES, NOUN_SYNONYMS, RELATION_PHRASES, VERBS
from pipeline.language import Lexicon, canonical, format_lf, parse_lf, tokenize

__all__ = [
    "SPLIT_FORMAT",
    "SplitError",
    "SplitLeakError",
    "SplitManifest",
    "check_split",
    "family_words",
    "make_split",
    "manifest_path",
    "write_split",
]

SPLIT_FORMAT = "kejia.split/1"


class SplitError(AnnotateError):
    """A split cannot be made as asked (no scene left for a part, unknown family)."""


class SplitLeakError(SplitError):
    """A split does not hold its guarantee: a scene, a logical form or an unseen family's
    word is in both parts (the message names the example and what leaks)."""


@dataclass(frozen=True, slots=True)
class SplitManifest:
    """What a split is and what it guarantees (the JSON form ``kejia.split/1``)."""

    name: str
    seed: int
    test_scenes: tuple[str, ...]
    train_scenes: tuple[str, ...]
    held_out: tuple[str, ...]  # tag patterns whose examples are test only
    unseen: tuple[str, ...]  # the held-out families none of whose words is seen
    unseen_words: tuple[tuple[str, tuple[str, ...]], ...]  # (family, its words)
    train: int
    test: int
    dropped_lf: int  # test examples dropped: their LF is in training
    dropped_leak: int  # training examples dropped: they hold an unseen family's word
    guarantees: tuple[str, ...] = ("scene-disjoint", "lf-disjoint", "unseen-words")

    def to_json_dict(self) -> dict[str, Any]:
        return {"format": SPLIT_FORMAT, "name": self.name, "seed": self.seed,
                "guarantees": list(self.guarantees),
                "test_scenes": list(self.test_scenes), "train_scenes": list(self.train_scenes),
                "held_out": list(self.held_out), "unseen": list(self.unseen),
                "unseen_words": {f: list(w) for f, w in self.unseen_words},
                "train": self.train, "test": self.test, "dropped_lf": self.dropped_lf,
                "dropped_leak": self.dropped_leak}


# the phrasings a clause-structure family is written with
_MEMBERS: Mapping[str, tuple[str, ...]] = {"family=relative-verb": ("verb=*",)}


def _phrasing_texts() -> dict[str, str]:
    """Tag -> the phrasing's text, for every phrasing of the generator."""
    out: dict[str, str] = {}
    for phrases in RELATION_PHRASES.values():
        out.update({f"rel={t}": text for t, text in phrases})
    out.update({f"frame={t}": text.replace("{np}", "") for t, text in FRAMES})
    pronouns = {"which", "that"}
    verbs = {tag: " ".join(w for w in f"{one} {many}".split() if w not in pronouns)
             for tag, one, many in VERBS}
    out.update({f"verb={tag}": text for tag, text in verbs.items()})
    for options in NOUN_SYNONYMS.values():
        out.update({f"noun={one.replace(' ', '-')}": f"{one} {many}" for one, many in options})
    return out


def family_words(pattern: str, others: Iterable[str] = ()) -> tuple[str, ...]:
    """The words of the phrasings whose tag matches ``pattern`` that no phrasing of
    ``others`` (tag patterns of the phrasings also in use) shares; ``()`` for a family
    without a phrasing of its own (a clause structure such as ``family=inform``)."""
    texts = _phrasing_texts()
    mine = {t for t in texts if fnmatch.fnmatchcase(t, pattern)
            or any(fnmatch.fnmatchcase(t, m) for m in _MEMBERS.get(pattern, ()))}
    words = {w for t in mine for w in tokenize(texts[t])}
    other = {w for t, text in texts.items() if t not in mine
             and not any(fnmatch.fnmatchcase(t, p) for p in others)
             for w in tokenize(text)}
    return tuple(sorted(words - other))


def _scene_rank(scene: str, seed: int) -> str:
    return hashlib.sha256(f"{seed}/{scene}".encode()).hexdigest()


def _matches(ex: Example, patterns: Iterable[str]) -> bool:
    return any(fnmatch.fnmatchcase(t, p) for t in ex.tags for p in patterns)


def make_split(examples: Sequence[Example], seed_lexicon: Lexicon, *,
               test_fraction: float = 0.3, held_out: Sequence[str] = (), seed: int = 0,
               name: str = "scene-family") -> tuple[list[Example], SplitManifest]:
    """Split ``examples`` by scene and by the ``held_out`` families; return the kept
    examples (``split`` set, tag ``splitting=<name>``) and the manifest, after
    :func:`check_split` has verified it against ``seed_lexicon``.

    ``test_fraction`` of the scenes (at least one, and at least one left for training;
    chosen by a hash of ``seed`` and the scene id) are test scenes. Raises
    :class:`SplitError` with fewer than two scenes.
    """
    if not 0.0 < test_fraction < 1.0:
        raise SplitError(f"test_fraction must be in (0, 1), got {test_fraction}")
    scenes = sorted({ex.scene_id for ex in examples}, key=lambda s: _scene_rank(s, seed))
    if len(scenes) < 2:
        raise SplitError(f"a scene split needs at least 2 scenes, the dataset has "
                         f"{len(scenes)}")
    n_test = min(len(scenes) - 1, max(1, round(test_fraction * len(scenes))))
    test_scenes = frozenset(scenes[:n_test])
    unseen: dict[str, tuple[str, ...]] = {}
    for pattern in held_out:
        words = family_words(pattern, [p for p in held_out if p != pattern])
        if words and not any(seed_lexicon.known_word(w) for w in words):
            unseen[pattern] = words
    banned = {w for ws in unseen.values() for w in ws}
    train_part: list[Example] = []
    test_cands: list[Example] = []
    dropped_leak = 0
    for ex in examples:
        if ex.scene_id in test_scenes:
            test_cands.append(ex)
        elif _matches(ex, held_out):
            continue  # a held-out family in a training scene: neither part
        elif banned & set(tokenize(ex.sentence)):
            dropped_leak += 1
        else:
            train_part.append(ex)
    train_lfs = {format_lf(canonical(parse_lf(ex.lf))) for ex in train_part}
    test_part = [ex for ex in test_cands
                 if format_lf(canonical(parse_lf(ex.lf))) not in train_lfs]
    tag = f"splitting={name}"
    out = [replace(ex, split="train", tags=(*ex.tags, tag)) for ex in train_part]
    out += [replace(ex, split="test", tags=(*ex.tags, tag)) for ex in test_part]
    manifest = SplitManifest(
        name=name, seed=seed, test_scenes=tuple(sorted(test_scenes)),
        train_scenes=tuple(sorted(set(scenes) - test_scenes)), held_out=tuple(held_out),
        unseen=tuple(unseen), unseen_words=tuple(unseen.items()), train=len(train_part),
        test=len(test_part), dropped_lf=len(test_cands) - len(test_part),
        dropped_leak=dropped_leak)
    check_split(out, manifest, seed_lexicon)
    return out, manifest


def check_split(examples: Iterable[Example], manifest: SplitManifest | Mapping[str, Any],
                seed_lexicon: Lexicon) -> None:
    """Raise :class:`SplitLeakError` unless the examples hold the manifest's guarantees:
    no scene and no logical form in both parts, every test scene of the manifest's in
    test only, the held-out families in test only, and no word of an unseen family in a
    training sentence or in ``seed_lexicon``."""
    data = manifest.to_json_dict() if isinstance(manifest, SplitManifest) else manifest
    unseen_words: Mapping[str, Sequence[str]] = data.get("unseen_words", {})
    held = tuple(data.get("held_out", ()))
    test_scenes = set(data.get("test_scenes", ()))
    train_scene: dict[str, str] = {}
    train_lf: dict[str, str] = {}
    tests: list[Example] = []
    for ex in examples:
        if ex.split == "train":
            train_scene.setdefault(ex.scene_id, ex.id)
            train_lf.setdefault(format_lf(canonical(parse_lf(ex.lf))), ex.id)
            if ex.scene_id in test_scenes:
                raise SplitLeakError(f"training example {ex.id!r} is of test scene "
                                     f"{ex.scene_id!r}")
            if _matches(ex, held):
                raise SplitLeakError(f"training example {ex.id!r} is of a held-out family "
                                     f"({', '.join(held)})")
            words = set(tokenize(ex.sentence))
            for fam, fam_words in unseen_words.items():
                leak = sorted(words & set(fam_words))
                if leak:
                    raise SplitLeakError(f"training example {ex.id!r} ({ex.sentence!r}) has "
                                         f"the word(s) {leak} of unseen family {fam!r}")
        elif ex.split == "test":
            tests.append(ex)
    for fam, fam_words in unseen_words.items():
        known = sorted(w for w in fam_words if seed_lexicon.known_word(w))
        if known:
            raise SplitLeakError(f"unseen family {fam!r}: the seed lexicon knows {known}")
    for ex in tests:
        if ex.scene_id in train_scene:
            raise SplitLeakError(f"scene {ex.scene_id!r} is in both parts (test "
                                 f"{ex.id!r}, train {train_scene[ex.scene_id]!r})")
        lf = format_lf(canonical(parse_lf(ex.lf)))
        if lf in train_lf:
            raise SplitLeakError(f"logical form {lf!r} is in both parts (test {ex.id!r}, "
                                 f"train {train_lf[lf]!r})")


def manifest_path(dataset: str | Path) -> Path:
    """Where a dataset's split manifest lives: ``<dataset>.split.json``."""
    p = Path(dataset)
    return p.with_name(p.name + ".split.json")


def write_split(path: str | Path, examples: Sequence[Example], manifest: SplitManifest
                ) -> int:
    """Write the split ``examples`` (:func:`annotate.dataset.write_dataset`) and the
    manifest beside them (:func:`manifest_path`); returns the number of examples."""
    import json

    from annotate.dataset import write_dataset
    from recorder.atomic import atomic_output

    n = write_dataset(path, examples)
    with atomic_output(manifest_path(path)) as fh:
        fh.write((json.dumps(manifest.to_json_dict(), indent=1) + "\n").encode())
    return n
