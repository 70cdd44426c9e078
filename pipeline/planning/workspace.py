"""Where the robot may put objects: the table, its cells, and the arm's reach.

:class:`Workspace` is the one typed configuration of placement mode (``docs/planning.md``,
"Placement mode"). Every field is in metres (``base_link``: x forward, y left), with a
documented default; the table's extent has none, because the knowledge base does not
hold the table (perception's table plane gives it, or the caller):

- ``table_x``, ``table_y``: the table top's extent (min, max), metres;
- ``table_z``: the height of the table top (``None``: the lowest bottom of the KB's
  objects that stand on nothing, which is where perception's boxes end);
- ``cell_m`` (0.12 m): the side of the square cells of the put-down grid. The grid
  starts ``edge_m`` inside the table's min corner and holds every whole cell that fits
  inside the edge margin; an object is put down at the centre of a cell;
- ``gap_m`` (0.01 m): the clearance an object keeps to others: a put-down object must fit
  inside its cell shrunk by ``gap_m`` on every side, and a cell is occupied by an object
  at its original place when the cell overlaps that object's footprint grown by ``gap_m``;
- ``edge_m`` (0.01 m): the margin from the table's edges;
- ``robot_xy`` ((0, 0)): where the arm's shoulder stands, in the table plane;
- ``reach_min_m`` (0.30 m), ``reach_max_m`` (1.00 m): the arm's workspace, the planar
  distance from ``robot_xy`` to the centre of an object it grasps or puts down (KeJia's
  arm on its lift: from just in front of the base to an outstretched arm);
- ``stacking`` (True): an object may be put down on an object that stands at its
  original place on the table (not on another object), has nothing on it and whose top
  holds the footprint whole;
- ``unstackable`` (``("bottle",)``): categories whose objects support nothing (a
  bottle's neck holds no object).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pipeline.planning.errors import PlanningError

__all__ = ["MAX_CELLS", "Workspace"]

MAX_CELLS = 10_000   # cells of one grid (a finer grid is refused, naming the count)
_MAX_M = 100.0       # no table or arm is larger than this (metres)


def _metres(value: Any, name: str, low: float, high: float = _MAX_M,
            strict: bool = False) -> float:
    ok = (isinstance(value, int | float) and not isinstance(value, bool)
          and math.isfinite(value) and (value > low if strict else value >= low)
          and value <= high)
    if not ok:
        bound = "(" if strict else "["
        raise PlanningError(f"workspace {name} must be a finite number of metres in "
                            f"{bound}{low:g}, {high:g}], not {value!r}")
    return float(value)


def _pair(value: Any, name: str) -> tuple[float, float]:
    if not isinstance(value, tuple | list) or len(value) != 2:
        raise PlanningError(f"workspace {name} must be two numbers (min, max), not {value!r}")
    lo, hi = (_metres(v, name, -_MAX_M) for v in value)
    if not lo < hi:
        raise PlanningError(f"workspace {name} must have min < max, not {tuple(value)!r}")
    return lo, hi


@dataclass(frozen=True, slots=True)
class Workspace:
    """The table, the put-down grid and the arm's reach (see the module doc)."""

    table_x: tuple[float, float]
    table_y: tuple[float, float]
    table_z: float | None = None
    cell_m: float = 0.12
    gap_m: float = 0.01
    edge_m: float = 0.01
    robot_xy: tuple[float, float] = (0.0, 0.0)
    reach_min_m: float = 0.30
    reach_max_m: float = 1.00
    stacking: bool = True
    unstackable: tuple[str, ...] = ("bottle",)

    def __post_init__(self) -> None:
        object.__setattr__(self, "table_x", _pair(self.table_x, "table_x"))
        object.__setattr__(self, "table_y", _pair(self.table_y, "table_y"))
        if self.table_z is not None:
            _metres(self.table_z, "table_z", -_MAX_M)
        _metres(self.cell_m, "cell_m", 0.0, strict=True)
        _metres(self.gap_m, "gap_m", 0.0)
        _metres(self.edge_m, "edge_m", 0.0)
        if not isinstance(self.robot_xy, tuple | list) or len(self.robot_xy) != 2:
            raise PlanningError(f"workspace robot_xy must be two numbers, not {self.robot_xy!r}")
        object.__setattr__(self, "robot_xy",
                           tuple(_metres(v, "robot_xy", -_MAX_M) for v in self.robot_xy))
        _metres(self.reach_min_m, "reach_min_m", 0.0)
        _metres(self.reach_max_m, "reach_max_m", 0.0, strict=True)
        if self.reach_min_m >= self.reach_max_m:
            raise PlanningError(f"workspace reach_min_m ({self.reach_min_m:g} m) must be "
                                f"smaller than reach_max_m ({self.reach_max_m:g} m)")
        if 2 * self.gap_m >= self.cell_m:
            raise PlanningError(f"workspace gap_m ({self.gap_m:g} m) leaves no room in a "
                                f"cell of {self.cell_m:g} m")
        if not isinstance(self.stacking, bool):
            raise PlanningError(f"workspace stacking must be true or false, not "
                                f"{self.stacking!r}")
        nx, ny = self.grid_shape
        if nx * ny > MAX_CELLS:
            raise PlanningError(f"workspace cell_m {self.cell_m:g} m gives {nx * ny:,} cells "
                                f"on the table, more than {MAX_CELLS:,}; use larger cells")

    @property
    def grid_shape(self) -> tuple[int, int]:
        """Whole cells along x and y inside the edge margin."""
        def count(lo: float, hi: float) -> int:
            return max(0, math.floor((hi - lo - 2 * self.edge_m) / self.cell_m + 1e-9))
        return count(*self.table_x), count(*self.table_y)

    def cell_centre(self, i: int, j: int) -> tuple[float, float]:
        """The centre of cell ``(i, j)`` (``i`` along x from the front, ``j`` along y)."""
        return (self.table_x[0] + self.edge_m + (i + 0.5) * self.cell_m,
                self.table_y[0] + self.edge_m + (j + 0.5) * self.cell_m)

    def reach(self, xy: tuple[float, float]) -> float:
        """Planar distance from the shoulder to ``xy`` (metres)."""
        return math.hypot(xy[0] - self.robot_xy[0], xy[1] - self.robot_xy[1])

    def within_reach(self, xy: tuple[float, float]) -> bool:
        return self.reach_min_m <= self.reach(xy) <= self.reach_max_m

    def to_json_dict(self) -> dict[str, Any]:
        return {"table_x": list(self.table_x), "table_y": list(self.table_y),
                "table_z": self.table_z, "cell_m": self.cell_m, "gap_m": self.gap_m,
                "edge_m": self.edge_m, "robot_xy": list(self.robot_xy),
                "reach_min_m": self.reach_min_m, "reach_max_m": self.reach_max_m,
                "stacking": self.stacking, "unstackable": list(self.unstackable)}
