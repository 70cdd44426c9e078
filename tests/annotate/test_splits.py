"""Honest splits: by scene, by logical form, by unseen phrase family; the checker rejects
each kind of leak."""

from __future__ import annotations

from dataclasses import replace

import pytest

from annotate.curves import minimal_lexicon
from annotate.dataset import Example
from annotate.splits import SplitLeakError, check_split, family_words, make_split
from pipeline.language import seed_lexicon

LEFT = "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"
BELOW = "lambda x. exists y. snack(x) & below_rel(x, y) & box(y)"
BEHIND = "lambda x. exists y. can(x) & behind_rel(x, y) & bottle(y)"


def _ex(i: int, scene: str, text: str, lf: str, *tags: str) -> Example:
    return Example.create(id=f"e{i}", scene_id=scene, sentence=text, lf=lf, grounding=[1],
                          tags=tags)


def _examples() -> list[Example]:
    out = []
    for s in range(6):
        scene = f"s{s}"
        out.append(_ex(3 * s, scene, "the drink left of the food", LEFT, "rel=left-of"))
        out.append(_ex(3 * s + 1, scene, f"the snack underneath the box {s}", BELOW,
                       "rel=underneath"))
        out.append(_ex(3 * s + 2, scene, f"the can behind the bottle {'x' * (s + 1)}",
                       BEHIND.replace("bottle(y)", f"bottle(y) & object{s}(x)"), "rel=behind"))
    return out


def test_family_words_are_the_phrasings_own() -> None:
    assert family_words("rel=underneath") == ("underneath",)
    assert family_words("rel=on-the-left-side-of") == ()  # every word is in other phrasings
    assert "standing" in family_words("family=relative-verb")


def test_split_is_scene_lf_and_family_disjoint() -> None:
    split, manifest = make_split(_examples(), minimal_lexicon(), held_out=("rel=underneath",),
                                 test_fraction=0.34, seed=1)
    train = [e for e in split if e.split == "train"]
    test = [e for e in split if e.split == "test"]
    assert train and test
    assert not {e.scene_id for e in train} & {e.scene_id for e in test}
    assert not {e.lf for e in train} & {e.lf for e in test}
    assert manifest.unseen == ("rel=underneath",)
    assert all("underneath" not in e.sentence for e in train)
    assert any("underneath" in e.sentence for e in test)
    # the left-of LF is in every scene: in training, so it is dropped from test
    assert manifest.dropped_lf == len(manifest.test_scenes)
    assert all("splitting=scene-family" in e.tags for e in split)
    assert manifest.to_json_dict()["unseen_words"] == {"rel=underneath": ["underneath"]}


def test_a_family_the_seed_knows_is_held_out_but_not_unseen() -> None:
    _, manifest = make_split(_examples(), seed_lexicon(), held_out=("rel=underneath",))
    assert manifest.held_out == ("rel=underneath",) and manifest.unseen == ()


def _made() -> tuple[list[Example], dict[str, object]]:
    split, manifest = make_split(_examples(), minimal_lexicon(), held_out=("rel=underneath",),
                                 test_fraction=0.34, seed=1)
    return split, manifest.to_json_dict()


def test_checker_rejects_a_leaked_scene() -> None:
    split, manifest = _made()
    test = next(e for e in split if e.split == "test")
    leaked = [*split, replace(test, id="leak", split="train", lf=LEFT.replace("food", "box"),
                              sentence="the drink left of the box", tags=())]
    with pytest.raises(SplitLeakError, match="scene"):
        check_split(leaked, manifest, minimal_lexicon())


def test_checker_rejects_a_leaked_logical_form() -> None:
    split, manifest = _made()
    test = next(e for e in split if e.split == "test")
    train = next(e for e in split if e.split == "train")
    leaked = [*split, replace(train, id="leak", lf=test.lf, sentence="the can behind it")]
    with pytest.raises(SplitLeakError, match="logical form"):
        check_split(leaked, manifest, minimal_lexicon())


def test_checker_rejects_an_unseen_familys_word_in_training() -> None:
    split, manifest = _made()
    train = next(e for e in split if e.split == "train")
    leaked = [*split, replace(train, id="leak", sentence="the drink underneath the food",
                              lf=LEFT.replace("drink", "snack"))]
    with pytest.raises(SplitLeakError, match="underneath"):
        check_split(leaked, manifest, minimal_lexicon())


def test_checker_rejects_an_unseen_family_the_seed_knows() -> None:
    split, manifest = _made()
    with pytest.raises(SplitLeakError, match="seed lexicon knows"):
        check_split(split, manifest, seed_lexicon())


def test_checker_accepts_the_split_it_made() -> None:
    split, manifest = _made()
    check_split(split, manifest, minimal_lexicon())
