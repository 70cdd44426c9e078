"""``kejia objects learn``'s library: deterministic, and the shipped file is its output."""

from __future__ import annotations

import pytest

from annotate.perception_eval import learn_library
from pipeline.perception.library import ObjectLibrary
from pipeline.perception.recognition import LIBRARY_RESOURCE
from sim.learning import LearningParams
from tests.conftest import REPO


@pytest.mark.slow
def test_learning_a_small_library_is_deterministic() -> None:
    params = LearningParams(instances_per_object=2, seed=3, focal_px=(400.0, 500.0))
    a = learn_library(params, ["pretz", "coke"]).dumps()
    b = learn_library(params, ["pretz", "coke"]).dumps()
    assert a == b
    lib = ObjectLibrary.loads(a)
    assert lib.names == ("pretz", "coke") and lib.view_count == 4


@pytest.mark.slow
def test_the_shipped_library_is_what_the_command_builds() -> None:
    # ``kejia objects learn -o pipeline/perception/objects.lib`` with its defaults; this
    # renders all 800 learning instances (minutes). Rendered pixels may differ in the last
    # float bit on another CPU, which would show here.
    shipped = (REPO / "pipeline" / "perception" / LIBRARY_RESOURCE).read_bytes()
    assert learn_library().dumps() == shipped
