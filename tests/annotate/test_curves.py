"""Learning curves from the minimal seed: GENLEX learns a relation phrase it lacks, and
the measures add up (grounding of partly right readings, pair P/R)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from annotate.curves import (
    curves_on_dataset,
    evaluate_point,
    inline_kb,
    learning_curve,
    minimal_lexicon,
    minimal_parser,
)
from annotate.dataset import Example, write_jsonl
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import SemanticParser

KB = KnowledgeBase.create(
    [KBObject(1, "coke", ("drink", "can")), KBObject(2, "pretz", ("snack", "box")),
     KBObject(3, "water", ("drink", "bottle")), KBObject(4, "cereal", ("food", "box"))],
    {Relation.LEFT: [(1, 2), (2, 3), (1, 3), (4, 1), (4, 2), (4, 3)]})


def _ex(i: int, scene: str, text: str, head: str, landmark: str, family: str,
        rel: str = "left_rel") -> Example:
    from pipeline.grounding import ground
    from pipeline.language import parse_lf

    lf = f"lambda x. exists y. {head}(x) & {rel}(x, y) & {landmark}(y)"
    return Example.create(id=f"e{i}", scene_id=scene, sentence=text, lf=lf,
                          grounding=ground(parse_lf(lf), KB), kb=KB, family=family,
                          tags=(f"family={family}",))


TRAIN = [_ex(0, "a", "the drink left of the snack", "drink", "snack", "reduced"),
         _ex(1, "a", "the food left of the drink", "food", "drink", "reduced"),
         _ex(2, "a", "the box left of the bottle", "box", "bottle", "reduced")]
TEST = [_ex(3, "b", "the can left of the box", "can", "box", "reduced"),
        _ex(4, "b", "the food behind the can", "food", "can", "reduced", "behind_rel")]


def test_the_minimal_seed_has_no_relation_phrase() -> None:
    lex = minimal_lexicon()
    assert lex.known_word("drink") and lex.known_word("the")
    assert not lex.known_word("left") and not lex.known_word("want")
    assert minimal_parser().parse("the drink left of the snack", k=1)[0].skipped


def test_minimal_seed_learns_the_relation_from_three_examples() -> None:
    points = learning_curve(TRAIN, TEST, {"minimal": minimal_parser()}, inline_kb,
                            sizes=(3, 50))
    assert [p.size for p in points] == [3]  # 50 is beyond the training part
    ev = points[0].evaluation
    # "left of" is learned; "behind" is in no training sentence
    assert ev.by_family == (("reduced", 1, 2),)
    assert ev.exact == 1 and ev.partial == 1
    assert points[0].induced >= 1
    assert points[0].epochs[0][0] == 0  # GENLEX's report comes first
    d = points[0].to_json_dict()
    assert d["exact_match"] == 0.5 and d["mistakes_per_epoch"]


def _rel(head: str, rel: str, landmark: str) -> str:
    return f"lambda x. exists y. {head}(x) & {rel}_rel(x, y) & {landmark}(y)"


def _two(head: str, r1: str, a: str, r2: str, b: str, nested: bool) -> str:
    return (f"lambda x. exists y. exists z. {head}(x) & {r1}_rel(x, y) & {a}(y) & "
            f"{r2}_rel({'y' if nested else 'x'}, z) & {b}(z)")


def test_minimal_seed_composes_a_phrase_no_example_has() -> None:
    from pipeline.language import SentenceLF, TrainConfig, evaluate, train

    data = [("the drink left of the box", _rel("drink", "left", "box")),
            ("the can right of the water", _rel("can", "right", "water")),
            ("the food on the right side of the drink", _rel("food", "right", "drink")),
            ("the snack on the left of the can", _rel("snack", "left", "can")),
            ("the water is behind the box and left of the can",
             _two("water", "behind", "box", "left", "can", nested=False)),
            ("the box behind the can that is left of the water",
             _two("box", "behind", "can", "left", "water", nested=True))]
    report = train([SentenceLF.of(s, lf) for s, lf in data], minimal_parser(),
                   TrainConfig(epochs=5))
    unseen = [("the coke on the left side of the pretz", _rel("coke", "left", "pretz")),
              ("the pretz is left of the can and behind the coke",
               _two("pretz", "left", "can", "behind", "coke", nested=False)),
              ("the coke left of the box that is behind the water",
               _two("coke", "left", "box", "behind", "water", nested=True))]
    assert not any("left side" in s for s, _ in data)
    tests = [SentenceLF.of(s, lf) for s, lf in unseen]
    assert evaluate(minimal_parser(), tests).correct == 0
    # "left", "side", "on the" and "of" come from different examples; "and" coordinates
    # (a second relation of the head), "that is" attaches to the nearest noun
    assert evaluate(report.parser, tests).correct == 3
    assert report.epochs[-1][1] == 0


def test_grounding_is_counted_on_partly_right_readings() -> None:
    ev = evaluate_point(minimal_parser(), TEST, inline_kb)
    # the minimal seed skips the relation: "the can" grounds to every can, not the gold
    assert ev.exact == 0 and ev.partial == 2
    assert ev.partial_grounded == ev.grounded
    full = evaluate_point(SemanticParser.default(), TEST, inline_kb)
    assert full.exact == 2 and full.partial == 0 and full.pair_fp == full.pair_fn == 0
    assert full.to_json_dict()["partial_grounding_accuracy"] is None
    assert ev.pair_tp + ev.pair_fn == full.pair_tp


def test_curves_on_dataset_makes_a_checked_split() -> None:
    manifest, points = curves_on_dataset([*TRAIN, *TEST], inline_kb,
                                         {"full": SemanticParser.default()}, sizes=(2,),
                                         test_fraction=0.5, seed=0)
    assert set(manifest.test_scenes) | set(manifest.train_scenes) == {"a", "b"}
    assert points and points[0].evaluation.n == manifest.test


@pytest.mark.slow
def test_cli_curves_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from kejia.cli import main

    data = tmp_path / "d.jsonl"
    write_jsonl(data, [*TRAIN, *TEST])
    plot = tmp_path / "c.png"
    split = tmp_path / "split.jsonl"
    assert main(["annotate", "curves", str(data), "--base", "full", "--sizes", "2",
                 "--test-fraction", "0.5", "--epochs", "1", "--json", "--plot",
                 str(plot), "--split-out", str(split)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["split"]["format"] == "kejia.split/1"
    assert out["points"][0]["train_examples"] == 2
    assert plot.read_bytes()[:4] == b"\x89PNG"
    from annotate.dataset import read_jsonl
    from annotate.splits import check_split

    manifest = json.loads((tmp_path / "split.jsonl.split.json").read_text())
    assert manifest == out["split"]
    check_split(read_jsonl(split), manifest, SemanticParser.default().lexicon)


def test_the_plot_is_deterministic(tmp_path: Path) -> None:
    from annotate.curves import CurvePoint, PointEvaluation
    from annotate.curves_plot import plot_curves

    points = [CurvePoint(s, n, PointEvaluation(10, e, 10 - e, 0, e, 0, 0, 0, 0, 0), (), 0)
              for s, n, e in (("minimal", 10, 3), ("minimal", 30, 6), ("full", 10, 9))]
    plot_curves(points, tmp_path / "a.png")
    plot_curves(points, tmp_path / "b.png")
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
