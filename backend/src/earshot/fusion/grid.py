"""The world-aligned grid and its layers: value, touches, world sector ID, triangulation."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

BOUNDARY_TOLERANCE = 1e-6
"""Fraction of a cell within which a point counts as on the boundary."""

NO_SECTOR = -1
"""World sector ID of a cell no reading has incremented yet."""


@dataclass(frozen=True)
class GridGeometry:
    """Where the grid lies: cell (row 0, column 0) has its lower-left corner at the origin.

    Rows grow with y and columns with x (the map frame); `width` counts columns and
    `height` rows.
    """

    origin_x_m: float
    origin_y_m: float
    cell_m: float
    width: int
    height: int

    @classmethod
    def covering(
        cls, points_m: Iterable[tuple[float, float]], margin_m: float, cell_m: float
    ) -> GridGeometry:
        """The smallest grid holding every point plus `margin_m` around it."""
        xs, ys = zip(*points_m, strict=True)
        x0, y0 = min(xs) - margin_m, min(ys) - margin_m
        x1, y1 = max(xs) + margin_m, max(ys) + margin_m
        return cls.spanning(x0, y0, x1, y1, cell_m)

    @classmethod
    def spanning(
        cls, x0_m: float, y0_m: float, x1_m: float, y1_m: float, cell_m: float
    ) -> GridGeometry:
        """A grid whose cells, snapped to multiples of `cell_m`, cover the rectangle."""
        col0, row0 = math.floor(x0_m / cell_m), math.floor(y0_m / cell_m)
        col1, row1 = math.ceil(x1_m / cell_m), math.ceil(y1_m / cell_m)
        return cls(col0 * cell_m, row0 * cell_m, cell_m, max(1, col1 - col0), max(1, row1 - row0))

    def cell_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """(row, column) of the cell holding the point (may lie outside the grid).

        A point on a cell boundary (within float rounding) belongs to the upper cell,
        so that 1.8 and 1.8000000000000003 land in the same cell.
        """
        return (
            math.floor((y_m - self.origin_y_m) / self.cell_m + BOUNDARY_TOLERANCE),
            math.floor((x_m - self.origin_x_m) / self.cell_m + BOUNDARY_TOLERANCE),
        )

    def centers_x_m(self) -> npt.NDArray[np.float64]:
        """The x of every column's cell centres."""
        steps = np.arange(self.width, dtype=np.float64) + 0.5
        return self.origin_x_m + steps * self.cell_m

    def centers_y_m(self) -> npt.NDArray[np.float64]:
        """The y of every row's cell centres."""
        steps = np.arange(self.height, dtype=np.float64) + 0.5
        return self.origin_y_m + steps * self.cell_m


@dataclass(frozen=True)
class Rect:
    """A rectangle of cells: rows `row0` … `row1` - 1, columns `col0` … `col1` - 1."""

    row0: int
    row1: int
    col0: int
    col1: int

    @property
    def empty(self) -> bool:
        """Whether the rectangle holds no cell."""
        return self.row1 <= self.row0 or self.col1 <= self.col0

    def union(self, other: Rect) -> Rect:
        """The smallest rectangle holding both."""
        if self.empty:
            return other
        if other.empty:
            return self
        return Rect(
            min(self.row0, other.row0),
            max(self.row1, other.row1),
            min(self.col0, other.col0),
            max(self.col1, other.col1),
        )


EMPTY_RECT = Rect(0, 0, 0, 0)


def bounding(rects: list[Rect]) -> Rect:
    """The smallest rectangle holding them all: their `Rect.union`, in one pass."""
    held = [rect for rect in rects if not rect.empty]
    if not held:
        return EMPTY_RECT
    return Rect(
        min(rect.row0 for rect in held),
        max(rect.row1 for rect in held),
        min(rect.col0 for rect in held),
        max(rect.col1 for rect in held),
    )


class Layers:
    """The paper's four layers, one value per cell.

    `value`: the fused belief (units of the sensor model); `touches`: how many poses'
    readings covered the cell; `sector_id`: the world angular sector ID of the last
    increment (`NO_SECTOR` before any); `triangulated`: the true-triangulation flag,
    set when a cell is incremented from a world sector other than the stored one.
    Beyond the paper, `hits` counts the poses whose readings incremented the cell: two
    bearings always cross somewhere, a third through the same place confirms it.
    """

    def __init__(self, geometry: GridGeometry) -> None:
        """All cells at 0, untouched, with no sector and no triangulation."""
        shape = (geometry.height, geometry.width)
        self.geometry = geometry
        self.value = np.zeros(shape, dtype=np.float32)
        self.touches = np.zeros(shape, dtype=np.uint16)
        self.sector_id = np.full(shape, NO_SECTOR, dtype=np.int16)
        self.triangulated = np.zeros(shape, dtype=bool)
        self.hits = np.zeros(shape, dtype=np.uint16)
