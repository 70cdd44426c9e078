"""The object catalogue."""

from __future__ import annotations

import pytest

from pipeline.kb import KnowledgeBase
from sim.objects import (
    CATALOGUE,
    PAPER_OBJECTS,
    ObjectModel,
    Shape,
    find_model,
    normalise_name,
)


def test_twenty_five_objects_with_the_papers_eight(table1_kb: KnowledgeBase) -> None:
    assert len(CATALOGUE) == 25
    assert len(PAPER_OBJECTS) == 8
    for obj in table1_kb.objects:  # names and categories as in Table 1
        model = CATALOGUE[obj.name]
        assert model.categories == obj.categories
        assert model.shape.value in obj.categories
    assert {c for m in CATALOGUE.values() for c in m.categories} >= {"drink", "food", "snack"}
    assert {m.shape for m in CATALOGUE.values()} == set(Shape)


def test_entries_are_plausible_groceries() -> None:
    for m in CATALOGUE.values():
        assert m.name == normalise_name(m.name)
        assert all(0.015 <= s <= 0.3 for s in m.size), m
        assert m.categories[-1] == m.shape.value
        assert 1 <= len(m.colors) <= 4


def test_lookup_normalises_names() -> None:
    assert find_model("Ice_Tea") is CATALOGUE["ice tea"]
    assert find_model("  barbecue-chip ") is CATALOGUE["barbecue chip"]
    with pytest.raises(KeyError, match="no object 'nutella' in the catalogue"):
        find_model("nutella")


def test_models_are_validated() -> None:
    with pytest.raises(ValueError, match="needs equal x and y"):
        ObjectModel("odd can", ("food", "can"), Shape.CAN, (0.05, 0.06, 0.1), ((1, 2, 3),))
    with pytest.raises(ValueError, match="lower case"):
        ObjectModel("Odd", ("food",), Shape.BOX, (0.05, 0.06, 0.1), ((1, 2, 3),))
