"""Tables 4 and 5: relation pairs, grounding counts, and the files they are written to."""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import pytest

from annotate.architecture import ArchitectureResult, DialogueResult, TurnRecord, UserResult
from annotate.dataset import Example
from annotate.evaluation import TrainingSummary
from annotate.perception_eval import Counts, LoocvResult
from annotate.tables import TablesConfig, TablesResult
from annotate.tables_grounding import GroundingResult, grounding_counts
from annotate.tables_relations import RelationResult, pair_query, relation_counts
from annotate.tables_render import FILES, table4_markdown, table5_markdown, write_tables
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import Evaluation, SemanticParser, format_lf, parse_lf
from replay.scenes import scene_kb
from sim import load_scene

ONE = "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"


def test_pair_query_of_a_one_relation_logical_form() -> None:
    query = pair_query(parse_lf(ONE))
    assert query is not None
    term, rel = query
    assert rel == "left_rel"
    assert format_lf(term) == "lambda x. lambda y. drink(x) & left_rel(x, y) & food(y)"


@pytest.mark.parametrize("lf", [
    "lambda x. drink(x)",
    "lambda x. exists y. drink(x) & left_rel(x, y) & front_rel(x, y) & food(y)",
    "lambda x. exists y. exists z. drink(x) & left_rel(x, y) & food(y) & left_rel(y, z)",
])
def test_pair_query_refuses_other_logical_forms(lf: str) -> None:
    assert pair_query(parse_lf(lf)) is None


def _kb(pairs: list[tuple[int, int]], ids: tuple[int, ...] = (1, 2, 3)) -> KnowledgeBase:
    cats = {1: ("drink",), 2: ("food",), 3: ("food",), 11: ("drink",), 12: ("food",),
            13: ("food",)}
    return KnowledgeBase.create([KBObject(i, f"o{i}", cats[i]) for i in ids],
                                {Relation.LEFT: pairs})


def test_relation_counts_compare_the_perceived_pairs_with_the_true_ones() -> None:
    truth = _kb([(1, 2), (1, 3)])  # the drink is left of both foods
    # perceived ids 11..13 are the scene's 1..3; perception misses (1, 3) and adds (3, 2)
    perceived = _kb([(11, 12), (13, 12)], (11, 12, 13))
    to_truth = MappingProxyType({11: 1, 12: 2, 13: 3})
    counts = relation_counts([ONE, "lambda x. exists y. food(x) & left_rel(x, y) & food(y)"],
                             truth, perceived, to_truth)
    # drink-left-food: true {(1,2),(1,3)}, got {(1,2)}; food-left-food: true {}, got {(3,2)}
    assert counts == {"left_rel": Counts(tp=1, fp=1, total=2)}
    unpaired = relation_counts([ONE], truth, perceived, MappingProxyType({12: 2}))
    assert unpaired == {"left_rel": Counts(tp=0, fp=1, total=2)}


def test_grounding_counts_right_wrong_and_unanswered() -> None:
    kb = scene_kb(load_scene("table1"))

    def ex(i: int, sentence: str, lf: str, grounding: list[int]) -> Example:
        return Example.create(id=f"e{i}", scene_id="table1", sentence=sentence, lf=lf,
                              grounding=grounding, kb=kb)

    right_of = "lambda x. exists y. drink(x) & right_rel(x, y) & food(y)"
    examples = [
        ex(0, "the drink to the right of a food", right_of, [4]),  # right
        ex(1, "the drink to the right of a food", right_of, [1]),  # grounded, not to [1]
        ex(2, "colourless green ideas sleep furiously", right_of, [4]),  # no reading
    ]
    assert grounding_counts(SemanticParser.default(), examples) == Counts(1, 1, 3)


def _result() -> TablesResult:
    ev = Evaluation(n=4, correct=3, no_parse=0)
    summary = TrainingSummary(10, 4, (), (), ev, Evaluation(n=4, correct=2, no_parse=1), ev,
                              0.75)
    grounding = GroundingResult(Counts(2, 0, 4), Counts(3, 1, 4), summary,
                                SemanticParser.default(), "generated: 1 simulated scene")
    turn = TurnRecord("I want food", "I want food", 0.9, "Ok.", "confirm", True, (3,), True)
    dialogue = DialogueResult("User 1", 1, "arch", 8, 3, "porridge", (turn,), 3, 3,
                              "grasp(3,0), give(3,1)", True)
    arch = ArchitectureResult((UserResult("User 1", "incremental", (dialogue,)),),
                              "ground-truth")
    return TablesResult(TablesConfig(), LoocvResult(Counts(3, 1, 5), {"a": Counts(3, 1, 5)}),
                        RelationResult(MappingProxyType({"left_rel": Counts(2, 0, 3)}), 1, 2),
                        grounding, arch)


def test_markdown_tables_hold_our_rows_beside_the_papers() -> None:
    res = _result()
    t4 = table4_markdown(res)
    assert "| RCO (simulated, LOOCV) | 3 | 1 | 5 | 0.75 | 0.60 | 0.67 |" in t4
    assert "| paper: RCO | 757 | 31 | 794 | 0.96 | 0.95 | 0.95 |" in t4
    assert "| left_rel | 2 | 0 | 3 | 1.00 | 0.67 | 0.80 |" in t4
    assert "2 one-relation logical forms on 1 perceived simulated scene " in t4
    t5 = table5_markdown(res)
    assert "| WEG (simulated), seed lexicon | 2 | 0 | 4 | 1.00 | 0.50 | 0.67 | 2/4 |" in t5
    assert "| WEG (simulated), trained | 3 | 1 | 4 | 0.75 | 0.75 | 0.75 | 3/4 |" in t5
    assert "| User 1 (incremental) | 1 | 1 | 1/1 |" in t5
    assert "| paper: all users | 30 | 25 (0.83) | 70/79 (mean per user 0.88) |" in t5


def test_files_written(tmp_path: Path) -> None:
    res = _result()
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "table4.md").write_text("old")
    first = write_tables(res, tmp_path / "a")
    assert [p.name for p in first] == list(FILES)
    assert (tmp_path / "a" / "table4.md").read_text() == table4_markdown(res)  # replaced
    png = (tmp_path / "a" / "table4.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and b"Software" not in png
    assert (tmp_path / "a" / "table4.csv").read_text().splitlines()[1] == \
        "recognition,RCO,3,1,5,0.7500,0.6000,0.6667,simulated"


def test_an_annotated_dataset_gives_its_confirmed_examples(tmp_path: Path) -> None:
    from annotate.dataset import write_dataset
    from annotate.tables_grounding import dataset_examples

    kb = scene_kb(load_scene("table1"))
    lf = "lambda x. exists y. drink(x) & right_rel(x, y) & food(y)"
    gold = Example.create(id="a", scene_id="table1", sentence="the drink right of a food",
                          lf=lf, grounding=[4], kb=kb)
    rejected = Example.create(id="b", scene_id="table1", sentence="the drink", lf="",
                              grounding=[], kb=kb, status="rejected")
    path = tmp_path / "annotated.jsonl"
    write_dataset(path, [gold, rejected])
    examples, kb_of = dataset_examples([str(path)])
    assert [e.id for e in examples] == ["a"]
    assert kb_of(examples[0]).ids == kb.ids
