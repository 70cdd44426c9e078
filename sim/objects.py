"""The object catalogue of the simulated KeJia: 25 RoboCup@home-style grocery items.

The paper's eight objects (amsa, ice tea, porridge, acid milk, pretz, water, barbecue chip,
mushroom sauce) are among them, with the categories of its Table 1. Each entry is an
:class:`ObjectModel`: what a scene needs to place the object (shape, size, categories)
and what the texture synthesiser and the renderer need to draw it (base colours, dark and
specular flags). Scene files refer to entries by name (``{object: porridge, ...}``).

Sizes are extents in metres along the object's own x (depth), y (width) and z (height);
bottles and cans are upright cylinders, their size is ``(diameter, diameter, height)``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType

__all__ = [
    "CATALOGUE",
    "PAPER_OBJECTS",
    "RGB",
    "ObjectModel",
    "Shape",
    "catalogue_names",
    "find_model",
    "normalise_name",
]

RGB = tuple[int, int, int]


class Shape(StrEnum):
    """The primitive an object is drawn as."""

    BOX = "box"
    BOTTLE = "bottle"  # an upright cylinder with a narrower neck
    CAN = "can"  # an upright cylinder


@dataclass(frozen=True, slots=True)
class ObjectModel:
    """One catalogue entry.

    ``colors`` are the label's base colours (the first is the dominant one); ``dark`` marks
    low-albedo surfaces and ``specular`` shiny ones (metal, glass), on which a Kinect loses
    depth readings.
    """

    name: str
    categories: tuple[str, ...]
    shape: Shape
    size: tuple[float, float, float]
    colors: tuple[RGB, ...]
    dark: bool = False
    specular: bool = False

    def __post_init__(self) -> None:
        if not self.name or self.name != normalise_name(self.name):
            raise ValueError(f"catalogue name {self.name!r} must be lower case, single-spaced")
        if any(v <= 0 for v in self.size):
            raise ValueError(f"{self.name}: size must be positive, got {self.size}")
        if self.shape is not Shape.BOX and abs(self.size[0] - self.size[1]) > 1e-9:
            raise ValueError(f"{self.name}: a {self.shape} needs equal x and y extents")
        if not self.colors:
            raise ValueError(f"{self.name}: at least one base colour is needed")


def normalise_name(name: str) -> str:
    """``"Ice_Tea"`` -> ``"ice tea"``: lower case, ``_``/``-`` as spaces, single spaces."""
    return " ".join(name.replace("_", " ").replace("-", " ").lower().split())


_B, _O, _C = Shape.BOX, Shape.BOTTLE, Shape.CAN

_MODELS: tuple[ObjectModel, ...] = (
    # --- the paper's eight (Table 1) ---------------------------------------------------
    ObjectModel("amsa", ("drink", "bottle"), _O, (0.075, 0.075, 0.22),
                ((235, 120, 35), (250, 240, 215), (40, 90, 160))),
    ObjectModel("ice tea", ("drink", "box"), _B, (0.075, 0.08, 0.12),
                ((200, 40, 40), (245, 215, 60), (30, 30, 30))),
    ObjectModel("porridge", ("food", "can"), _C, (0.085, 0.085, 0.11),
                ((160, 30, 60), (240, 200, 80), (255, 255, 255))),
    ObjectModel("acid milk", ("drink", "box"), _B, (0.07, 0.08, 0.14),
                ((250, 250, 250), (60, 120, 200), (230, 80, 140))),
    ObjectModel("pretz", ("snack", "box"), _B, (0.05, 0.10, 0.16),
                ((220, 30, 30), (250, 230, 120), (255, 255, 255))),
    ObjectModel("water", ("drink", "bottle"), _O, (0.075, 0.075, 0.23),
                ((60, 160, 230), (240, 250, 255), (20, 80, 160))),
    ObjectModel("barbecue chip", ("snack", "can"), _C, (0.08, 0.08, 0.18),
                ((120, 60, 20), (250, 180, 40), (200, 30, 20))),
    ObjectModel("mushroom sauce", ("food", "can"), _C, (0.08, 0.08, 0.09),
                ((70, 110, 50), (230, 220, 190), (130, 80, 40))),
    # --- further RoboCup@home items ----------------------------------------------------
    ObjectModel("coke", ("drink", "can"), _C, (0.066, 0.066, 0.122),
                ((200, 15, 25), (255, 255, 255)), specular=True),
    ObjectModel("sprite", ("drink", "can"), _C, (0.066, 0.066, 0.122),
                ((20, 140, 70), (250, 250, 250), (230, 210, 30)), specular=True),
    ObjectModel("orange juice", ("drink", "box"), _B, (0.06, 0.095, 0.195),
                ((250, 150, 20), (255, 240, 200), (60, 150, 40))),
    ObjectModel("milk", ("drink", "box"), _B, (0.07, 0.095, 0.20),
                ((245, 245, 250), (40, 90, 190), (120, 190, 240))),
    ObjectModel("beer", ("drink", "bottle"), _O, (0.065, 0.065, 0.23),
                ((80, 45, 15), (230, 200, 120), (180, 20, 30)), dark=True, specular=True),
    ObjectModel("chocolate", ("snack", "box"), _B, (0.08, 0.15, 0.025),
                ((70, 35, 20), (210, 170, 90), (250, 250, 240)), dark=True),
    ObjectModel("cookies", ("snack", "box"), _B, (0.06, 0.12, 0.18),
                ((30, 60, 150), (250, 250, 250), (160, 110, 60))),
    ObjectModel("crackers", ("snack", "box"), _B, (0.05, 0.14, 0.20),
                ((230, 190, 60), (200, 40, 30), (255, 250, 230))),
    ObjectModel("noodles", ("food", "can"), _C, (0.10, 0.10, 0.11),
                ((240, 240, 230), (220, 40, 40), (250, 190, 30))),
    ObjectModel("soup", ("food", "can"), _C, (0.075, 0.075, 0.10),
                ((210, 30, 30), (250, 250, 250), (220, 180, 60)), specular=True),
    ObjectModel("cereal", ("food", "box"), _B, (0.07, 0.19, 0.27),
                ((240, 200, 40), (40, 100, 200), (220, 60, 40))),
    ObjectModel("chips", ("snack", "box"), _B, (0.06, 0.13, 0.19),
                ((250, 220, 30), (210, 40, 40), (40, 40, 40))),
    ObjectModel("apple juice", ("drink", "bottle"), _O, (0.07, 0.07, 0.20),
                ((170, 200, 40), (245, 230, 160), (190, 30, 30))),
    ObjectModel("green tea", ("drink", "bottle"), _O, (0.065, 0.065, 0.22),
                ((40, 130, 60), (230, 245, 220), (200, 170, 60))),
    ObjectModel("yogurt", ("food", "box"), _B, (0.07, 0.07, 0.09),
                ((250, 245, 250), (200, 60, 140), (90, 60, 170))),
    ObjectModel("peanuts", ("snack", "can"), _C, (0.08, 0.08, 0.12),
                ((180, 120, 50), (30, 60, 120), (250, 220, 150))),
    ObjectModel("tomato sauce", ("food", "can"), _C, (0.074, 0.074, 0.11),
                ((220, 50, 30), (60, 140, 50), (250, 240, 220))),
)

CATALOGUE: Mapping[str, ObjectModel] = MappingProxyType({m.name: m for m in _MODELS})
"""Every catalogue entry by (normalised) name, in catalogue order."""

PAPER_OBJECTS: tuple[str, ...] = tuple(m.name for m in _MODELS[:8])
"""The paper's eight objects, in the order of Table 1 (ids 1 to 8)."""


def catalogue_names() -> Iterator[str]:
    return iter(CATALOGUE)


def find_model(name: str, catalogue: Mapping[str, ObjectModel] | None = None) -> ObjectModel:
    """The entry called ``name`` (case, ``_`` and ``-`` do not matter).

    Raises ``KeyError`` naming the known entries when there is none.
    """
    cat = CATALOGUE if catalogue is None else catalogue
    key = normalise_name(name)
    try:
        return cat[key]
    except KeyError:
        raise KeyError(
            f"no object {name!r} in the catalogue (known: {', '.join(cat)})") from None
